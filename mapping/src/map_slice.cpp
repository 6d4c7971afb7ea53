#include "cavemap/mapping/map_slice.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <fmt/format.h>

namespace cavemap::mapping {
namespace {

std::int32_t component(const CellKey& k, int axis) {
  return axis == 0 ? k.x : axis == 1 ? k.y : k.z;
}
std::int32_t& component(BrickKey& k, int axis) {
  return axis == 0 ? k.x : axis == 1 ? k.y : k.z;
}
std::int32_t component(const BrickKey& k, int axis) {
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

// The first and last x of a brick row whose cell is known (first > last: none).
std::pair<int, int> known_span(const std::uint8_t* row) {
  constexpr int kSide = MapSnapshot::Geometry::kSide;
  if constexpr (kSide == 8 && std::endian::native == std::endian::little) {
    // Eight cells at once: a byte of `known` has its high bit set where the cell is not 128.
    std::uint64_t cells;
    std::memcpy(&cells, row, sizeof cells);
    const std::uint64_t d = cells ^ 0x8080808080808080ULL;
    const std::uint64_t known =
        (((d & 0x7F7F7F7F7F7F7F7FULL) + 0x7F7F7F7F7F7F7F7FULL) | d) & 0x8080808080808080ULL;
    if (known == 0) return {kSide, -1};
    return {std::countr_zero(known) / 8, (63 - std::countl_zero(known)) / 8};
  } else {
    int first = kSide, last = -1;
    for (int x = 0; x < kSide; ++x) {
      if (row[x] == kUnknownCell) continue;
      first = std::min(first, x);
      last = x;
    }
    return {first, last};
  }
}

}  // namespace

std::string_view to_string(SliceAxis a) {
  return kSliceAxisNames.name(a);
}

std::string_view to_string(SliceReduce r) {
  return kSliceReduceNames.name(r);
}

std::optional<SliceAxis> parse_slice_axis(std::string_view s) {
  return kSliceAxisNames.value(s);
}

std::optional<SliceReduce> parse_slice_reduce(std::string_view s) {
  return kSliceReduceNames.value(s);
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
  constexpr int kSide = G::kSide;
  std::optional<KeyBox> box;
  // A part of the tree wholly inside the box found so far cannot grow it: it is not entered, so
  // only the bricks near the box's faces are read, not the whole map (a new snapshot of a busy
  // map needs its box afresh).
  const auto may_grow = [&](std::int64_t x, std::int64_t y, std::int64_t z, std::int64_t side) {
    if (!box) return true;
    const std::int64_t cells = side * kSide;
    return x * kSide < box->lo.x || y * kSide < box->lo.y || z * kSide < box->lo.z ||
           x * kSide + cells - 1 > box->hi.x || y * kSide + cells - 1 > box->hi.y ||
           z * kSide + cells - 1 > box->hi.z;
  };
  map.for_each_brick_if(may_grow, [&](const BrickView<MapSnapshot::kBrickLog2>& b) {
    const CellKey o = b.origin();
    // The brick's own extent, a row of x at a time.
    int xlo = kSide, xhi = -1, ylo = kSide, yhi = -1, zlo = kSide, zhi = -1;
    for (int z = 0; z < kSide; ++z) {
      for (int y = 0; y < kSide; ++y) {
        const std::uint8_t* row = b.cells + (z * kSide + y) * kSide;
        const auto [first, last] = known_span(row);
        if (first > last) continue;
        xlo = std::min(xlo, first);
        xhi = std::max(xhi, last);
        ylo = std::min(ylo, y);
        yhi = std::max(yhi, y);
        zlo = std::min(zlo, z);
        zhi = z;
      }
    }
    if (xhi < 0) return;
    const CellKey lo{o.x + xlo, o.y + ylo, o.z + zlo}, hi{o.x + xhi, o.y + yhi, o.z + zhi};
    if (!box) {
      box = KeyBox{lo, hi};
      return;
    }
    box->lo = {std::min(box->lo.x, lo.x), std::min(box->lo.y, lo.y), std::min(box->lo.z, lo.z)};
    box->hi = {std::max(box->hi.x, hi.x), std::max(box->hi.y, hi.y), std::max(box->hi.z, hi.z)};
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

  // Only the allocated bricks the plane crosses are read (the tree is not entered elsewhere):
  // the work is the output's pixels plus those bricks' cells, however large the bounds. Every
  // cell outside them is unknown (128).
  using G = MapSnapshot::Geometry;
  constexpr int kLog2 = G::kLog2;
  constexpr std::int64_t kMask = G::kMask;
  BrickKey blo, bhi;
  component(blo, ua) = static_cast<std::int32_t>(u0 >> kLog2);
  component(bhi, ua) = static_cast<std::int32_t>((u1 - 1) >> kLog2);
  component(blo, va) = static_cast<std::int32_t>(v0 >> kLog2);
  component(bhi, va) = static_cast<std::int32_t>((v1 - 1) >> kLog2);
  component(blo, na) = component(bhi, na) = s.layer >> kLog2;
  // A cell's offset in its brick: x fastest, then y, then z.
  const int shift_u = kLog2 * ua, shift_v = kLog2 * va;
  const std::int64_t layer_offset = (std::int64_t{s.layer} & kMask) << (kLog2 * na);
  const std::size_t w = static_cast<std::size_t>(width);

  // The part of a brick inside the plane's range, as cell ranges [lo, hi) along u and v.
  struct Span {
    std::int64_t u_lo, u_hi, v_lo, v_hi;
  };
  // The lambdas take the axes by value: a structured binding cannot be captured before C++20
  // (clang 14 refuses it even in C++20 mode).
  const auto span_of = [&, u_axis = ua, v_axis = va](const BrickKey& key) {
    const std::int64_t bu = std::int64_t{component(key, u_axis)} << kLog2;
    const std::int64_t bv = std::int64_t{component(key, v_axis)} << kLog2;
    return Span{std::max(u0, bu), std::min(u1, bu + G::kSide), std::max(v0, bv),
                std::min(v1, bv + G::kSide)};
  };
  const auto cell_of = [&](const std::uint8_t* cells, std::int64_t u, std::int64_t v) {
    return cells[layer_offset + ((u & kMask) << shift_u) + ((v & kMask) << shift_v)];
  };

  // A long slice stops when its request is cancelled (shutdown, a client gone): checked per
  // brick, so the wait is one brick's cells.
  bool cancelled = false;
  const auto stop_now = [&] {
    if (!cancelled && req.cancel != nullptr && req.cancel->load(std::memory_order_relaxed)) {
      cancelled = true;
    }
    return cancelled;
  };
  if (f == 1) {
    // One cell per pixel: the bricks' cells are copied in, the rest stays unknown.
    map.for_each_brick_in(blo, bhi, [&](const BrickView<MapSnapshot::kBrickLog2>& b) {
      if (stop_now()) return;
      const Span sp = span_of(b.key);
      for (std::int64_t v = sp.v_lo; v < sp.v_hi; ++v) {
        std::uint8_t* out = s.cells.data() + static_cast<std::size_t>(v - v0) * w;
        for (std::int64_t u = sp.u_lo; u < sp.u_hi; ++u) {
          out[static_cast<std::size_t>(u - u0)] = cell_of(b.cells, u, v);
        }
      }
    });
    if (cancelled) return tl::unexpected(std::string("cancelled"));
    return s;
  }

  // factor × factor cells per pixel: each pixel collects its known cells' count, sum and
  // maximum; its unknown cells (factor² less the known ones, fewer at the far edges) add 128
  // each to the mean and make the maximum at least 128.
  std::vector<std::uint32_t> known_cells(pixels, 0U), sum;
  if (req.reduce == SliceReduce::mean) sum.assign(pixels, 0U);
  std::fill(s.cells.begin(), s.cells.end(), std::uint8_t{0});
  std::array<std::size_t, G::kSide> column{}, row{};
  map.for_each_brick_in(blo, bhi, [&](const BrickView<MapSnapshot::kBrickLog2>& b) {
    if (stop_now()) return;
    const Span sp = span_of(b.key);
    for (std::int64_t u = sp.u_lo; u < sp.u_hi; ++u) {
      column[static_cast<std::size_t>(u - sp.u_lo)] = static_cast<std::size_t>((u - u0) / f);
    }
    for (std::int64_t v = sp.v_lo; v < sp.v_hi; ++v) {
      row[static_cast<std::size_t>(v - sp.v_lo)] = static_cast<std::size_t>((v - v0) / f) * w;
    }
    for (std::int64_t v = sp.v_lo; v < sp.v_hi; ++v) {
      const std::size_t r = row[static_cast<std::size_t>(v - sp.v_lo)];
      for (std::int64_t u = sp.u_lo; u < sp.u_hi; ++u) {
        const std::size_t i = r + column[static_cast<std::size_t>(u - sp.u_lo)];
        const std::uint8_t c = cell_of(b.cells, u, v);
        ++known_cells[i];
        s.cells[i] = std::max(s.cells[i], c);
        if (!sum.empty()) sum[i] += c;
      }
    }
  });
  if (cancelled) return tl::unexpected(std::string("cancelled"));
  for (std::int64_t r = 0; r < height; ++r) {
    const std::int64_t rv0 = v0 + r * f, rows = std::min(v1, rv0 + f) - rv0;
    for (std::int64_t c = 0; c < width; ++c) {
      const std::int64_t cu0 = u0 + c * f, cols = std::min(u1, cu0 + f) - cu0;
      const auto n = static_cast<std::uint32_t>(cols * rows);
      const auto i = static_cast<std::size_t>(r) * w + static_cast<std::size_t>(c);
      const std::uint32_t unknown = n - known_cells[i];
      if (req.reduce == SliceReduce::max) {
        if (unknown > 0) s.cells[i] = std::max(s.cells[i], kUnknownCell);
        continue;
      }
      s.cells[i] =
          static_cast<std::uint8_t>((sum[i] + std::uint32_t{kUnknownCell} * unknown + n / 2) / n);
    }
  }
  return s;
}

}  // namespace cavemap::mapping
