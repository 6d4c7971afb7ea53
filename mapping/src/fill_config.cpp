#include "cavemap/mapping/fill_config.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping {
namespace {

constexpr EnumNames<FillAxis, 3> kFillAxisNames{
    {{{FillAxis::x, "x"}, {FillAxis::y, "y"}, {FillAxis::z, "z"}}}};
constexpr EnumNames<FillInterpolation, 2> kFillInterpolationNames{
    {{{FillInterpolation::linear, "linear"}, {FillInterpolation::confidence, "confidence"}}}};
constexpr EnumNames<DirectionSource, 3> kDirectionSourceNames{
    {{{DirectionSource::given, "given"},
      {DirectionSource::cells, "cells"},
      {DirectionSource::track, "track"}}}};

}  // namespace

std::string_view to_string(FillAxis a) {
  return kFillAxisNames.name(a);
}
std::string_view to_string(FillInterpolation i) {
  return kFillInterpolationNames.name(i);
}
std::string_view to_string(DirectionSource d) {
  return kDirectionSourceNames.name(d);
}

nlohmann::json to_json(const FillStats& s) {
  return {{"layers", s.layers},
          {"wall_cells", s.wall_cells},
          {"clusters", s.clusters},
          {"pairs", s.pairs},
          {"rejected_angle", s.rejected_angle},
          {"rejected_taken", s.rejected_taken},
          {"no_direction", s.no_direction},
          {"cells_filled", s.cells_filled},
          {"cells_measured_kept", s.cells_measured_kept},
          {"seconds", s.seconds}};
}

nlohmann::json to_json(const FillParams& p) {
  nlohmann::json j = {{"axis", to_string(p.axis)},
                      {"threshold", p.threshold},
                      {"cluster_radius_m", p.cluster_radius_m},
                      {"cutoff_angle_deg", p.cutoff_angle_deg},
                      {"max_gap_m", p.max_gap_m},
                      {"min_cluster_cells", p.min_cluster_cells},
                      {"interpolation", to_string(p.interpolation)},
                      {"confidence_length_m", p.confidence_length_m},
                      {"segment_length_m", p.segment_length_m}};
  if (p.direction_source == DirectionSource::given) {
    j["direction"] = {p.direction.x, p.direction.y, p.direction.z};
  } else {
    j["direction"] = to_string(p.direction_source);
  }
  return j;
}

namespace {

using protocol::ConfigNode;
using protocol::key;

// "direction": "cells", ["track" where a track is known,] or [x, y, z].
void read_direction(ConfigNode& node, FillParams& p, bool allow_track) {
  const nlohmann::json* d = node.raw("direction");
  if (d == nullptr) return;
  const char* usage = allow_track ? "expected \"cells\", \"track\" or [x, y, z]"
                                  : "expected \"cells\" or [x, y, z]";
  if (d->is_string()) {
    const auto s = d->get<std::string>();
    if (s == "cells") {
      p.direction_source = DirectionSource::cells;
    } else if (s == "track" && allow_track) {
      p.direction_source = DirectionSource::track;
    } else {
      node.fail("direction", fmt::format("\"{}\": {}", s, usage));
    }
  } else if (d->is_array() && d->size() == 3 && (*d)[0].is_number() && (*d)[1].is_number() &&
             (*d)[2].is_number()) {
    p.direction = {(*d)[0].get<double>(), (*d)[1].get<double>(), (*d)[2].get<double>()};
    p.direction_source = DirectionSource::given;
    if (!(norm(p.direction) > 0.0) || !std::isfinite(norm(p.direction))) {
      node.fail("direction", "must be a non-zero, finite vector");
    }
  } else {
    node.fail("direction", fmt::format("{}: {}", d->dump(), usage));
  }
}

nlohmann::json direction_json(const FillParams& p) {
  return to_json(p)["direction"];
}

// Ranges: a probability of a wall is above 0.5; the lengths are sane for a cave survey.
protocol::ConfigKeys<FillParams> make_fill_keys(bool allow_track) {
  using P = FillParams;
  return {
      key("axis", &P::axis, kFillAxisNames),
      key("threshold", &P::threshold, 0.501, 0.999),
      key("cluster_radius_m", &P::cluster_radius_m, 0.001, 10.0),
      key("cutoff_angle_deg", &P::cutoff_angle_deg, 0.0, 89.0),
      key("max_gap_m", &P::max_gap_m, 0.01, 100.0),
      key("min_cluster_cells", &P::min_cluster_cells, 1, 1'000'000),
      key("interpolation", &P::interpolation, kFillInterpolationNames),
      key("confidence_length_m", &P::confidence_length_m, 0.01, 1000.0),
      key("segment_length_m", &P::segment_length_m, 0.1, 10000.0),
      protocol::custom<P>(
          "direction", [allow_track](ConfigNode& n, P& p) { read_direction(n, p, allow_track); },
          direction_json),
  };
}

const protocol::ConfigKeys<FillParams>& fill_keys(bool allow_track) {
  static const protocol::ConfigKeys<FillParams> with_track = make_fill_keys(true);
  static const protocol::ConfigKeys<FillParams> without_track = make_fill_keys(false);
  return allow_track ? with_track : without_track;
}

}  // namespace

FillParams parse_fill_params(protocol::ConfigNode& node, const FillParams& base, bool allow_track) {
  FillParams p = base;
  read_keys(node, fill_keys(allow_track), p);
  if (const std::string why = validate(p); !why.empty()) {
    throw protocol::ConfigError(
        fmt::format("{}: {}", node.path().empty() ? std::string("fill") : node.path(), why));
  }
  return p;
}

protocol::KeyDefaults fill_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", fill_keys(false));
  return out;
}

tl::expected<FillParams, std::string> parse_fill_params_value(const nlohmann::json& value,
                                                              const FillParams& base) {
  if (!value.is_object()) {
    return tl::unexpected(std::string("fill parameters: expected a JSON object"));
  }
  try {
    protocol::ConfigNode node(value, "params");
    FillParams p = parse_fill_params(node, base);
    node.finish();
    return p;
  } catch (const protocol::ConfigError& e) {
    return tl::unexpected(std::string(e.what()));
  }
}

tl::expected<FillParams, std::string> parse_fill_params_json(std::string_view text,
                                                             const FillParams& base) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return tl::unexpected(std::string("fill parameters: not valid JSON"));
  return parse_fill_params_value(j, base);
}

}  // namespace cavemap::mapping
