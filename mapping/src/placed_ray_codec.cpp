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

// A return's fields, checked to lie inside the ping's n bins from bin `from` on.
tl::expected<EchoReturn, std::string> decode_return(std::uint8_t peak, const std::uint8_t* bins,
                                                    const std::uint8_t* centroid, std::size_t n,
                                                    int from, const char* which) {
  EchoReturn e;
  e.peak = peak;
  e.first_bin = get_u16(bins);
  e.peak_bin = get_u16(bins + 2);
  e.last_bin = get_u16(bins + 4);
  e.centroid_bin = get_raw<double>(centroid);
  const bool inside = static_cast<std::size_t>(e.last_bin) < n && from <= e.first_bin &&
                      e.first_bin <= e.peak_bin && e.peak_bin <= e.last_bin &&
                      e.centroid_bin >= e.first_bin && e.centroid_bin <= e.last_bin + 1;
  if (!inside) {
    return tl::unexpected(fmt::format("ray: a {} return at bins {}..{}..{} (centre {}) in {}",
                                      which, e.first_bin, e.peak_bin, e.last_bin, e.centroid_bin,
                                      n));
  }
  return e;
}

// Bytes 108..127 (from version 3 also 128..143, from version 4 also 144..151) of a ray; n is
// its bin count.
tl::expected<std::optional<PingReading>, std::string> decode_reading(const std::uint8_t* p,
                                                                     std::size_t n) {
  const std::uint8_t flags = p[108];
  const bool v3 = p[0] >= 3;
  const bool v4 = p[0] >= 4;
  const unsigned known = v3 ? 0x1Fu : 0x0Fu;
  if ((flags & ~known) != 0 || ((flags & 1) == 0 && flags != 0) ||
      ((flags & 16) != 0 && (flags & 8) == 0)) {
    return tl::unexpected(fmt::format("ray: reading flags {:#x}", flags));
  }
  if (get_u16(p + 118) != 0) return tl::unexpected(std::string("ray: reserved reading bytes"));
  // What the flags say is absent must be zero, as the encoder writes it: a ray decodes to one
  // set of bytes only.
  const auto all_zero = [&](std::size_t from, std::size_t to) {
    return std::all_of(p + from, p + to, [](std::uint8_t b) { return b == 0; });
  };
  const std::size_t end = v4   ? kPlacedRayHeaderBytes
                          : v3 ? kPlacedRayV3HeaderBytes
                               : kPlacedRayV2HeaderBytes;
  if ((flags & 1) == 0 && !all_zero(109, end)) {
    return tl::unexpected(std::string("ray: reading fields without a reading"));
  }
  if ((flags & 8) == 0 &&
      (p[109] != 0 || !all_zero(112, 118) || !all_zero(120, 128) || (v4 && !all_zero(144, 152)))) {
    return tl::unexpected(std::string("ray: return fields without a return"));
  }
  if (v3 && p[129] != 0) return tl::unexpected(std::string("ray: reserved reading bytes"));
  if (v3 && (flags & 16) == 0 && !all_zero(128, 144)) {
    return tl::unexpected(std::string("ray: second return fields without a second return"));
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
    auto first = decode_return(p[109], p + 112, p + 120, n, 0, "first");
    if (!first) return tl::unexpected(first.error());
    r.first = *first;
  }
  if ((flags & 16) != 0) {
    auto second = decode_return(p[128], p + 130, p + 136, n, r.first->last_bin + 1, "second");
    if (!second) return tl::unexpected(second.error());
    r.second = *second;
  }
  if (v4) {
    r.wall_slope = get_raw<double>(p + 144);
    if (!std::isfinite(r.wall_slope)) {
      return tl::unexpected(fmt::format("ray: wall slope {} is not finite", r.wall_slope));
    }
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
  const bool second = ret && r->second.has_value();
  out.push_back(static_cast<std::uint8_t>((r ? 1 : 0) | (r && r->learning ? 2 : 0) |
                                          (r && r->blocked_in_near_field ? 4 : 0) | (ret ? 8 : 0) |
                                          (second ? 16 : 0)));
  out.push_back(ret ? r->first->peak : 0);
  put_u16(out, static_cast<std::uint16_t>(r ? std::clamp(r->near_field_bins, 0, 65535) : 0));
  for (const int bin : {ret ? r->first->first_bin : 0, ret ? r->first->peak_bin : 0,
                        ret ? r->first->last_bin : 0}) {
    put_u16(out, static_cast<std::uint16_t>(std::clamp(bin, 0, 65535)));
  }
  put_u16(out, 0);
  put_raw(out, ret ? r->first->centroid_bin : 0.0);
  const EchoReturn none;
  const EchoReturn& s = second ? *r->second : none;
  out.push_back(s.peak);
  out.push_back(0);
  for (const int bin : {s.first_bin, s.peak_bin, s.last_bin}) {
    put_u16(out, static_cast<std::uint16_t>(std::clamp(bin, 0, 65535)));
  }
  put_raw(out, s.centroid_bin);
  put_raw(out, ret && std::isfinite(r->wall_slope) ? r->wall_slope : 0.0);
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
  if (p[0] < 1 || p[0] > kPlacedRayFormatVersion) {
    return tl::unexpected(fmt::format("ray: format version {} (this build reads 1 to {})", p[0],
                                      kPlacedRayFormatVersion));
  }
  const std::size_t header = p[0] == 1   ? kPlacedRayV1HeaderBytes
                             : p[0] == 2 ? kPlacedRayV2HeaderBytes
                             : p[0] == 3 ? kPlacedRayV3HeaderBytes
                                         : kPlacedRayHeaderBytes;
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
