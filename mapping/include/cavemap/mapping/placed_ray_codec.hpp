#pragma once
// PlacedRay as bytes: what the acquisition log records on its `/map/rays` channel, so that
// `cavemap map` can rebuild, offline and bit for bit, the map the live daemon built
// (docs/map.md "Reproducing the live map").
//
// Version 4, little-endian, 152 + n bytes:
//
//   offset size
//        0    1  format version (4)
//        1    1  zero (reserved)
//        2    2  bin count n (1 .. kMaxPlacedRayBins)
//        4    8  time, UTC ns (i64)
//       12   72  origin, direction, plane normal: 9 × f64 (x, y, z each)
//       84    8  bin length, m (f64)
//       92    8  sigma, m (f64)
//      100    8  water surface height z, m (f64; NaN: unknown)
//      108    1  the echo detector's reading: bit 0 present, 1 learning, 2 blocked in the near
//                field, 3 a return, 4 a second return (the fields below are zero when their
//                bit is clear)
//      109    1  the return's peak intensity
//      110    2  near-field bins
//      112    6  the return's first, peak and last bin (3 × u16)
//      118    2  zero (reserved)
//      120    8  the return's centre of power, bins (f64)
//      128    1  the second return's peak intensity
//      129    1  zero (reserved)
//      130    6  the second return's first, peak and last bin (3 × u16), after the first's last
//      136    8  the second return's centre of power, bins (f64)
//      144    8  the wall's slope across the beam at the first return, m per radian (f64,
//                finite; zero without a return)
//      152    n  intensities
//
// Version 3 is version 4 without the slope (144 + n bytes: it decodes with slope 0); version 2
// is version 3 without the second return (128 + n bytes); version 1 is version 2
// without the surface height (100 + n bytes). Only the pose estimator
// wrote version 1 rays, in a frame whose z = 0 is the sea surface, so they decode with the
// surface at z = 0.
//
// The decoder refuses anything it would not have written: another version, a length that does
// not match n, non-finite numbers (but for an unknown surface), a bin length that is not
// positive.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping {

inline constexpr std::uint8_t kPlacedRayFormatVersion = 4;
inline constexpr std::size_t kPlacedRayHeaderBytes = 152;
inline constexpr std::size_t kPlacedRayV3HeaderBytes = 144;
inline constexpr std::size_t kPlacedRayV2HeaderBytes = 128;
inline constexpr std::size_t kPlacedRayV1HeaderBytes = 100;
// The largest SeaNet ping has 1500 bins (DST, docs/protocols/seanet.md §7); anything past this is
// not a ray.
inline constexpr std::size_t kMaxPlacedRayBins = 4096;

[[nodiscard]] std::vector<std::uint8_t> encode_placed_ray(const PlacedRay& ray);
// The error names what is wrong ("ray: 57 bytes, shorter than the 100-byte header").
[[nodiscard]] tl::expected<PlacedRay, std::string> decode_placed_ray(
    std::span<const std::uint8_t> bytes);

}  // namespace cavemap::mapping
