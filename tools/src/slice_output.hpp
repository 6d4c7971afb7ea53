#pragma once
// A map slice as a picture, a table or terminal art (cavemap slice, cavemap export's stack).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/vec3.hpp"
#include "png_image.hpp"

namespace cavemap::tools {

struct SliceView {
  mapping::Slice slice;
  mapping::LogOddsScale scale;
  std::string title;                 // e.g. "z = -2.50 m, map version 812"
  std::vector<mapping::Vec3> track;  // the ROV's positions, drawn projected onto the plane
};

// The slice at an integer zoom (so cells stay square and sharp), with the colour map, axes in
// metres with ticks, a scale bar, a colour legend and the track.
[[nodiscard]] RgbImage render_slice(const SliceView& view, int min_plot_px = 512);

// "x,y,z,value,probability": one row per pixel, the pixel centre in metres.
[[nodiscard]] std::string slice_csv(const SliceView& view);
// Rows of characters, north/up at the top, at most `columns` wide: ' ' unknown, '.' free,
// ':' weakly free, '+' weakly occupied, '#' occupied.
[[nodiscard]] std::string slice_art(const SliceView& view, int columns);

[[nodiscard]] mapping::Rgb cell_colour(std::uint8_t value, const mapping::LogOddsScale& scale);
// Reads "x,y,z" lines (metres; '#' comments) as a track.
[[nodiscard]] tl::expected<std::vector<mapping::Vec3>, std::string> read_track_csv(
    const std::filesystem::path& path);

}  // namespace cavemap::tools
