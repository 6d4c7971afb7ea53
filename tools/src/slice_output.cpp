#include "slice_output.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace cavemap::tools {
namespace {

constexpr mapping::Rgb kBackground{255, 255, 255};
constexpr mapping::Rgb kInk{0, 0, 0};
constexpr mapping::Rgb kUnknown{128, 128, 128};
constexpr mapping::Rgb kTrack{230, 30, 30};
// Margins for the axis labels, the title and the legend (5×7 font, 2× scale for the title).
constexpr int kLeft = 64, kRight = 24, kTop = 32, kBottom = 72;

// A "nice" tick step (1, 2 or 5 × 10^k) giving about `target` ticks over `span` metres.
double nice_step(double span, int target) {
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) return m * mag;
  }
  return 10.0 * mag;
}

std::string metres(double v, double step) {
  const int decimals = step >= 1 ? 0 : step >= 0.1 ? 1 : 2;
  return fmt::format("{:.{}f}", std::abs(v) < step * 1e-6 ? 0.0 : v, decimals);
}

// The title in lines that fit `width` pixels at 2×, broken after its commas ("z = -5.35 m,",
// "0.10 m pixels,", "map version 3221"): a cross-section of a tunnel is narrower than the whole
// title, and the map version at its end must not be cut off. A piece wider than `width` gets a
// line of its own (the image is then widened to it).
std::vector<std::string> title_lines(const std::string& title, int width) {
  std::vector<std::string> pieces;
  for (std::size_t at = 0; at < title.size();) {
    const std::size_t comma = title.find(", ", at);
    const std::size_t end = comma == std::string::npos ? title.size() : comma + 1;
    pieces.push_back(title.substr(at, end - at));
    at = comma == std::string::npos ? title.size() : comma + 2;
  }
  std::vector<std::string> lines;
  for (const std::string& piece : pieces) {
    if (!lines.empty() && RgbImage::text_width(lines.back() + " " + piece, 2) <= width) {
      lines.back() += " " + piece;
    } else {
      lines.push_back(piece);
    }
  }
  if (lines.empty()) lines.emplace_back();
  return lines;
}

constexpr int kTitleLinePx = 18;  // a 2× line of the 5×7 font and its gap

}  // namespace

mapping::Rgb cell_colour(std::uint8_t value, const mapping::LogOddsScale& scale) {
  if (value == mapping::kUnknownCell) return kUnknown;
  return mapping::probability_colour(scale.probability(value));
}

RgbImage render_slice(const SliceView& view, int min_plot_px) {
  const mapping::Slice& s = view.slice;
  struct {
    int left, top, zoom;
  } g{kLeft, kTop, std::clamp(min_plot_px / std::max(1, std::max(s.width, s.height)), 1, 16)};
  const int pw = s.width * g.zoom, ph = s.height * g.zoom;
  // The plot moves down by a line for each further line of the title.
  const std::vector<std::string> title = title_lines(view.title, pw);
  g.top += (static_cast<int>(title.size()) - 1) * kTitleLinePx;
  int width = kLeft + pw + kRight;
  for (const std::string& line : title) {
    width = std::max(width, kLeft + RgbImage::text_width(line, 2) + kRight);
  }
  RgbImage img(width, g.top + ph + kBottom, kBackground);
  // Cells: row 0 of the slice is the lowest v, drawn at the bottom.
  for (int r = 0; r < s.height; ++r) {
    for (int c = 0; c < s.width; ++c) {
      img.fill_rect(g.left + c * g.zoom, g.top + (s.height - 1 - r) * g.zoom, g.zoom, g.zoom,
                    cell_colour(s.at(c, r), view.scale));
    }
  }
  // Frame.
  img.line(g.left - 1, g.top - 1, g.left + pw, g.top - 1, kInk);
  img.line(g.left - 1, g.top + ph, g.left + pw, g.top + ph, kInk);
  img.line(g.left - 1, g.top - 1, g.left - 1, g.top + ph, kInk);
  img.line(g.left + pw, g.top - 1, g.left + pw, g.top + ph, kInk);

  const double px_per_m = static_cast<double>(g.zoom) / s.pixel_m;
  const double u0 = s.origin_u, v0 = s.origin_v;
  const double u1 = u0 + s.width * s.pixel_m, v1 = v0 + s.height * s.pixel_m;
  const auto x_of = [&](double u) {
    return g.left + static_cast<int>(std::lround((u - u0) * px_per_m));
  };
  const auto y_of = [&](double v) {
    return g.top + ph - static_cast<int>(std::lround((v - v0) * px_per_m));
  };
  const auto axes = mapping::plane_axes(s.axis);
  const char un = mapping::axis_name(axes[0]), vn = mapping::axis_name(axes[1]);

  // Ticks and labels in metres.
  const double ustep = nice_step(u1 - u0, std::max(2, pw / 90));
  for (double u = std::ceil(u0 / ustep) * ustep; u <= u1 + 1e-9; u += ustep) {
    const int x = x_of(u);
    img.line(x, g.top + ph, x, g.top + ph + 4, kInk);
    const std::string t = metres(u, ustep);
    img.text(x - RgbImage::text_width(t) / 2, g.top + ph + 7, t, kInk);
  }
  const double vstep = nice_step(v1 - v0, std::max(2, ph / 60));
  for (double v = std::ceil(v0 / vstep) * vstep; v <= v1 + 1e-9; v += vstep) {
    const int y = y_of(v);
    img.line(g.left - 5, y, g.left - 1, y, kInk);
    const std::string t = metres(v, vstep);
    img.text(g.left - 8 - RgbImage::text_width(t), y - 3, t, kInk);
  }
  const std::string ulabel = fmt::format("{} (m)", un), vlabel = fmt::format("{} (m)", vn);
  img.text(g.left + pw / 2 - RgbImage::text_width(ulabel) / 2, g.top + ph + 18, ulabel, kInk);
  img.text(4, g.top - 12, vlabel, kInk);
  for (std::size_t i = 0; i < title.size(); ++i) {
    img.text(g.left, 6 + static_cast<int>(i) * kTitleLinePx, title[i], kInk, 2);
  }

  // Scale bar, bottom right: a nice length about a fifth of the plot.
  const double bar_m = nice_step((u1 - u0) / 5.0, 1);
  const int bar_px = std::max(1, static_cast<int>(std::lround(bar_m * px_per_m)));
  const int by = g.top + ph + 40, bx = g.left + pw - bar_px;
  img.fill_rect(bx, by, bar_px, 4, kInk);
  img.line(bx, by - 3, bx, by + 6, kInk);
  img.line(bx + bar_px - 1, by - 3, bx + bar_px - 1, by + 6, kInk);
  const std::string bar_label = fmt::format("{} m", metres(bar_m, bar_m));
  img.text(bx + bar_px / 2 - RgbImage::text_width(bar_label) / 2, by + 9, bar_label, kInk);

  // Colour legend, bottom left: p from 0 to 1, and the unknown swatch.
  const int lx = g.left, ly = g.top + ph + 40, lw = std::min(160, std::max(60, pw / 3));
  for (int i = 0; i < lw; ++i) {
    img.fill_rect(lx + i, ly, 1, 8, mapping::probability_colour(static_cast<double>(i) / (lw - 1)));
  }
  img.text(lx, ly + 11, "p 0", kInk);
  img.text(lx + lw - RgbImage::text_width("1"), ly + 11, "1", kInk);
  img.fill_rect(lx + lw + 10, ly, 8, 8, kUnknown);
  img.text(lx + lw + 22, ly, "unknown", kInk);

  // The track, projected on the plane.
  for (std::size_t i = 1; i < view.track.size(); ++i) {
    const auto at = [&](const mapping::Vec3& p, int a) {
      return a == 0 ? p.x : a == 1 ? p.y : p.z;
    };
    const mapping::Vec3& a = view.track[i - 1];
    const mapping::Vec3& b = view.track[i];
    img.line(x_of(at(a, axes[0])), y_of(at(a, axes[1])), x_of(at(b, axes[0])), y_of(at(b, axes[1])),
             kTrack);
  }
  return img;
}

std::string slice_csv(const SliceView& view) {
  const mapping::Slice& s = view.slice;
  const auto axes = mapping::plane_axes(s.axis);
  std::string out = "x,y,z,value,probability\n";
  double xyz[3];
  xyz[axes[2]] = s.position_m;
  for (int r = 0; r < s.height; ++r) {
    for (int c = 0; c < s.width; ++c) {
      xyz[axes[0]] = s.origin_u + (c + 0.5) * s.pixel_m;
      xyz[axes[1]] = s.origin_v + (r + 0.5) * s.pixel_m;
      const std::uint8_t v = s.at(c, r);
      fmt::format_to(std::back_inserter(out), "{:.3f},{:.3f},{:.3f},{},{:.4f}\n", xyz[0], xyz[1],
                     xyz[2], v, view.scale.probability(v));
    }
  }
  return out;
}

std::string slice_art(const SliceView& view, int columns) {
  const mapping::Slice& s = view.slice;
  // A terminal cell is about twice as tall as wide: each character covers k × 2k pixels.
  const int k = std::max(1, (s.width + columns - 1) / std::max(1, columns));
  const int cols = (s.width + k - 1) / k, rows = (s.height + 2 * k - 1) / (2 * k);
  const auto axes = mapping::plane_axes(s.axis);
  std::string out = fmt::format("{}  ({} right, {} up; one character = {:.2f} × {:.2f} m)\n",
                                view.title, mapping::axis_name(axes[0]),
                                mapping::axis_name(axes[1]), k * s.pixel_m, 2 * k * s.pixel_m);
  for (int tr = rows - 1; tr >= 0; --tr) {
    std::string line;
    for (int tc = 0; tc < cols; ++tc) {
      // The most occupied pixel under the character wins, so thin walls survive.
      int best = -1;
      for (int r = tr * 2 * k; r < std::min(s.height, (tr + 1) * 2 * k); ++r) {
        for (int c = tc * k; c < std::min(s.width, (tc + 1) * k); ++c) {
          const std::uint8_t v = s.at(c, r);
          if (v != mapping::kUnknownCell) best = std::max(best, int{v});
        }
      }
      if (best < 0) {
        line += ' ';
        continue;
      }
      const double p = view.scale.probability(static_cast<std::uint8_t>(best));
      line += p < 0.35 ? '.' : p <= 0.5 ? ':' : p < 0.75 ? '+' : '#';
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + '\n';
  }
  out += fmt::format(
      "{} {:.2f} .. {:.2f} m, {} {:.2f} .. {:.2f} m   ' ' unknown  . free  : weak  + likely  # "
      "wall\n",
      mapping::axis_name(axes[0]), s.origin_u, s.origin_u + s.width * s.pixel_m,
      mapping::axis_name(axes[1]), s.origin_v, s.origin_v + s.height * s.pixel_m);
  return out;
}

tl::expected<std::vector<mapping::Vec3>, std::string> read_track_csv(
    const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return tl::unexpected(fmt::format("cannot read track {}", path.string()));
  std::vector<mapping::Vec3> track;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#' || line.rfind("x,", 0) == 0) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    mapping::Vec3 p;
    if (!(ls >> p.x >> p.y >> p.z)) {
      return tl::unexpected(fmt::format("{}:{}: want \"x,y,z\" in metres", path.string(), n));
    }
    track.push_back(p);
  }
  return track;
}

}  // namespace cavemap::tools
