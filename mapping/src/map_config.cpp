#include "cavemap/mapping/map_config.hpp"

#include "cavemap/mapping/fan_config.hpp"
#include "cavemap/mapping/fill_config.hpp"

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

std::vector<InversePoint> parse_inverse_model(protocol::ConfigNode& beam) {
  const nlohmann::json* v = beam.raw("inverse_model");
  if (v == nullptr) return BeamModelParams{}.inverse_model;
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
  return points;
}

BeamModelParams parse_beam(protocol::ConfigNode& node) {
  BeamModelParams b;
  const std::string model = node.get_choice("model", "fan", {"fan", "slice", "laser"});
  b.shape = model == "laser"   ? BeamShape::laser
            : model == "slice" ? BeamShape::slice
                               : BeamShape::fan;
  b.in_plane_width_deg = node.get_double("in_plane_width_deg", b.in_plane_width_deg, 0.0, 90.0);
  b.out_of_plane_width_deg =
      node.get_double("out_of_plane_width_deg", b.out_of_plane_width_deg, 0.0, 90.0);
  const std::string taper = node.get_choice("taper", "gaussian", {"none", "cosine", "gaussian"});
  b.taper = taper == "none"     ? BeamTaper::none
            : taper == "cosine" ? BeamTaper::cosine
                                : BeamTaper::gaussian;
  b.min_range_m = node.get_double("min_range_m", b.min_range_m, 0.0, 100.0);
  b.max_range_m = node.get_double("max_range_m", b.max_range_m, 0.0, 1000.0);
  b.inverse_model = parse_inverse_model(node);
  b.hit_intensity = node.get_double("hit_intensity", b.hit_intensity, 0.0, 256.0);
  const std::string after =
      node.get_choice("after_first_hit", "occupied_only", {"all", "occupied_only", "nothing"});
  b.after_first_hit = after == "all"             ? AfterFirstHit::all
                      : after == "occupied_only" ? AfterFirstHit::occupied_only
                                                 : AfterFirstHit::nothing;
  {
    protocol::ConfigNode fan = node.child("fan");
    b.fan = parse_fan_params(fan);
  }
  if (const std::string why = validate(b); !why.empty()) node.fail("inverse_model", why);
  node.finish();
  return b;
}

}  // namespace

MapConfig parse_map_config(protocol::ConfigNode& node) {
  MapConfig c;
  c.enabled = node.get_bool("enabled", c.enabled);
  c.resolution_m = node.get_double("resolution_m", c.resolution_m, 0.005, 10.0);
  c.clamp_min = node.get_double("clamp_min", c.clamp_min, 0.001, 0.499);
  c.clamp_max = node.get_double("clamp_max", c.clamp_max, 0.501, 0.999);
  c.file = node.get_string("file", c.file);
  if (c.file.empty() || c.file.find('/') != std::string::npos) {
    node.fail("file",
              fmt::format("\"{}\" must be a plain file name (it lives in state_dir)", c.file));
  }
  c.save_interval =
      std::chrono::seconds(node.get_int("save_interval_s", c.save_interval.count(), 1, 86400));
  c.publish_interval = std::chrono::milliseconds(
      node.get_int("publish_interval_ms", c.publish_interval.count(), 10, 60'000));
  c.queue_rays = static_cast<std::size_t>(
      node.get_int("queue_rays", static_cast<std::int64_t>(c.queue_rays), 16, 1 << 20));
  if (node.has("anchor")) {
    protocol::ConfigNode a = node.child("anchor");
    GeoAnchor g;
    g.lat_deg = a.get_double("lat_deg", 0.0, -90.0, 90.0);
    g.lon_deg = a.get_double("lon_deg", 0.0, -180.0, 180.0);
    g.height_m = a.get_double("height_m", 0.0, -11000.0, 9000.0);
    if (!a.has("lat_deg") || !a.has("lon_deg"))
      a.fail("lat_deg", "an anchor needs lat_deg and lon_deg");
    a.finish();
    c.anchor = g;
  }
  {
    protocol::ConfigNode p = node.child("fixed_pose");
    c.fixed_pose.position.x = p.get_double("x_m", 0.0, -1e6, 1e6);
    c.fixed_pose.position.y = p.get_double("y_m", 0.0, -1e6, 1e6);
    c.fixed_pose.position.z = p.get_double("z_m", 0.0, -12000.0, 1000.0);
    c.fixed_pose.heading_deg = p.get_double("heading_deg", 0.0, -360.0, 360.0);
    // null or absent: the surface is not known (a tank with no depth reference, a bench).
    if (const nlohmann::json* s = p.raw("water_surface_z_m"); s != nullptr && !s->is_null()) {
      if (!s->is_number() || !std::isfinite(s->get<double>()) ||
          std::abs(s->get<double>()) > 12000.0) {
        p.fail("water_surface_z_m", "expected a height in metres (within ±12000) or null");
      }
      c.fixed_pose.water_surface_z = s->get<double>();
    }
    p.finish();
  }
  {
    protocol::ConfigNode beam = node.child("beam");
    c.beam = parse_beam(beam);
  }
  {
    protocol::ConfigNode fill = node.child("fill");
    c.fill = parse_fill_params(fill, c.fill);
    c.fill_keep_files = static_cast<std::size_t>(
        fill.get_int("keep_files", static_cast<std::int64_t>(c.fill_keep_files), 1, 1000));
    fill.finish();
  }
  node.finish();
  return c;
}

}  // namespace cavemap::mapping
