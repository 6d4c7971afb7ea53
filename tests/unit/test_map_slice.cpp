// Map slices (mapping/map_slice.hpp): every pixel against the cells it covers, the three axes,
// bounds, factors with max and mean, and every error path; base64 both ways.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/protocol/api/base64.hpp"

namespace cavemap::mapping {
namespace {

OctreeMap random_map(unsigned seed, int n = 4000) {
  OctreeMap m;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> coord(-30, 29), value(0, 255);
  for (int i = 0; i < n; ++i) {
    m.set({coord(rng), coord(rng), coord(rng) / 3}, static_cast<std::uint8_t>(value(rng)));
  }
  return m;
}

std::int32_t comp(const CellKey& k, int a) {
  return a == 0 ? k.x : a == 1 ? k.y : k.z;
}

TEST(MapSlice, EveryPixelIsTheReductionOfItsCells) {
  OctreeMap m = random_map(1);
  const MapSnapshot snap = m.snapshot();
  const auto box = known_cell_box(snap);
  ASSERT_TRUE(box);
  const double res = snap.resolution();
  for (const SliceAxis axis : {SliceAxis::x, SliceAxis::y, SliceAxis::z}) {
    for (const int factor : {1, 3}) {
      for (const SliceReduce reduce : {SliceReduce::max, SliceReduce::mean}) {
        SCOPED_TRACE(testing::Message()
                     << to_string(axis) << " factor " << factor << " " << to_string(reduce));
        SliceRequest req;
        req.axis = axis;
        req.position_m = 0.05;  // layer 0 at 0.1 m cells
        req.factor = factor;
        req.reduce = reduce;
        auto s = extract_slice(snap, req);
        ASSERT_TRUE(s) << s.error();
        const auto [ua, va, na] = plane_axes(axis);
        EXPECT_EQ(s->layer, 0);
        EXPECT_DOUBLE_EQ(s->origin_u, comp(box->lo, ua) * res);
        EXPECT_DOUBLE_EQ(s->origin_v, comp(box->lo, va) * res);
        const int cells_u = comp(box->hi, ua) - comp(box->lo, ua) + 1;
        EXPECT_EQ(s->width, (cells_u + factor - 1) / factor);
        for (int r = 0; r < s->height; ++r) {
          for (int c = 0; c < s->width; ++c) {
            int best = 0, sum = 0, n = 0;
            for (int dv = 0; dv < factor; ++dv) {
              for (int du = 0; du < factor; ++du) {
                const int u = comp(box->lo, ua) + c * factor + du;
                const int v = comp(box->lo, va) + r * factor + dv;
                if (u > comp(box->hi, ua) || v > comp(box->hi, va)) continue;
                CellKey k;
                (ua == 0 ? k.x : ua == 1 ? k.y : k.z) = u;
                (va == 0 ? k.x : va == 1 ? k.y : k.z) = v;
                (na == 0 ? k.x : na == 1 ? k.y : k.z) = 0;
                const int val = snap.get(k);
                best = std::max(best, val);
                sum += val;
                ++n;
              }
            }
            const int want = reduce == SliceReduce::max ? best : (sum + n / 2) / n;
            ASSERT_EQ(s->at(c, r), want) << "pixel " << c << "," << r;
          }
        }
      }
    }
  }
}

// The reference: every pixel from its cells, one snapshot.get() each.
std::vector<std::uint8_t> reference_slice(const MapSnapshot& snap, const Slice& s, std::int64_t u1,
                                          std::int64_t v1) {
  const auto [ua, va, na] = plane_axes(s.axis);
  const double res = snap.resolution();
  const auto u0 = static_cast<std::int64_t>(std::llround(s.origin_u / res));
  const auto v0 = static_cast<std::int64_t>(std::llround(s.origin_v / res));
  std::vector<std::uint8_t> out;
  for (int r = 0; r < s.height; ++r) {
    for (int c = 0; c < s.width; ++c) {
      int best = 0, sum = 0, n = 0;
      for (std::int64_t v = v0 + r * s.factor; v < std::min(v1, v0 + (r + 1) * s.factor); ++v) {
        for (std::int64_t u = u0 + c * s.factor; u < std::min(u1, u0 + (c + 1) * s.factor); ++u) {
          CellKey k;
          (ua == 0 ? k.x : ua == 1 ? k.y : k.z) = static_cast<std::int32_t>(u);
          (va == 0 ? k.x : va == 1 ? k.y : k.z) = static_cast<std::int32_t>(v);
          (na == 0 ? k.x : na == 1 ? k.y : k.z) = s.layer;
          const int val = snap.get(k);
          best = std::max(best, val);
          sum += val;
          ++n;
        }
      }
      out.push_back(
          static_cast<std::uint8_t>(s.reduce == SliceReduce::max ? best : (sum + n / 2) / n));
    }
  }
  return out;
}

TEST(MapSlice, BrickWiseExtractionEqualsCellByCellReading) {
  // Cells across negative and positive bricks, a brick holding only unknown cells, free cells
  // (below 128, which the maximum must not hide behind unknown ones), and bounds that reach
  // past the map on every side and cut bricks anywhere.
  OctreeMap m;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-45, 44), value(0, 255);
  for (int i = 0; i < 20000; ++i) {
    m.set({coord(rng), coord(rng), coord(rng) / 4}, static_cast<std::uint8_t>(value(rng)));
  }
  for (int x = 0; x < 8; ++x) m.set({x + 64, 3, 1}, 20);  // free cells in a row
  m.set({-100, -100, 2}, 200);
  m.set({-100, -100, 2}, kUnknownCell);  // allocated, all unknown
  const MapSnapshot snap = m.snapshot();
  for (const SliceAxis axis : {SliceAxis::x, SliceAxis::y, SliceAxis::z}) {
    for (const int factor : {1, 2, 7, 8, 9, 16}) {
      for (const SliceReduce reduce : {SliceReduce::max, SliceReduce::mean}) {
        for (const double pos : {-0.35, 0.05, 0.15}) {
          SCOPED_TRACE(testing::Message() << to_string(axis) << " factor " << factor << " "
                                          << to_string(reduce) << " at " << pos);
          SliceRequest req;
          req.axis = axis;
          req.position_m = pos;
          req.factor = factor;
          req.reduce = reduce;
          req.bounds = std::array<double, 4>{-6.03, -5.51, 7.77, 6.2};
          auto s = extract_slice(snap, req);
          ASSERT_TRUE(s) << s.error();
          // u in [-61, 78), v in [-56, 62): the bounds' cells (the max edges are exclusive).
          EXPECT_EQ(reference_slice(snap, *s, 78, 62), s->cells);
        }
      }
    }
  }
}

TEST(MapSlice, KnownCellBoxIsTheExtentOfTheKnownCells) {
  for (const unsigned seed : {1U, 2U, 3U}) {
    OctreeMap m;
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> coord(-70, 69), n(1, 400);
    const int cells = n(rng);
    std::optional<KeyBox> want;
    for (int i = 0; i < cells; ++i) {
      const CellKey k{coord(rng), coord(rng), coord(rng)};
      m.set(k, 7);
      if (!want) want = KeyBox{k, k};
      want->lo = {std::min(want->lo.x, k.x), std::min(want->lo.y, k.y), std::min(want->lo.z, k.z)};
      want->hi = {std::max(want->hi.x, k.x), std::max(want->hi.y, k.y), std::max(want->hi.z, k.z)};
    }
    m.set({500, 500, 500}, 9);
    m.set({500, 500, 500}, kUnknownCell);  // an allocated brick adds nothing while unknown
    const auto box = known_cell_box(m.snapshot());
    ASSERT_TRUE(box);
    EXPECT_EQ(box->lo, want->lo) << seed;
    EXPECT_EQ(box->hi, want->hi) << seed;
  }
}

TEST(MapSlice, BoundsSelectTheCellsAndMayReachIntoUnknownSpace) {
  OctreeMap m;
  m.set({0, 0, 0}, 200);
  m.set({4, 2, 0}, 10);
  const MapSnapshot snap = m.snapshot();
  SliceRequest req;
  req.position_m = 0.01;
  req.bounds = std::array<double, 4>{-0.2, -0.1, 0.5, 0.3};  // cells u -2..4, v -1..2
  auto s = extract_slice(snap, req);
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->width, 7);
  EXPECT_EQ(s->height, 4);
  EXPECT_DOUBLE_EQ(s->origin_u, -0.2);
  EXPECT_DOUBLE_EQ(s->origin_v, -0.1);
  EXPECT_EQ(s->at(2, 1), 200);
  EXPECT_EQ(s->at(6, 3), 10);
  EXPECT_EQ(s->at(0, 0), kUnknownCell);
  // Edges whose division rounds off a boundary (0.3 / 0.1 = 2.9999999999999996, 1.1 / 0.1 =
  // 11.000000000000002) still select whole cells: u 3..10, v 3..10.
  req.bounds = std::array<double, 4>{0.3, 0.3, 1.1, 1.1};
  s = extract_slice(snap, req);
  ASSERT_TRUE(s) << s.error();
  EXPECT_EQ(s->width, 8);
  EXPECT_EQ(s->height, 8);
  EXPECT_NEAR(s->origin_u, 0.3, 1e-12);
}

TEST(MapSlice, ErrorsNameWhatIsWrong) {
  OctreeMap empty;
  const MapSnapshot none = empty.snapshot();
  auto e = extract_slice(none, SliceRequest{});
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("no known cells"), std::string::npos) << e.error();

  OctreeMap m;
  m.set({0, 0, 0}, 200);
  m.set({99, 99, 0}, 200);
  const MapSnapshot snap = m.snapshot();
  SliceRequest req;
  req.position_m = 5.0;  // z layer 50: the map has only layer 0
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("outside the map (z from 0 to 0.1 m)"), std::string::npos) << e.error();

  req.position_m = std::nan("");
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("not a finite number"), std::string::npos) << e.error();

  req.position_m = 0;
  req.bounds = std::array<double, 4>{1, 0, 0, 1};
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("not a box"), std::string::npos) << e.error();

  req.bounds = std::array<double, 4>{0, 0, 1e300, 1};
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("32-bit"), std::string::npos) << e.error();

  // 2·10^9 cells a side: refused on one side alone, before the product.
  req.bounds = std::array<double, 4>{-1e8, -1e8, 1e8, 1e8};
  req.factor = 1;
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("slice too big: 2000000000 × 2000000000 pixels"), std::string::npos)
      << e.error();

  req.bounds.reset();
  req.max_pixels = 100 * 100 - 1;
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("slice too big: 100 × 100 = 10000 pixels, the limit is 9999"),
            std::string::npos)
      << e.error();
  req.factor = 2;  // what the message suggests fits
  EXPECT_TRUE(extract_slice(snap, req));

  req.factor = 0;
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("factor 0"), std::string::npos) << e.error();
}

// Clipped bounds are a window of the unclipped slice: the same pixels, on the same grid, only
// those that can hold a known cell.
TEST(MapSlice, ClippedBoundsKeepThePixelGridAndEveryKnownPixel) {
  OctreeMap m = random_map(3);
  const MapSnapshot snap = m.snapshot();
  for (const int f : {1, 3, 7}) {
    for (const SliceReduce reduce : {SliceReduce::max, SliceReduce::mean}) {
      SliceRequest req;
      req.position_m = 0.05;
      req.factor = f;
      req.reduce = reduce;
      req.bounds = std::array<double, 4>{-7.05, -4.0, 6.3, 9.1};
      const auto whole = extract_slice(snap, req);
      req.clip_to_known = true;
      const auto clipped = extract_slice(snap, req);
      ASSERT_TRUE(whole && clipped) << f;
      EXPECT_LT(clipped->width, whole->width);
      EXPECT_LT(clipped->height, whole->height);
      const double dc = (clipped->origin_u - whole->origin_u) / whole->pixel_m;
      const double dr = (clipped->origin_v - whole->origin_v) / whole->pixel_m;
      ASSERT_NEAR(dc, std::round(dc), 1e-9);
      ASSERT_NEAR(dr, std::round(dr), 1e-9);
      const int c0 = static_cast<int>(std::lround(dc)), r0 = static_cast<int>(std::lround(dr));
      for (int r = 0; r < whole->height; ++r) {
        for (int c = 0; c < whole->width; ++c) {
          const bool inside =
              c >= c0 && c < c0 + clipped->width && r >= r0 && r < r0 + clipped->height;
          if (inside) {
            ASSERT_EQ(clipped->at(c - c0, r - r0), whole->at(c, r)) << c << "," << r;
          } else {
            ASSERT_EQ(whole->at(c, r), kUnknownCell) << "a known pixel was clipped off";
          }
        }
      }
    }
  }
  SliceRequest far;
  far.clip_to_known = true;
  far.bounds = std::array<double, 4>{100, 100, 200, 200};
  const auto e = extract_slice(snap, far);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("the bounds hold no known cell: the map spans x -3 to 3 m"),
            std::string::npos)
      << e.error();
}

// The work bound counts the cells read, not the pixels written: a large factor does not help.
TEST(MapSlice, TheCellBudgetIsCheckedBeforeAnyCellIsRead) {
  OctreeMap m;
  m.set({-200, -200, 0}, 200);
  m.set({200, 200, 0}, 200);
  const MapSnapshot snap = m.snapshot();
  SliceRequest req;
  req.factor = 1024;
  req.max_cells = 401 * 401 - 1;
  auto e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("it would read 401 × 401 cells, the limit is 160800 cells"),
            std::string::npos)
      << e.error();
  req.max_cells = 401 * 401;
  EXPECT_TRUE(extract_slice(snap, req));
  // The whole 32-bit plane: a product that would overflow 64 bits is refused, not wrapped.
  req.bounds = std::array<double, 4>{-214748364.8, -214748364.8, 214748364.8, 214748364.8};
  req.max_cells = std::numeric_limits<std::uint64_t>::max() - 1;
  req.max_pixels = std::numeric_limits<std::uint64_t>::max();
  e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("it would read 4294967296 × 4294967296 cells"), std::string::npos)
      << e.error();
}

TEST(MapSlice, ACancelledSliceStopsWithAnError) {
  OctreeMap m = random_map(4);
  const MapSnapshot snap = m.snapshot();
  std::atomic<bool> cancel{true};
  SliceRequest req;
  req.cancel = &cancel;
  auto e = extract_slice(snap, req);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error(), "cancelled");
  cancel = false;
  EXPECT_TRUE(extract_slice(snap, req));
}

TEST(MapSlice, NamesParseBothWays) {
  for (const SliceAxis a : {SliceAxis::x, SliceAxis::y, SliceAxis::z}) {
    EXPECT_EQ(parse_slice_axis(to_string(a)), a);
  }
  EXPECT_FALSE(parse_slice_axis("w"));
  EXPECT_FALSE(parse_slice_axis(""));
  EXPECT_EQ(parse_slice_reduce("mean"), SliceReduce::mean);
  EXPECT_FALSE(parse_slice_reduce("median"));
}

TEST(Base64, RoundTripsEveryLengthAndRefusesGarbage) {
  using protocol::api::base64_decode;
  using protocol::api::base64_encode;
  EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M', 'a', 'n'}), "TWFu");  // RFC 4648 §9
  EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M', 'a'}), "TWE=");
  EXPECT_EQ(base64_encode(std::vector<std::uint8_t>{'M'}), "TQ==");
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 300; ++n) {
    const auto text = base64_encode(bytes);
    const auto back = base64_decode(text);
    ASSERT_TRUE(back) << n;
    EXPECT_EQ(*back, bytes);
    bytes.push_back(static_cast<std::uint8_t>(n * 37 + 11));
  }
  for (const char* bad :
       {"A", "AB", "ABC", "A===", "AB=C", "****", "AB==AB==", "TWFu\n", "TWF=", "TR=="}) {
    EXPECT_FALSE(base64_decode(bad)) << bad;
  }
}

}  // namespace
}  // namespace cavemap::mapping
