#include "cavemap/mapping/map_config.hpp"

#include "cavemap/mapping/fan_config.hpp"
#include "cavemap/mapping/fill_config.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cavemap::mapping {

MapParams MapConfig::map_params() const {
  MapParams p;
  p.resolution_m = resolution_m;
  p.scale = LogOddsScale::with_clamps(clamp_min, clamp_max);
  p.anchor = anchor;
  return p;
}

namespace {

using protocol::ConfigKeys;
using protocol::ConfigNode;
using protocol::custom;
using protocol::key;

constexpr EnumNames<BeamShape, 3> kBeamShapeNames{{{
    {BeamShape::fan, "fan"},
    {BeamShape::slice, "slice"},
    {BeamShape::laser, "laser"},
}}};
constexpr EnumNames<BeamTaper, 3> kBeamTaperNames{{{
    {BeamTaper::none, "none"},
    {BeamTaper::cosine, "cosine"},
    {BeamTaper::gaussian, "gaussian"},
}}};
constexpr EnumNames<AfterFirstHit, 3> kAfterFirstHitNames{{{
    {AfterFirstHit::all, "all"},
    {AfterFirstHit::occupied_only, "occupied_only"},
    {AfterFirstHit::nothing, "nothing"},
}}};

void parse_inverse_model(ConfigNode& beam, BeamModelParams& b) {
  const nlohmann::json* v = beam.raw("inverse_model");
  if (v == nullptr) return;
  const auto bad = [&](const std::string& why) { beam.fail("inverse_model", why); };
  if (!v->is_array() || v->empty()) {
    bad("expected a list of [intensity, p] pairs, e.g. [[0, 0.4], [90, 0.75], [255, 0.9]]");
  }
  std::vector<InversePoint> points;
  for (const auto& item : *v) {
    if (!item.is_array() || item.size() != 2 || !item[0].is_number() || !item[1].is_number()) {
      bad(fmt::format("{} is not an [intensity, p] pair", item.dump()));
    }
    points.push_back({item[0].get<double>(), item[1].get<double>()});
  }
  b.inverse_model = std::move(points);
}

nlohmann::json inverse_model_json(const BeamModelParams& b) {
  nlohmann::json out = nlohmann::json::array();
  for (const InversePoint& p : b.inverse_model) out.push_back({p.intensity, p.p});
  return out;
}

const ConfigKeys<BeamModelParams>& beam_keys() {
  using B = BeamModelParams;
  static const ConfigKeys<B> keys = {
      key("model", &B::shape, kBeamShapeNames),
      key("in_plane_width_deg", &B::in_plane_width_deg, 0.0, 90.0),
      key("out_of_plane_width_deg", &B::out_of_plane_width_deg, 0.0, 90.0),
      key("taper", &B::taper, kBeamTaperNames),
      key("min_range_m", &B::min_range_m, 0.0, 100.0),
      key("max_range_m", &B::max_range_m, 0.0, 1000.0),
      custom<B>("inverse_model", parse_inverse_model, inverse_model_json),
      key("hit_intensity", &B::hit_intensity, 0.0, 256.0),
      key("after_first_hit", &B::after_first_hit, kAfterFirstHitNames),
  };
  return keys;
}

BeamModelParams parse_beam(ConfigNode& node) {
  BeamModelParams b;
  read_keys(node, beam_keys(), b);
  {
    ConfigNode fan = node.child("fan");
    b.fan = parse_fan_params(fan);
  }
  if (const std::string why = validate(b); !why.empty()) node.fail("inverse_model", why);
  node.finish();
  return b;
}

// map.anchor: lat_deg and lon_deg required, height_m 0 when absent.
void parse_anchor(ConfigNode& node, MapConfig& c) {
  if (!node.has("anchor")) return;
  ConfigNode a = node.child("anchor");
  GeoAnchor g;
  g.lat_deg = a.get_double("lat_deg", g.lat_deg, -90.0, 90.0);
  g.lon_deg = a.get_double("lon_deg", g.lon_deg, -180.0, 180.0);
  g.height_m = a.get_double("height_m", g.height_m, -11000.0, 9000.0);
  if (!a.has("lat_deg") || !a.has("lon_deg")) {
    a.fail("lat_deg", "an anchor needs lat_deg and lon_deg");
  }
  a.finish();
  c.anchor = g;
}

const ConfigKeys<MapConfig>& map_keys() {
  using M = MapConfig;
  static const ConfigKeys<M> keys = {
      key("enabled", &M::enabled),
      key("resolution_m", &M::resolution_m, 0.005, 10.0),
      key("clamp_min", &M::clamp_min, 0.001, 0.499),
      key("clamp_max", &M::clamp_max, 0.501, 0.999),
      custom<M>(
          "file",
          [](ConfigNode& node, M& c) {
            c.file = node.get_string("file", c.file);
            if (c.file.empty() || c.file.find('/') != std::string::npos) {
              node.fail("file", fmt::format("\"{}\" must be a plain file name (it lives in "
                                            "state_dir)",
                                            c.file));
            }
          },
          [](const M& c) { return nlohmann::json(c.file); }),
      key("save_interval_s", &M::save_interval, 1, 86400),
      key("publish_interval_ms", &M::publish_interval, 10, 60'000),
      key("queue_rays", &M::queue_rays, 16, 1 << 20),
      custom<M>("anchor", parse_anchor, nullptr).described_as("none"),
  };
  return keys;
}

const ConfigKeys<Vec3>& position_keys() {
  static const ConfigKeys<Vec3> keys = {
      key("x_m", &Vec3::x, -1e6, 1e6),
      key("y_m", &Vec3::y, -1e6, 1e6),
      key("z_m", &Vec3::z, -12000.0, 1000.0),
  };
  return keys;
}

const ConfigKeys<FixedPose>& fixed_pose_keys() {
  static const ConfigKeys<FixedPose> keys = protocol::joined<FixedPose>({
      protocol::within(&FixedPose::position, position_keys()),
      {
          key("heading_deg", &FixedPose::heading_deg, -360.0, 360.0),
          // null or absent: the surface is not known (a tank with no depth reference, a bench).
          custom<FixedPose>(
              "water_surface_z_m",
              [](ConfigNode& p, FixedPose& f) {
                const nlohmann::json* s = p.raw("water_surface_z_m");
                if (s == nullptr || s->is_null()) return;
                if (!s->is_number() || !std::isfinite(s->get<double>()) ||
                    std::abs(s->get<double>()) > 12000.0) {
                  p.fail("water_surface_z_m",
                         "expected a height in metres (within ±12000) or null");
                }
                f.water_surface_z = s->get<double>();
              },
              [](const FixedPose& f) {
                return std::isnan(f.water_surface_z) ? nlohmann::json(nullptr)
                                                     : nlohmann::json(f.water_surface_z);
              }),
      },
  });
  return keys;
}

// map.fill's own key; the rest are FillParams' (fill_config.cpp).
const ConfigKeys<MapConfig>& fill_file_keys() {
  static const ConfigKeys<MapConfig> keys = {
      key("keep_files", &MapConfig::fill_keep_files, 1, 1000),
  };
  return keys;
}

}  // namespace

MapConfig parse_map_config(ConfigNode& node) {
  MapConfig c;
  read_keys(node, map_keys(), c);
  {
    ConfigNode p = node.child("fixed_pose");
    read_keys(p, fixed_pose_keys(), c.fixed_pose);
    p.finish();
  }
  {
    ConfigNode beam = node.child("beam");
    c.beam = parse_beam(beam);
  }
  {
    ConfigNode fill = node.child("fill");
    c.fill = parse_fill_params(fill, c.fill);
    read_keys(fill, fill_file_keys(), c);
    fill.finish();
  }
  node.finish();
  return c;
}

protocol::KeyDefaults map_defaults() {
  const MapConfig c;
  protocol::KeyDefaults out;
  add_defaults(out, "", map_keys(), c);
  add_defaults(out, "fixed_pose.", fixed_pose_keys(), c.fixed_pose);
  add_defaults(out, "beam.", beam_keys(), c.beam);
  add_defaults(out, "beam.fan.", fan_defaults());
  add_defaults(out, "fill.", fill_defaults());
  add_defaults(out, "fill.", fill_file_keys(), c);
  return out;
}

}  // namespace cavemap::mapping
