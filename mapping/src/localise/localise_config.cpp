#include "cavemap/mapping/localise/localise_config.hpp"

#include "cavemap/protocol/common/config_reader.hpp"

namespace cavemap::mapping::localise {
namespace {

PingLikelihoodParams parse_likelihood(protocol::ConfigNode& node) {
  PingLikelihoodParams p;
  p.range_sigma_m = node.get_double("range_sigma_m", p.range_sigma_m, 0.01, 10.0);
  p.outlier_weight = node.get_double("outlier_weight", p.outlier_weight, 1e-6, 0.99);
  p.unexplained_sigmas = node.get_double("unexplained_sigmas", p.unexplained_sigmas, 0.0, 10.0);
  p.occupied_p = node.get_double("occupied_p", p.occupied_p, 0.51, 0.99);
  p.free_p = node.get_double("free_p", p.free_p, 0.01, 0.49);
  p.in_plane_rays = static_cast<int>(node.get_int("in_plane_rays", p.in_plane_rays, 1, 8));
  p.out_of_plane_rays =
      static_cast<int>(node.get_int("out_of_plane_rays", p.out_of_plane_rays, 1, 8));
  p.in_plane_width_deg = node.get_double("in_plane_width_deg", p.in_plane_width_deg, 0.0, 89.0);
  p.out_of_plane_width_deg =
      node.get_double("out_of_plane_width_deg", p.out_of_plane_width_deg, 0.0, 119.0);
  p.min_range_m = node.get_double("min_range_m", p.min_range_m, 0.0, 1000.0);
  if (const std::string why = validate(p); !why.empty()) node.fail("range_sigma_m", why);
  node.finish();
  return p;
}

ScanMatchConfig parse_scan_match(protocol::ConfigNode& node) {
  ScanMatchConfig c;
  ScanMatchParams& m = c.match;
  m.point_sigma_m = node.get_double("point_sigma_m", m.point_sigma_m, 0.01, 10.0);
  m.outlier_weight = node.get_double("outlier_weight", m.outlier_weight, 1e-6, 0.99);
  m.point_weight = node.get_double("point_weight", m.point_weight, 1e-4, 10.0);
  m.occupied_p = node.get_double("occupied_p", m.occupied_p, 0.51, 0.99);
  m.min_points = static_cast<std::uint32_t>(node.get_int("min_points", m.min_points, 1, 100000));
  m.min_overlap = node.get_double("min_overlap", m.min_overlap, 0.0, 1.0);
  m.min_search_m = node.get_double("min_search_m", m.min_search_m, 0.05, 20.0);
  m.max_search_m = node.get_double("max_search_m", m.max_search_m, m.min_search_m, 20.0);
  m.max_search_heading_deg =
      node.get_double("max_search_heading_deg", m.max_search_heading_deg, 0.0, 30.0);
  m.heading_step_deg = node.get_double("heading_step_deg", m.heading_step_deg, 0.01, 5.0);
  m.max_constrained_sigma_m =
      node.get_double("max_constrained_sigma_m", m.max_constrained_sigma_m, 0.01, 10.0);
  m.max_constrained_heading_deg =
      node.get_double("max_constrained_heading_deg", m.max_constrained_heading_deg, 0.01, 30.0);
  m.min_correction_sigmas =
      node.get_double("min_correction_sigmas", m.min_correction_sigmas, 0.0, 100.0);
  c.scan_turn_deg = node.get_double("scan_turn_deg", c.scan_turn_deg, 10.0, 3600.0);
  c.correction_smoothing_s =
      node.get_double("correction_smoothing_s", c.correction_smoothing_s, 0.0, 600.0);
  c.max_scan_pings =
      static_cast<std::uint32_t>(node.get_int("max_scan_pings", c.max_scan_pings, 10, 100000));
  c.max_gap_s = node.get_double("max_gap_s", c.max_gap_s, 0.01, 600.0);
  c.fit_scan_motion = node.get_bool("fit_scan_motion", c.fit_scan_motion);
  node.finish();
  return c;
}

LiveLocaliseConfig parse_live(protocol::ConfigNode& node) {
  LiveLocaliseConfig l;
  l.enabled = node.get_bool("enabled", l.enabled);
  l.max_lag_s = node.get_double("max_lag_s", l.max_lag_s, 0.01, 3600.0);
  l.min_particles =
      static_cast<std::uint32_t>(node.get_int("min_particles", l.min_particles, 1, 100000));
  node.finish();
  return l;
}

}  // namespace

LocaliseConfig parse_localise_config(protocol::ConfigNode& node) {
  LocaliseConfig c;
  c.method = node.get_choice("method", "particles", {"particles", "scan_match"}) == "scan_match"
                 ? LocaliseMethod::scan_match
                 : LocaliseMethod::particles;
  {
    protocol::ConfigNode s = node.child("scan_match");
    c.scan_match = parse_scan_match(s);
  }
  c.particles = static_cast<std::uint32_t>(node.get_int("particles", c.particles, 1, 100000));
  c.resample_threshold = node.get_double("resample_threshold", c.resample_threshold, 0.0, 1.0);
  c.resample_min_pings = static_cast<std::uint32_t>(
      node.get_int("resample_min_pings", c.resample_min_pings, 0, 1000000));
  c.map_delay_pings =
      static_cast<std::uint32_t>(node.get_int("map_delay_pings", c.map_delay_pings, 0, 100000));
  c.seed = static_cast<std::uint64_t>(
      node.get_int("seed", static_cast<std::int64_t>(c.seed), 0, std::int64_t{1} << 62));
  c.horizontal_tau_s = node.get_double("horizontal_tau_s", c.horizontal_tau_s, 0.01, 1e6);
  c.vertical_tau_s = node.get_double("vertical_tau_s", c.vertical_tau_s, 0.01, 1e6);
  c.heading_tau_s = node.get_double("heading_tau_s", c.heading_tau_s, 0.01, 1e6);
  c.motion_smoothing_s = node.get_double("motion_smoothing_s", c.motion_smoothing_s, 0.0, 3600.0);
  c.sigma_scale = node.get_double("sigma_scale", c.sigma_scale, 0.0, 100.0);
  c.min_horizontal_sigma_m =
      node.get_double("min_horizontal_sigma_m", c.min_horizontal_sigma_m, 0.0, 100.0);
  c.min_vertical_sigma_m =
      node.get_double("min_vertical_sigma_m", c.min_vertical_sigma_m, 0.0, 100.0);
  c.min_heading_sigma_deg =
      node.get_double("min_heading_sigma_deg", c.min_heading_sigma_deg, 0.0, 180.0);
  c.likelihood_weight = node.get_double("likelihood_weight", c.likelihood_weight, 0.0, 100.0);
  const std::string match =
      node.get_choice("match", "all", {"all", "horizontal", "vertical", "none"});
  c.match = match == "all"          ? MatchScans::all
            : match == "horizontal" ? MatchScans::horizontal
            : match == "vertical"   ? MatchScans::vertical
                                    : MatchScans::none;
  {
    protocol::ConfigNode l = node.child("likelihood");
    c.likelihood = parse_likelihood(l);
  }
  {
    protocol::ConfigNode l = node.child("live");
    c.live = parse_live(l);
  }
  node.finish();
  return c;
}

}  // namespace cavemap::mapping::localise
