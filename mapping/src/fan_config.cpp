#include "cavemap/mapping/fan_config.hpp"

namespace cavemap::mapping {
namespace {

using protocol::key;

const protocol::ConfigKeys<EchoDetectorParams>& detection_keys() {
  using D = EchoDetectorParams;
  static const protocol::ConfigKeys<D> keys = {
      key("adaptive", &D::adaptive),
      key("min_threshold", &D::min_threshold, 1.0, 255.0),
      key("sigma_factor", &D::sigma_factor, 0.0, 20.0),
      key("min_spread", &D::min_spread, 0.0, 255.0),
      key("ring_down_counts", &D::ring_down_counts, 1.0, 256.0),
      key("min_range_m", &D::min_range_m, 0.0, 100.0),
      key("min_run_bins", &D::min_run_bins, 1, 16),
      key("warmup_pings", &D::warmup_pings, 1, 100000),
      key("memory_pings", &D::memory_pings, 1, 1000000),
      key("max_returns", &D::max_returns, 1, 2),
      key("min_gap_bins", &D::min_gap_bins, 1, 64),
  };
  return keys;
}

const protocol::ConfigKeys<FanParams>& fan_keys() {
  using F = FanParams;
  static const protocol::ConfigKeys<F> keys = {
      key("in_plane_width_deg", &F::in_plane_width_deg, 0.1, 89.0),
      key("out_of_plane_width_deg", &F::out_of_plane_width_deg, 0.1, 119.0),
      key("free_half_width_deg", &F::free_half_width_deg, 0.0, 60.0),
      key("occupied_in_plane_half_deg", &F::occupied_in_plane_half_deg, 0.01, 45.0),
      key("free_p", &F::free_p, 0.01, 0.5),
      key("return_p", &F::return_p, 0.5, 0.99),
      key("strong_return_p", &F::strong_return_p, 0.5, 0.99),
      key("strong_return_counts", &F::strong_return_counts, 1.0, 255.0),
      key("first_observation_p", &F::first_observation_p, 0.01, 0.99),
      key("confident_p", &F::confident_p, 0.51, 1.0),
      key("prior_exponent", &F::prior_exponent, 0.0, 16.0),
      key("arc_half_depth_m", &F::arc_half_depth_m, 0.0, 5.0),
      key("arc_offset_m", &F::arc_offset_m, -1.0, 1.0),
      key("unsupported_share", &F::unsupported_share, 0.0, 1.0),
      key("support_depth_m", &F::support_depth_m, 0.0, 5.0),
      key("free_margin_bins", &F::free_margin_bins, 0, 16),
      key("free_without_return_m", &F::free_without_return_m, 0.0, 1000.0),
      key("max_range_m", &F::max_range_m, 0.0, 1000.0),
      key("surface_margin_m", &F::surface_margin_m, 0.0, 10.0),
      key("mirror_surface", &F::mirror_surface),
      key("second_return_weight", &F::second_return_weight, 0.0, 1.0),
      key("first_before_second_weight", &F::first_before_second_weight, 0.0, 1.0),
      key("slope_max_incidence_deg", &F::slope_max_incidence_deg, 0.0, 89.0),
      key("slope_max_gap_s", &F::slope_max_gap_s, 0.0, 60.0),
      key("free_along_slope", &F::free_along_slope),
  };
  return keys;
}

EchoDetectorParams parse_detection(protocol::ConfigNode& node) {
  EchoDetectorParams d;
  read_keys(node, detection_keys(), d);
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
  read_keys(node, fan_keys(), f);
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

protocol::KeyDefaults fan_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", fan_keys());
  add_defaults(out, "detection.", detection_keys());
  return out;
}

}  // namespace cavemap::mapping
