#pragma once
// An RGB raster and its PNG encoding (libpng), for slices and slice stacks.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/map_export.hpp"

namespace cavemap::tools {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major from the top, 3 bytes a pixel

  RgbImage(int w, int h, mapping::Rgb fill);
  void set(int x, int y, mapping::Rgb c);
  void fill_rect(int x, int y, int w, int h, mapping::Rgb c);
  // Text in a 5×7 pixel font, `scale` pixels per font pixel; (x, y) is the top left corner.
  void text(int x, int y, std::string_view s, mapping::Rgb c, int scale = 1);
  [[nodiscard]] static int text_width(std::string_view s, int scale = 1);
  void line(int x0, int y0, int x1, int y1, mapping::Rgb c);
};

// The comments are stored as tEXt chunks (what, where, which map version).
[[nodiscard]] tl::expected<void, std::string> write_png(
    const RgbImage& image, const std::filesystem::path& path,
    const std::vector<std::pair<std::string, std::string>>& text = {});

}  // namespace cavemap::tools
