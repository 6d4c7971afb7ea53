#include "map_pictures.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <limits>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "cavemap/mapping/cell_key.hpp"

namespace cavemap::tools {
namespace {

using Geometry = mapping::BrickGeometry<mapping::OctreeMap::kBrickLog2>;
using Brick = mapping::BrickView<mapping::OctreeMap::kBrickLog2>;

template <typename F>
void for_each_known_cell(const mapping::OctreeMap& map, F&& f) {
  map.for_each_brick([&](const Brick& brick) {
    for (int i = 0; i < Geometry::kCells; ++i) {
      if (brick.cells[i] != mapping::kUnknownCell)
        f(Geometry::cell_at(brick.key, i), brick.cells[i]);
    }
  });
}

int coordinate(mapping::CellKey k, char axis) {
  return axis == 'x' ? k.x : axis == 'y' ? k.y : k.z;
}

struct Bounds {
  mapping::CellKey lo{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
                      std::numeric_limits<int>::max()};
  mapping::CellKey hi{std::numeric_limits<int>::min(), std::numeric_limits<int>::min(),
                      std::numeric_limits<int>::min()};
  bool empty = true;
};

Bounds known_bounds(const mapping::OctreeMap& map) {
  Bounds b;
  for_each_known_cell(map, [&](mapping::CellKey k, std::uint8_t) {
    b.lo = {std::min(b.lo.x, k.x), std::min(b.lo.y, k.y), std::min(b.lo.z, k.z)};
    b.hi = {std::max(b.hi.x, k.x), std::max(b.hi.y, k.y), std::max(b.hi.z, k.z)};
    b.empty = false;
  });
  return b;
}

// Cell value -> colour: free (below 128) from dark blue to black, unknown mid grey, occupied
// from dark red through orange to yellow.
std::array<std::uint8_t, 3> colour_of(std::uint8_t v) {
  if (v == mapping::kUnknownCell) return {96, 96, 96};
  if (v < mapping::kUnknownCell) {
    const int s = (mapping::kUnknownCell - v) * 2;  // 0..254
    return {0, 0, static_cast<std::uint8_t>(std::max(0, 60 - s / 4))};
  }
  const int s = std::min(255, (v - mapping::kUnknownCell) * 2);
  return {static_cast<std::uint8_t>(std::min(255, 120 + s)), static_cast<std::uint8_t>(s),
          static_cast<std::uint8_t>(std::max(0, s - 200))};
}

}  // namespace

tl::expected<std::uint64_t, std::string> write_occupied_ply(const mapping::OctreeMap& map,
                                                            const std::filesystem::path& path,
                                                            std::uint8_t occupied_above) {
  std::vector<mapping::CellKey> cells;
  for_each_known_cell(map, [&](mapping::CellKey k, std::uint8_t v) {
    if (v > occupied_above) cells.push_back(k);
  });
  int zmin = std::numeric_limits<int>::max(), zmax = std::numeric_limits<int>::min();
  for (const auto& k : cells) {
    zmin = std::min(zmin, k.z);
    zmax = std::max(zmax, k.z);
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return tl::unexpected(fmt::format("{}: cannot write", path.string()));
  std::fprintf(f,
               "ply\nformat ascii 1.0\ncomment cavemap occupied cells (centres, metres, ENU)\n"
               "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n"
               "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
               cells.size());
  const double res = map.resolution();
  for (const auto& k : cells) {
    const mapping::Vec3 c = mapping::center_of(k, res);
    const double h = zmax > zmin ? static_cast<double>(k.z - zmin) / (zmax - zmin) : 0.5;
    std::fprintf(f, "%.3f %.3f %.3f %d %d %d\n", c.x, c.y, c.z, static_cast<int>(255 * h),
                 static_cast<int>(80 + 100 * (1 - h)), static_cast<int>(255 * (1 - h)));
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok)
    return tl::unexpected(fmt::format("{}: write failed", path.string()));
  return cells.size();
}

double densest_layer(const mapping::OctreeMap& map, char axis, std::uint8_t occupied_above) {
  std::map<int, std::uint64_t> counts;
  for_each_known_cell(map, [&](mapping::CellKey k, std::uint8_t v) {
    if (v > occupied_above) ++counts[coordinate(k, axis)];
  });
  int best = 0;
  std::uint64_t most = 0;
  for (const auto& [c, n] : counts) {
    if (n > most) {
      most = n;
      best = c;
    }
  }
  return (best + 0.5) * map.resolution();
}

tl::expected<void, std::string> write_slice_png(const mapping::OctreeMap& map, char axis,
                                                double at_m, const std::filesystem::path& path,
                                                int factor) {
  const Bounds b = known_bounds(map);
  if (b.empty) return tl::unexpected(std::string("the map is empty: no slice to draw"));
  const double res = map.resolution();
  const int layer = static_cast<int>(std::floor(at_m / res));
  // Image axes: (u right, v up) = (x, y) for z, (x, z) for y, (y, z) for x.
  const auto u_of = [&](mapping::CellKey k) { return axis == 'x' ? k.y : k.x; };
  const auto v_of = [&](mapping::CellKey k) { return axis == 'z' ? k.y : k.z; };
  const int u0 = axis == 'x' ? b.lo.y : b.lo.x, u1 = axis == 'x' ? b.hi.y : b.hi.x;
  const int v0 = axis == 'z' ? b.lo.y : b.lo.z, v1 = axis == 'z' ? b.hi.y : b.hi.z;
  const auto w = static_cast<std::size_t>(u1 - u0 + 1), h = static_cast<std::size_t>(v1 - v0 + 1);
  constexpr std::size_t kMaxPixels = 64u << 20;
  const auto f = static_cast<std::size_t>(std::max(1, factor));
  if (w * h * f * f > kMaxPixels) {
    return tl::unexpected(fmt::format("a {}x{} cell slice at factor {} is too large", w, h, f));
  }
  std::vector<std::uint8_t> cells(w * h, mapping::kUnknownCell);
  for_each_known_cell(map, [&](mapping::CellKey k, std::uint8_t v) {
    if (coordinate(k, axis) != layer) return;
    const auto u = static_cast<std::size_t>(u_of(k) - u0);
    const auto vv = static_cast<std::size_t>(v1 - v_of(k));  // top row = highest v
    cells[vv * w + u] = v;
  });
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return tl::unexpected(fmt::format("{}: cannot write", path.string()));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return tl::unexpected(std::string("libpng: out of memory"));
  }
  std::vector<std::uint8_t> row(w * f * 3);
  // libpng reports errors by longjmp: nothing with a destructor may live between here and the
  // end of the writes except what was built above.
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    return tl::unexpected(fmt::format("{}: libpng failed", path.string()));
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w * f), static_cast<png_uint_32>(h * f), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x) {
      const auto c = colour_of(cells[y * w + x]);
      for (std::size_t i = 0; i < f; ++i)
        std::copy(c.begin(), c.end(), row.begin() + static_cast<std::ptrdiff_t>(((x * f) + i) * 3));
    }
    for (std::size_t i = 0; i < f; ++i) png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(file) != 0) return tl::unexpected(fmt::format("{}: write failed", path.string()));
  return {};
}

}  // namespace cavemap::tools
