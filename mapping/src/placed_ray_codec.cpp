#include "cavemap/mapping/placed_ray_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace cavemap::mapping {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the ray codec writes the host's doubles as they are: little-endian hosts only");

void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}

template <typename T>
void put_raw(std::vector<std::uint8_t>& out, T v) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

template <typename T>
T get_raw(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | p[1] << 8);
}

// Bytes 108..127 of a version 2 ray; n is its bin count.
tl::expected<std::optional<PingReading>, std::string> decode_reading(const std::uint8_t* p,
                                                                     std::size_t n) {
  const std::uint8_t flags = p[108];
  if ((flags & ~0x0Fu) != 0 || ((flags & 1) == 0 && flags != 0)) {
    return tl::unexpected(fmt::format("ray: reading flags {:#x}", flags));
  }
  if (get_u16(p + 118) != 0) return tl::unexpected(std::string("ray: reserved reading bytes"));
  // What the flags say is absent must be zero, as the encoder writes it: a ray decodes to one
  // set of bytes only.
  const auto all_zero = [&](std::size_t from, std::size_t to) {
    return std::all_of(p + from, p + to, [](std::uint8_t b) { return b == 0; });
  };
  if ((flags & 1) == 0 && !all_zero(109, 128)) {
    return tl::unexpected(std::string("ray: reading fields without a reading"));
  }
  if ((flags & 8) == 0 && (p[109] != 0 || !all_zero(112, 118) || !all_zero(120, 128))) {
    return tl::unexpected(std::string("ray: return fields without a return"));
  }
  if ((flags & 1) == 0) return std::optional<PingReading>{};
  PingReading r;
  r.learning = (flags & 2) != 0;
  r.blocked_in_near_field = (flags & 4) != 0;
  r.near_field_bins = get_u16(p + 110);
  if (static_cast<std::size_t>(r.near_field_bins) > n) {
    return tl::unexpected(fmt::format("ray: a near field of {} bins in {}", r.near_field_bins, n));
  }
  if ((flags & 8) != 0) {
    EchoReturn e;
    e.peak = p[109];
    e.first_bin = get_u16(p + 112);
    e.peak_bin = get_u16(p + 114);
    e.last_bin = get_u16(p + 116);
    e.centroid_bin = get_raw<double>(p + 120);
    const bool inside = static_cast<std::size_t>(e.last_bin) < n && e.first_bin <= e.peak_bin &&
                        e.peak_bin <= e.last_bin && e.centroid_bin >= e.first_bin &&
                        e.centroid_bin <= e.last_bin + 1;
    if (!inside) {
      return tl::unexpected(fmt::format("ray: a return at bins {}..{}..{} (centre {}) in {}",
                                        e.first_bin, e.peak_bin, e.last_bin, e.centroid_bin, n));
    }
    r.first = e;
  }
  return std::optional<PingReading>{r};
}

}  // namespace

std::vector<std::uint8_t> encode_placed_ray(const PlacedRay& ray) {
  std::vector<std::uint8_t> out;
  const std::size_t n = std::min(ray.intensities.size(), kMaxPlacedRayBins);
  out.reserve(kPlacedRayHeaderBytes + n);
  out.push_back(kPlacedRayFormatVersion);
  out.push_back(0);
  put_u16(out, static_cast<std::uint16_t>(n));
  put_raw(out, ray.time_ns);
  for (const Vec3& v : {ray.origin, ray.direction, ray.plane_normal}) {
    put_raw(out, v.x);
    put_raw(out, v.y);
    put_raw(out, v.z);
  }
  put_raw(out, ray.bin_length_m);
  put_raw(out, ray.sigma_m);
  put_raw(out, ray.water_surface_z);
  const std::optional<PingReading>& r = ray.reading;
  const bool ret = r && r->first.has_value();
  out.push_back(static_cast<std::uint8_t>((r ? 1 : 0) | (r && r->learning ? 2 : 0) |
                                          (r && r->blocked_in_near_field ? 4 : 0) | (ret ? 8 : 0)));
  out.push_back(ret ? r->first->peak : 0);
  put_u16(out, static_cast<std::uint16_t>(r ? std::clamp(r->near_field_bins, 0, 65535) : 0));
  for (const int bin : {ret ? r->first->first_bin : 0, ret ? r->first->peak_bin : 0,
                        ret ? r->first->last_bin : 0}) {
    put_u16(out, static_cast<std::uint16_t>(std::clamp(bin, 0, 65535)));
  }
  put_u16(out, 0);
  put_raw(out, ret ? r->first->centroid_bin : 0.0);
  out.insert(out.end(), ray.intensities.begin(),
             ray.intensities.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

tl::expected<PlacedRay, std::string> decode_placed_ray(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kPlacedRayV1HeaderBytes) {
    return tl::unexpected(fmt::format("ray: {} bytes, shorter than the {}-byte header",
                                      bytes.size(), kPlacedRayV1HeaderBytes));
  }
  const std::uint8_t* p = bytes.data();
  if (p[0] != 1 && p[0] != kPlacedRayFormatVersion) {
    return tl::unexpected(fmt::format("ray: format version {} (this build reads 1 and {})", p[0],
                                      kPlacedRayFormatVersion));
  }
  const std::size_t header = p[0] == 1 ? kPlacedRayV1HeaderBytes : kPlacedRayHeaderBytes;
  if (bytes.size() < header) {
    return tl::unexpected(
        fmt::format("ray: {} bytes, shorter than the {}-byte header", bytes.size(), header));
  }
  if (p[1] != 0) return tl::unexpected(fmt::format("ray: reserved byte is {}, not 0", p[1]));
  const std::size_t n = static_cast<std::size_t>(p[2]) | static_cast<std::size_t>(p[3]) << 8;
  if (n == 0 || n > kMaxPlacedRayBins) {
    return tl::unexpected(fmt::format("ray: {} bins (1 .. {})", n, kMaxPlacedRayBins));
  }
  if (bytes.size() != header + n) {
    return tl::unexpected(
        fmt::format("ray: {} bytes for {} bins (expected {})", bytes.size(), n, header + n));
  }
  PlacedRay ray;
  ray.time_ns = get_raw<std::int64_t>(p + 4);
  const std::uint8_t* q = p + 12;
  for (Vec3* v : {&ray.origin, &ray.direction, &ray.plane_normal}) {
    v->x = get_raw<double>(q);
    v->y = get_raw<double>(q + 8);
    v->z = get_raw<double>(q + 16);
    q += 24;
    if (!std::isfinite(v->x) || !std::isfinite(v->y) || !std::isfinite(v->z)) {
      return tl::unexpected(std::string("ray: a position or direction is not finite"));
    }
  }
  ray.bin_length_m = get_raw<double>(p + 84);
  ray.sigma_m = get_raw<double>(p + 92);
  if (!std::isfinite(ray.bin_length_m) || ray.bin_length_m <= 0.0) {
    return tl::unexpected(fmt::format("ray: bin length {} m is not positive", ray.bin_length_m));
  }
  if (!std::isfinite(ray.sigma_m) || ray.sigma_m < 0.0) {
    return tl::unexpected(fmt::format("ray: sigma {} m is negative or not finite", ray.sigma_m));
  }
  ray.water_surface_z = p[0] == 1 ? 0.0 : get_raw<double>(p + 100);
  if (std::isinf(ray.water_surface_z)) {
    return tl::unexpected(std::string("ray: the water surface height is infinite"));
  }
  if (p[0] != 1) {
    auto reading = decode_reading(p, n);
    if (!reading) return tl::unexpected(reading.error());
    ray.reading = *reading;
  }
  ray.intensities.assign(p + header, p + header + n);
  return ray;
}

}  // namespace cavemap::mapping
