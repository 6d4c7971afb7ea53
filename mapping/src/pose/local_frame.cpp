#include "cavemap/mapping/pose/local_frame.hpp"

#include <GeographicLib/LocalCartesian.hpp>

namespace cavemap::mapping::pose {

struct LocalFrame::Impl {
  GeographicLib::LocalCartesian enu;
};

LocalFrame::LocalFrame(const GeoAnchor& anchor)
    : anchor_(anchor),
      impl_(std::make_unique<Impl>(
          Impl{GeographicLib::LocalCartesian(anchor.lat_deg, anchor.lon_deg, anchor.height_m)})) {}

LocalFrame::~LocalFrame() = default;
LocalFrame::LocalFrame(const LocalFrame& other)
    : anchor_(other.anchor_), impl_(std::make_unique<Impl>(*other.impl_)) {}
LocalFrame& LocalFrame::operator=(const LocalFrame& other) {
  if (this != &other) {
    anchor_ = other.anchor_;
    impl_ = std::make_unique<Impl>(*other.impl_);
  }
  return *this;
}
LocalFrame::LocalFrame(LocalFrame&&) noexcept = default;
LocalFrame& LocalFrame::operator=(LocalFrame&&) noexcept = default;

Vec3 LocalFrame::to_local(const Geodetic& g) const {
  Vec3 v;
  impl_->enu.Forward(g.lat_deg, g.lon_deg, g.height_m, v.x, v.y, v.z);
  return v;
}

Geodetic LocalFrame::to_geodetic(Vec3 local) const {
  Geodetic g;
  impl_->enu.Reverse(local.x, local.y, local.z, g.lat_deg, g.lon_deg, g.height_m);
  return g;
}

}  // namespace cavemap::mapping::pose
