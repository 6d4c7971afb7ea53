#include "cavemap/mapping/map_slice.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace cavemap::mapping {
namespace {

std::int32_t& component(CellKey& k, int axis) {
  return axis == 0 ? k.x : axis == 1 ? k.y : k.z;
}
std::int32_t component(const CellKey& k, int axis) {
  return axis == 0 ? k.x : axis == 1 ? k.y : k.z;
}

// A coordinate in metres to a cell index, refusing what does not fit an int32 key.
std::optional<std::int64_t> cell_index(double metres, double resolution) {
  const double f = std::floor(metres / resolution);
  if (!(f >= static_cast<double>(std::numeric_limits<std::int32_t>::min()) &&
        f <= static_cast<double>(std::numeric_limits<std::int32_t>::max()))) {
    return std::nullopt;
  }
  return static_cast<std::int64_t>(f);
}

}  // namespace

std::string_view to_string(SliceAxis a) {
  switch (a) {
    case SliceAxis::x:
      return "x";
    case SliceAxis::y:
      return "y";
    case SliceAxis::z:
      return "z";
  }
  return "?";
}

std::string_view to_string(SliceReduce r) {
  return r == SliceReduce::max ? "max" : "mean";
}

std::optional<SliceAxis> parse_slice_axis(std::string_view s) {
  if (s == "x") return SliceAxis::x;
  if (s == "y") return SliceAxis::y;
  if (s == "z") return SliceAxis::z;
  return std::nullopt;
}

std::optional<SliceReduce> parse_slice_reduce(std::string_view s) {
  if (s == "max") return SliceReduce::max;
  if (s == "mean") return SliceReduce::mean;
  return std::nullopt;
}

std::array<int, 3> plane_axes(SliceAxis a) {
  switch (a) {
    case SliceAxis::x:
      return {1, 2, 0};
    case SliceAxis::y:
      return {0, 2, 1};
    case SliceAxis::z:
      return {0, 1, 2};
  }
  return {0, 1, 2};
}

char axis_name(int index) {
  return static_cast<char>('x' + index);
}

std::optional<KeyBox> known_cell_box(const MapSnapshot& map) {
  using G = MapSnapshot::Geometry;
  std::optional<KeyBox> box;
  map.for_each_brick([&](const BrickView<MapSnapshot::kBrickLog2>& b) {
    for (int i = 0; i < G::kCells; ++i) {
      if (b.cells[i] == kUnknownCell) continue;
      const CellKey k = G::cell_at(b.key, i);
      if (!box) {
        box = KeyBox{k, k};
        continue;
      }
      box->lo = {std::min(box->lo.x, k.x), std::min(box->lo.y, k.y), std::min(box->lo.z, k.z)};
      box->hi = {std::max(box->hi.x, k.x), std::max(box->hi.y, k.y), std::max(box->hi.z, k.z)};
    }
  });
  return box;
}

tl::expected<Slice, std::string> extract_slice(const MapSnapshot& map,
                                               const SliceRequest& request) {
  return extract_slice(map, request, known_cell_box(map));
}

tl::expected<Slice, std::string> extract_slice(const MapSnapshot& map, const SliceRequest& req,
                                               const std::optional<KeyBox>& known) {
  if (!known) return tl::unexpected(std::string("the map has no known cells yet"));
  const double res = map.resolution();
  const auto [ua, va, na] = plane_axes(req.axis);
  const char an = axis_name(na);
  if (req.factor < 1 || req.factor > 1024) {
    return tl::unexpected(fmt::format("factor {} is outside 1..1024", req.factor));
  }
  if (!std::isfinite(req.position_m)) {
    return tl::unexpected(fmt::format("{} is not a finite number", an));
  }
  const auto layer = cell_index(req.position_m, res);
  const std::int32_t lo_n = component(known->lo, na), hi_n = component(known->hi, na);
  if (!layer || *layer < lo_n || *layer > hi_n) {
    return tl::unexpected(fmt::format("{} = {} m is outside the map ({} from {} to {} m)", an,
                                      req.position_m, an, static_cast<double>(lo_n) * res,
                                      static_cast<double>(hi_n + 1) * res));
  }

  // The plane's cell range [u0, u1) × [v0, v1).
  std::int64_t u0 = component(known->lo, ua), v0 = component(known->lo, va);
  std::int64_t u1 = std::int64_t{component(known->hi, ua)} + 1;
  std::int64_t v1 = std::int64_t{component(known->hi, va)} + 1;
  if (req.bounds) {
    const auto& b = *req.bounds;
    for (const double d : b) {
      if (!std::isfinite(d)) return tl::unexpected(std::string("bounds must be finite numbers"));
    }
    if (!(b[0] < b[2] && b[1] < b[3])) {
      return tl::unexpected(fmt::format(
          "bounds [{}, {}, {}, {}] are not a box: want [{}_min, {}_min, {}_max, {}_max] with "
          "min < max",
          b[0], b[1], b[2], b[3], axis_name(ua), axis_name(va), axis_name(ua), axis_name(va)));
    }
    // Bounds on cell boundaries select exactly the cells between them, whatever the rounding of
    // the division (0.3 / 0.1 = 2.9999999999999996): edges within a relative 1e-12 of a
    // boundary are on it. The max edge is exclusive.
    const auto edge = [res](double m, bool upper) -> std::optional<std::int64_t> {
      const double x = m / res;
      const double tol = 1e-12 * std::max(1.0, std::abs(x));
      const double k = upper ? std::ceil(x - tol) : std::floor(x + tol);
      if (!(k >= static_cast<double>(std::numeric_limits<std::int32_t>::min()) &&
            k <= static_cast<double>(std::numeric_limits<std::int32_t>::max()) + 1.0)) {
        return std::nullopt;
      }
      return static_cast<std::int64_t>(k);
    };
    const auto bu0 = edge(b[0], false), bv0 = edge(b[1], false);
    const auto bu1 = edge(b[2], true), bv1 = edge(b[3], true);
    if (!bu0 || !bv0 || !bu1 || !bv1) {
      return tl::unexpected(std::string("bounds lie beyond the map's 32-bit cell range"));
    }
    u0 = *bu0;
    v0 = *bv0;
    u1 = *bu1;
    v1 = *bv1;
  }
  const std::int64_t f = req.factor;
  if (req.clip_to_known && req.bounds) {
    // Whole pixels of the requested grid, from the first that holds a known cell to the last.
    const std::int64_t ku0 = component(known->lo, ua), ku1 = component(known->hi, ua) + 1LL;
    const std::int64_t kv0 = component(known->lo, va), kv1 = component(known->hi, va) + 1LL;
    if (ku1 <= u0 || ku0 >= u1 || kv1 <= v0 || kv0 >= v1) {
      return tl::unexpected(fmt::format(
          "the bounds hold no known cell: the map spans {} {} to {} m and {} {} to {} m",
          axis_name(ua), static_cast<double>(ku0) * res, static_cast<double>(ku1) * res,
          axis_name(va), static_cast<double>(kv0) * res, static_cast<double>(kv1) * res));
    }
    const auto clip = [f](std::int64_t& lo, std::int64_t& hi, std::int64_t klo, std::int64_t khi) {
      if (klo > lo) lo += (klo - lo) / f * f;
      if (khi < hi) hi = std::min(hi, lo + (khi - lo + f - 1) / f * f);
    };
    clip(u0, u1, ku0, ku1);
    clip(v0, v1, kv0, kv1);
  }
  // The work: every cell of the plane under the bounds is read, whatever the factor.
  if (const auto cells_u = static_cast<std::uint64_t>(u1 - u0),
      cells_v = static_cast<std::uint64_t>(v1 - v0);
      cells_u > req.max_cells || (cells_u > 0 && cells_v > req.max_cells / cells_u)) {
    return tl::unexpected(fmt::format(
        "slice too costly: it would read {} × {} cells, the limit is {} cells whatever the "
        "factor; give smaller bounds",
        cells_u, cells_v, req.max_cells));
  }
  const std::int64_t width = (u1 - u0 + f - 1) / f, height = (v1 - v0 + f - 1) / f;
  // Either side alone over the limit is refused before the product, which could overflow.
  const bool huge = static_cast<std::uint64_t>(width) > req.max_pixels ||
                    static_cast<std::uint64_t>(height) > req.max_pixels;
  const auto pixels = huge ? std::numeric_limits<std::uint64_t>::max()
                           : static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  if (huge) {
    return tl::unexpected(
        fmt::format("slice too big: {} × {} pixels, the limit is {} pixels; give smaller bounds "
                    "or a larger factor",
                    width, height, req.max_pixels));
  }
  if (pixels > req.max_pixels) {
    return tl::unexpected(fmt::format(
        "slice too big: {} × {} = {} pixels, the limit is {}; give smaller bounds or a larger "
        "factor (factor {} gives about {} × {})",
        width, height, pixels, req.max_pixels, f * 2, (width + 1) / 2, (height + 1) / 2));
  }

  Slice s;
  s.axis = req.axis;
  s.position_m = req.position_m;
  s.layer = static_cast<std::int32_t>(*layer);
  s.factor = req.factor;
  s.pixel_m = res * static_cast<double>(f);
  s.reduce = req.reduce;
  s.origin_u = static_cast<double>(u0) * res;
  s.origin_v = static_cast<double>(v0) * res;
  s.width = static_cast<int>(width);
  s.height = static_cast<int>(height);
  s.map_version = map.version();
  s.cells.assign(pixels, kUnknownCell);

  // Row by row of cells: along u consecutive cells share a brick (the accessor's fast path).
  auto acc = map.accessor();
  std::vector<std::uint32_t> sum(static_cast<std::size_t>(width));
  std::vector<std::uint8_t> best(static_cast<std::size_t>(width));
  CellKey k;
  component(k, na) = s.layer;
  for (std::int64_t r = 0; r < height; ++r) {
    std::fill(sum.begin(), sum.end(), 0U);
    std::fill(best.begin(), best.end(), std::uint8_t{0});
    const std::int64_t rv0 = v0 + r * f, rv1 = std::min(v1, rv0 + f);
    for (std::int64_t v = rv0; v < rv1; ++v) {
      if (req.cancel != nullptr && req.cancel->load(std::memory_order_relaxed)) {
        return tl::unexpected(std::string("cancelled"));
      }
      component(k, va) = static_cast<std::int32_t>(v);
      for (std::int64_t u = u0; u < u1; ++u) {
        component(k, ua) = static_cast<std::int32_t>(u);
        const std::uint8_t c = acc.get(k);
        const auto col = static_cast<std::size_t>((u - u0) / f);
        sum[col] += c;
        best[col] = std::max(best[col], c);
      }
    }
    std::uint8_t* out = s.cells.data() + static_cast<std::size_t>(r * width);
    for (std::int64_t c = 0; c < width; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      if (req.reduce == SliceReduce::max) {
        out[ci] = best[ci];
        continue;
      }
      // Pixels at the far edges may cover fewer cells.
      const std::int64_t cu0 = u0 + c * f, cu1 = std::min(u1, cu0 + f);
      const auto n = static_cast<std::uint32_t>((cu1 - cu0) * (rv1 - rv0));
      out[ci] = static_cast<std::uint8_t>((sum[ci] + n / 2) / n);
    }
  }
  return s;
}

}  // namespace cavemap::mapping
