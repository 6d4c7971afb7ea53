#pragma once
// The map's sensor model, whichever `map.beam.model` names: the fan model (fan_model.hpp, the
// default) or the thesis's slice or laser model (beam_model.hpp). The map worker, `cavemap map`
// and the benches all integrate through this, so a map is made the same way everywhere
// (docs/map.md, "Sensor models").

#include <cstdint>
#include <optional>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/fan_model.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping {

class SonarModel {
 public:
  // Throws std::invalid_argument if validate(params) is not empty or resolution is not positive.
  SonarModel(const BeamModelParams& params, LogOddsScale scale, double resolution_m);

  [[nodiscard]] BeamShape shape() const { return shape_; }
  // Whether a ray's geometry is usable (finite, unit vectors, a plausible bin length).
  [[nodiscard]] bool accepts(const PlacedRay& ray) const;

  // Integrates one ray into the map (anything with get(CellKey) and update(CellKey, int));
  // returns the number of cell updates.
  template <class Map>
  std::uint64_t integrate_into(const PlacedRay& ray, Map& map) {
    if (fan_) return fan_->integrate_into(ray, map);
    return slice_->integrate_into(ray, map);
  }
  // The same, judging the ray against `prior` and writing into `target` (a refinement pass,
  // docs/map.md). The slice and laser models judge nothing: they write as above.
  template <class Prior, class Map>
  std::uint64_t integrate_into(const PlacedRay& ray, const Prior& prior, Map& target) {
    if (fan_) return fan_->integrate_into(ray, prior, target);
    return slice_->integrate_into(ray, target);
  }

  [[nodiscard]] const FanModel* fan() const { return fan_ ? &*fan_ : nullptr; }
  [[nodiscard]] const BeamModel* slice() const { return slice_ ? &*slice_ : nullptr; }

 private:
  BeamShape shape_;
  std::optional<FanModel> fan_;
  std::optional<BeamModel> slice_;
};

}  // namespace cavemap::mapping
