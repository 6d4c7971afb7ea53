#pragma once
// One plane of the map as a 2-D image: what the API's `slice` request, `cavemap slice` and the
// PNG slice stack of `cavemap export` share (docs/api.md, "Slices").
//
// A slice is one cell layer thick, perpendicular to an axis, at a position in metres. Its plane
// has two axes (u, v): for a z slice (x, y), for a y slice (x, z), for an x slice (y, z), so that
// v is "up" on every vertical slice and "north" on the horizontal one. Output pixels cover
// factor × factor cells of the plane, reduced by max (the most occupied cell wins: walls stay
// visible when zoomed out) or mean (unknown cells count as 128). Pixels are row-major, row 0 at
// the lowest v, and pixel (c, r) has its lower corner at origin + (c, r) · pixel_m.

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping {

enum class SliceAxis { x, y, z };
enum class SliceReduce { max, mean };
inline constexpr EnumNames<SliceAxis, 3> kSliceAxisNames{
    {{{SliceAxis::x, "x"}, {SliceAxis::y, "y"}, {SliceAxis::z, "z"}}}};
inline constexpr EnumNames<SliceReduce, 2> kSliceReduceNames{
    {{{SliceReduce::max, "max"}, {SliceReduce::mean, "mean"}}}};

[[nodiscard]] std::string_view to_string(SliceAxis a);
[[nodiscard]] std::string_view to_string(SliceReduce r);
[[nodiscard]] std::optional<SliceAxis> parse_slice_axis(std::string_view s);
[[nodiscard]] std::optional<SliceReduce> parse_slice_reduce(std::string_view s);
// The plane's (u, v) axes for a slice across `a`, as indices into (x, y, z); then the normal.
[[nodiscard]] std::array<int, 3> plane_axes(SliceAxis a);
[[nodiscard]] char axis_name(int index);  // 'x', 'y', 'z'

// The smallest box of cell keys holding every known cell (inclusive), or none for an empty map.
struct KeyBox {
  CellKey lo, hi;
};
[[nodiscard]] std::optional<KeyBox> known_cell_box(const MapSnapshot& map);

// The cells one slice the daemon serves may read (the map API's and the viewer's), whatever its
// factor: about a second of work on the build machine (docs/api.md), 5,800 × 5,800 cells, a
// 580 m square at 0.1 m.
inline constexpr std::uint64_t kMaxServedSliceCells = std::uint64_t{1} << 25;

struct SliceRequest {
  SliceAxis axis = SliceAxis::z;
  double position_m = 0;
  // In the plane's metres: u_min, v_min, u_max, v_max. None: the known cells' extent.
  std::optional<std::array<double, 4>> bounds;
  int factor = 1;  // output pixel = factor × factor cells
  SliceReduce reduce = SliceReduce::max;
  std::uint64_t max_pixels = std::uint64_t{1} << 22;  // refuse larger outputs (clear error)
  // The work bound: cells the slice reads (the plane's cells under the bounds, whatever the
  // factor). A larger request is refused before any is read.
  std::uint64_t max_cells = std::numeric_limits<std::uint64_t>::max();
  // Narrow the bounds to the known cells' extent, on the bounds' own pixel grid: the reply
  // covers only the part of the map that holds something (origin, width, height say where).
  bool clip_to_known = false;
  // Checked once per row of cells: when set, the slice stops with an error ("cancelled").
  const std::atomic<bool>* cancel = nullptr;
};

struct Slice {
  SliceAxis axis = SliceAxis::z;
  double position_m = 0;   // as asked
  std::int32_t layer = 0;  // the cell key along the axis
  double pixel_m = 0;      // factor · resolution
  int factor = 1;
  SliceReduce reduce = SliceReduce::max;
  double origin_u = 0, origin_v = 0;  // metres, lower corner of pixel (0, 0)
  int width = 0, height = 0;
  std::vector<std::uint8_t> cells;  // width · height values, row-major, row 0 at the lowest v
  std::uint64_t map_version = 0;

  [[nodiscard]] std::uint8_t at(int column, int row) const {
    return cells[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(column)];
  }
};

// Errors name what was wrong: an axis position outside the map, bounds that are not a box, a
// factor out of range, an output over max_pixels. `known` is the map's known_cell_box() (the
// caller may have it cached); an empty map cannot be sliced.
[[nodiscard]] tl::expected<Slice, std::string> extract_slice(const MapSnapshot& map,
                                                             const SliceRequest& request,
                                                             const std::optional<KeyBox>& known);
[[nodiscard]] tl::expected<Slice, std::string> extract_slice(const MapSnapshot& map,
                                                             const SliceRequest& request);

}  // namespace cavemap::mapping
