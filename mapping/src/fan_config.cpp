#include "cavemap/mapping/fan_config.hpp"

namespace cavemap::mapping {
namespace {

EchoDetectorParams parse_detection(protocol::ConfigNode& node) {
  EchoDetectorParams d;
  d.adaptive = node.get_bool("adaptive", d.adaptive);
  d.min_threshold = node.get_double("min_threshold", d.min_threshold, 1.0, 255.0);
  d.sigma_factor = node.get_double("sigma_factor", d.sigma_factor, 0.0, 20.0);
  d.min_spread = node.get_double("min_spread", d.min_spread, 0.0, 255.0);
  d.ring_down_counts = node.get_double("ring_down_counts", d.ring_down_counts, 1.0, 256.0);
  d.min_range_m = node.get_double("min_range_m", d.min_range_m, 0.0, 100.0);
  d.min_run_bins = static_cast<int>(node.get_int("min_run_bins", d.min_run_bins, 1, 16));
  d.warmup_pings = static_cast<int>(node.get_int("warmup_pings", d.warmup_pings, 1, 100000));
  d.memory_pings = static_cast<int>(node.get_int("memory_pings", d.memory_pings, 1, 1000000));
  // The ties between keys, each in range alone: the error names the key that breaks the tie.
  if (const std::string why = validate(d); !why.empty()) {
    node.fail(d.ring_down_counts < d.min_threshold ? "ring_down_counts" : "memory_pings", why);
  }
  node.finish();
  return d;
}

}  // namespace

FanParams parse_fan_params(protocol::ConfigNode& node) {
  FanParams f;
  f.in_plane_width_deg = node.get_double("in_plane_width_deg", f.in_plane_width_deg, 0.1, 89.0);
  f.out_of_plane_width_deg =
      node.get_double("out_of_plane_width_deg", f.out_of_plane_width_deg, 0.1, 119.0);
  f.free_half_width_deg = node.get_double("free_half_width_deg", f.free_half_width_deg, 0.0, 60.0);
  f.occupied_in_plane_half_deg =
      node.get_double("occupied_in_plane_half_deg", f.occupied_in_plane_half_deg, 0.01, 45.0);
  f.free_p = node.get_double("free_p", f.free_p, 0.01, 0.5);
  f.return_p = node.get_double("return_p", f.return_p, 0.5, 0.99);
  f.strong_return_p = node.get_double("strong_return_p", f.strong_return_p, 0.5, 0.99);
  f.strong_return_counts =
      node.get_double("strong_return_counts", f.strong_return_counts, 1.0, 255.0);
  f.first_observation_p = node.get_double("first_observation_p", f.first_observation_p, 0.01, 0.99);
  f.confident_p = node.get_double("confident_p", f.confident_p, 0.51, 1.0);
  f.prior_exponent = node.get_double("prior_exponent", f.prior_exponent, 0.0, 16.0);
  f.arc_half_depth_m = node.get_double("arc_half_depth_m", f.arc_half_depth_m, 0.0, 5.0);
  f.arc_offset_m = node.get_double("arc_offset_m", f.arc_offset_m, -1.0, 1.0);
  f.unsupported_share = node.get_double("unsupported_share", f.unsupported_share, 0.0, 1.0);
  f.support_depth_m = node.get_double("support_depth_m", f.support_depth_m, 0.0, 5.0);
  f.free_margin_bins =
      static_cast<int>(node.get_int("free_margin_bins", f.free_margin_bins, 0, 16));
  f.free_without_return_m =
      node.get_double("free_without_return_m", f.free_without_return_m, 0.0, 1000.0);
  f.max_range_m = node.get_double("max_range_m", f.max_range_m, 0.0, 1000.0);
  f.surface_margin_m = node.get_double("surface_margin_m", f.surface_margin_m, 0.0, 10.0);
  f.mirror_surface = node.get_bool("mirror_surface", f.mirror_surface);
  {
    protocol::ConfigNode d = node.child("detection");
    f.detection = parse_detection(d);
  }
  // The checks that tie keys together (half widths within the widths, strong above weak), in
  // validate()'s order: the error names the key that breaks the tie.
  if (const std::string why = validate(f); !why.empty()) {
    const char* key = f.free_half_width_deg > 0.5 * f.out_of_plane_width_deg ? "free_half_width_deg"
                      : f.occupied_in_plane_half_deg > 0.5 * f.in_plane_width_deg
                          ? "occupied_in_plane_half_deg"
                          : "strong_return_p";
    node.fail(key, why);
  }
  node.finish();
  return f;
}

}  // namespace cavemap::mapping
