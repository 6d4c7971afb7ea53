// Logged rays (/map/rays) must decode or fail with a reason, and a ray that decodes must encode
// back to exactly the bytes it came from (an older version: to bytes that decode to the same
// ray, and encode again to themselves): `cavemap map` rebuilds maps from these.
#include <algorithm>
#include <cstdint>
#include <span>

#include "cavemap/mapping/placed_ray_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const auto ray = cavemap::mapping::decode_placed_ray(bytes);
  if (!ray) {
    if (ray.error().empty()) __builtin_trap();
    return 0;
  }
  const auto again = cavemap::mapping::encode_placed_ray(*ray);
  if (data[0] == cavemap::mapping::kPlacedRayFormatVersion) {
    if (again.size() != size || !std::equal(again.begin(), again.end(), data)) __builtin_trap();
    return 0;
  }
  const auto upgraded = cavemap::mapping::decode_placed_ray(again);
  if (!upgraded) __builtin_trap();
  if (cavemap::mapping::encode_placed_ray(*upgraded) != again) __builtin_trap();
  return 0;
}
