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
