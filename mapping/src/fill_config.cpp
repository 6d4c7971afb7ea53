#include "cavemap/mapping/fill_config.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

FillParams parse_fill_params(protocol::ConfigNode& node, const FillParams& base, bool allow_track) {
  FillParams p = base;
  p.axis = node.get_enum("axis", p.axis, kFillAxisNames);
  // Ranges: a probability of a wall is above 0.5; the lengths are sane for a cave survey.
  p.threshold = node.get_double("threshold", p.threshold, 0.501, 0.999);
  p.cluster_radius_m = node.get_double("cluster_radius_m", p.cluster_radius_m, 0.001, 10.0);
  p.cutoff_angle_deg = node.get_double("cutoff_angle_deg", p.cutoff_angle_deg, 0.0, 89.0);
  p.max_gap_m = node.get_double("max_gap_m", p.max_gap_m, 0.01, 100.0);
  p.min_cluster_cells = static_cast<std::uint32_t>(
      node.get_int("min_cluster_cells", p.min_cluster_cells, 1, 1'000'000));
  p.interpolation = node.get_enum("interpolation", p.interpolation, kFillInterpolationNames);
  p.confidence_length_m =
      node.get_double("confidence_length_m", p.confidence_length_m, 0.01, 1000.0);
  p.segment_length_m = node.get_double("segment_length_m", p.segment_length_m, 0.1, 10000.0);
  if (const nlohmann::json* d = node.raw("direction")) {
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
  if (const std::string why = validate(p); !why.empty()) {
    throw protocol::ConfigError(
        fmt::format("{}: {}", node.path().empty() ? std::string("fill") : node.path(), why));
  }
  return p;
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
