#pragma once
// The binary frames the viewer page receives over its WebSocket (docs/viewer.md, "The page's
// protocol"): occupied cells of whole bricks, and slices. Little-endian throughout.
//
// A bricks frame:
//
//   u8 kind = 1, u8 flags (bit 0 reset: drop this layer's cells first; bit 1 complete: the last
//   page of this round), u8 layer (0 measured, 1 wall fill), u8 0, u32 brick count, f64 map
//   version; then per brick: i32 x, y, z (the brick key), u16 n (occupied cells), u8 encoding,
//   u8 0, and either (encoding 0) n × u16 cell index then n × u8 value, or (encoding 1) a
//   64-byte bitmask of the 512 cells then n × u8 value in index order: whichever is smaller.
//
// A brick with n = 0 has no occupied cell any more: the page forgets it. Only cells above
// the unknown value (p > 0.5) are sent; the page applies its own, higher threshold.
//
// A slice frame: u8 kind = 2, 3 × u8 0, u32 header length, the header (JSON: axis, position,
// origin, pixel_m, width, height, ...), then width × height cell bytes, row 0 at the lowest v.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::viewer {

enum class FrameKind : std::uint8_t { bricks = 1, slice = 2 };
enum class Layer : std::uint8_t { measured = 0, fill = 1 };
inline constexpr std::uint8_t kFlagReset = 1;
inline constexpr std::uint8_t kFlagComplete = 2;
inline constexpr std::size_t kFrameHeaderBytes = 16;
inline constexpr std::size_t kBrickHeaderBytes = 16;

struct BrickPageRequest {
  std::uint64_t since = 0;                 // bricks written after this version
  std::optional<mapping::BrickKey> after;  // resume after this brick (the previous page's last)
  std::size_t max_bricks = 2048;
  std::size_t max_bytes = 4 << 20;  // stop before a page would grow past this
  bool reset = false;
  Layer layer = Layer::measured;
};

struct BrickPage {
  std::string bytes;  // the frame as sent
  std::size_t bricks = 0;
  std::size_t cells = 0;
  bool complete = true;
  std::optional<mapping::BrickKey> last;  // the page's last brick: the next page's `after`
};

// The bricks of `snap` changed after `request.since`, in the map's brick order, from just past
// `request.after`, at most max_bricks of them and about max_bytes.
[[nodiscard]] BrickPage encode_brick_page(const mapping::MapSnapshot& snap,
                                          const BrickPageRequest& request);

[[nodiscard]] std::string encode_slice_frame(const mapping::Slice& slice,
                                             const nlohmann::json& header);

}  // namespace cavemap::viewer
