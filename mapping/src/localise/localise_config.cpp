#include "cavemap/mapping/localise/localise_config.hpp"

#include <algorithm>

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping::localise {
namespace {

using protocol::key;

constexpr EnumNames<LocaliseMethod, 4> kMethodNames{{{
    {LocaliseMethod::particles, "particles"},
    {LocaliseMethod::scan_match, "scan_match"},
    {LocaliseMethod::kalman, "kalman"},
    {LocaliseMethod::scan_graph, "scan_graph"},
}}};
static_assert(kMethodNames.names_each_value_once(static_cast<std::size_t>(LocaliseMethod::count_)));

constexpr EnumNames<MatchScans, 4> kMatchScansNames{{{
    {MatchScans::all, "all"},
    {MatchScans::horizontal, "horizontal"},
    {MatchScans::vertical, "vertical"},
    {MatchScans::none, "none"},
}}};

const protocol::ConfigKeys<PingLikelihoodParams>& likelihood_keys() {
  using P = PingLikelihoodParams;
  static const protocol::ConfigKeys<P> keys = {
      key("range_sigma_m", &P::range_sigma_m, 0.01, 10.0),
      key("outlier_weight", &P::outlier_weight, 1e-6, 0.99),
      key("unexplained_sigmas", &P::unexplained_sigmas, 0.0, 10.0),
      key("occupied_p", &P::occupied_p, 0.51, 0.99),
      key("free_p", &P::free_p, 0.01, 0.49),
      key("in_plane_rays", &P::in_plane_rays, 1, 8),
      key("out_of_plane_rays", &P::out_of_plane_rays, 1, 8),
      key("in_plane_width_deg", &P::in_plane_width_deg, 0.0, 89.0),
      key("out_of_plane_width_deg", &P::out_of_plane_width_deg, 0.0, 119.0),
      key("min_range_m", &P::min_range_m, 0.0, 1000.0),
  };
  return keys;
}

const protocol::ConfigKeys<LocaliseConfig>& localise_keys() {
  using C = LocaliseConfig;
  static const protocol::ConfigKeys<C> keys = {
      key("particles", &C::particles, 1, 100000),
      key("resample_threshold", &C::resample_threshold, 0.0, 1.0),
      key("resample_min_pings", &C::resample_min_pings, 0, 1000000),
      key("map_delay_pings", &C::map_delay_pings, 0, 100000),
      key("seed", &C::seed, std::int64_t{0}, std::int64_t{1} << 62),
      key("horizontal_tau_s", &C::horizontal_tau_s, 0.01, 1e6),
      key("vertical_tau_s", &C::vertical_tau_s, 0.01, 1e6),
      key("heading_tau_s", &C::heading_tau_s, 0.01, 1e6),
      key("motion_smoothing_s", &C::motion_smoothing_s, 0.0, 3600.0),
      key("sigma_scale", &C::sigma_scale, 0.0, 100.0),
      key("min_horizontal_sigma_m", &C::min_horizontal_sigma_m, 0.0, 100.0),
      key("min_vertical_sigma_m", &C::min_vertical_sigma_m, 0.0, 100.0),
      key("min_heading_sigma_deg", &C::min_heading_sigma_deg, 0.0, 180.0),
      key("likelihood_weight", &C::likelihood_weight, 0.0, 100.0),
      key("match", &C::match, kMatchScansNames),
      key("method", &C::method, kMethodNames),
  };
  return keys;
}

PingLikelihoodParams parse_likelihood(protocol::ConfigNode& node) {
  PingLikelihoodParams p;
  read_keys(node, likelihood_keys(), p);
  if (const std::string why = validate(p); !why.empty()) node.fail("range_sigma_m", why);
  node.finish();
  return p;
}

const protocol::ConfigKeys<ScanMatchParams>& scan_match_params_keys() {
  using M = ScanMatchParams;
  static const protocol::ConfigKeys<M> keys = {
      key("point_sigma_m", &M::point_sigma_m, 0.01, 10.0),
      key("outlier_weight", &M::outlier_weight, 1e-6, 0.99),
      key("point_weight", &M::point_weight, 1e-4, 10.0),
      key("occupied_p", &M::occupied_p, 0.51, 0.99),
      key("min_points", &M::min_points, 1, 100000),
      key("min_overlap", &M::min_overlap, 0.0, 1.0),
      key("min_search_m", &M::min_search_m, 0.05, 20.0),
      // At least min_search_m: checked after the table (parse_scan_match).
      key("max_search_m", &M::max_search_m, 0.05, 20.0),
      key("max_search_heading_deg", &M::max_search_heading_deg, 0.0, 30.0),
      key("heading_step_deg", &M::heading_step_deg, 0.01, 5.0),
      key("max_constrained_sigma_m", &M::max_constrained_sigma_m, 0.01, 10.0),
      key("max_constrained_heading_deg", &M::max_constrained_heading_deg, 0.01, 30.0),
      key("min_correction_sigmas", &M::min_correction_sigmas, 0.0, 100.0),
  };
  return keys;
}

const protocol::ConfigKeys<ScanMatchConfig>& scan_match_keys() {
  using S = ScanMatchConfig;
  static const protocol::ConfigKeys<S> keys = protocol::joined<S>({
      protocol::within(&S::match, scan_match_params_keys()),
      {
          key("scan_turn_deg", &S::scan_turn_deg, 10.0, 3600.0),
          key("correction_smoothing_s", &S::correction_smoothing_s, 0.0, 600.0),
          key("max_scan_pings", &S::max_scan_pings, 10, 100000),
          key("max_gap_s", &S::max_gap_s, 0.01, 600.0),
          key("fit_scan_motion", &S::fit_scan_motion),
      },
  });
  return keys;
}

ScanMatchConfig parse_scan_match(protocol::ConfigNode& node) {
  ScanMatchConfig c;
  read_keys(node, scan_match_keys(), c);
  if (c.match.max_search_m < c.match.min_search_m) {
    node.fail("max_search_m", "must not be below min_search_m");
  }
  node.finish();
  return c;
}

const protocol::ConfigKeys<KalmanConfig>& kalman_keys() {
  using K = KalmanConfig;
  static const protocol::ConfigKeys<K> keys = {
      key("range_sigma_m", &K::range_sigma_m, 0.01, 10.0),
      key("measurement_weight", &K::measurement_weight, 1e-4, 100.0),
      key("gate_sigmas", &K::gate_sigmas, 0.5, 100.0),
      key("occupied_p", &K::occupied_p, 0.51, 0.99),
      key("out_of_plane_rays", &K::out_of_plane_rays, 1, 8),
      key("surface_offset_cells", &K::surface_offset_cells, -10.0, 10.0),
      key("lateral_step_m", &K::lateral_step_m, 0.01, 10.0),
      key("max_incidence_deg", &K::max_incidence_deg, 1.0, 89.0),
  };
  return keys;
}

KalmanConfig parse_kalman(protocol::ConfigNode& node) {
  KalmanConfig k;
  read_keys(node, kalman_keys(), k);
  node.finish();
  return k;
}

const protocol::ConfigKeys<ScanGraphConfig>& scan_graph_keys() {
  using G = ScanGraphConfig;
  static const protocol::ConfigKeys<G> keys = {
      key("max_pair_distance_m", &G::max_pair_distance_m, 0.1, 1000.0),
      key("planes", &G::planes, kMatchScansNames),
      key("max_pairs_per_scan", &G::max_pairs_per_scan, 0, 100),
      key("band_m", &G::band_m, 0.0, 10.0),
      key("robust_sigmas", &G::robust_sigmas, 0.1, 100.0),
      key("robust_iterations", &G::robust_iterations, 0, 100),
      key("max_scans", &G::max_scans, 1, 2000),
      key("fit_scan_motion", &G::fit_scan_motion),
  };
  return keys;
}

ScanGraphConfig parse_scan_graph(protocol::ConfigNode& node) {
  ScanGraphConfig g;
  read_keys(node, scan_graph_keys(), g);
  node.finish();
  return g;
}

const protocol::ConfigKeys<LiveLocaliseConfig>& live_keys() {
  using L = LiveLocaliseConfig;
  static const protocol::ConfigKeys<L> keys = {
      key("enabled", &L::enabled),
      key("max_lag_s", &L::max_lag_s, 0.01, 3600.0),
      key("min_particles", &L::min_particles, 1, 100000),
  };
  return keys;
}

LiveLocaliseConfig parse_live(protocol::ConfigNode& node) {
  LiveLocaliseConfig l;
  read_keys(node, live_keys(), l);
  node.finish();
  return l;
}

}  // namespace

LocaliseConfig parse_localise_config(protocol::ConfigNode& node) {
  LocaliseConfig c;
  read_keys(node, localise_keys(), c);
  {
    protocol::ConfigNode m = node.child("scan_match");
    c.scan_match = parse_scan_match(m);
  }
  {
    protocol::ConfigNode g = node.child("scan_graph");
    c.scan_graph = parse_scan_graph(g);
  }
  {
    protocol::ConfigNode k = node.child("kalman");
    c.kalman = parse_kalman(k);
  }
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

PriorSigmas prior_sigmas(const LocaliseConfig& config, const pose::RovState& s) {
  const double k = config.sigma_scale;
  return {std::max(config.min_horizontal_sigma_m, k * s.sigma_horizontal_m),
          std::max(config.min_vertical_sigma_m, k * s.sigma_vertical_m),
          std::max(config.min_heading_sigma_deg, k * s.sigma_heading_deg)};
}

protocol::KeyDefaults localise_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", localise_keys());
  add_defaults(out, "likelihood.", likelihood_keys());
  add_defaults(out, "scan_match.", scan_match_keys());
  add_defaults(out, "scan_graph.", scan_graph_keys());
  add_defaults(out, "kalman.", kalman_keys());
  add_defaults(out, "live.", live_keys());
  return out;
}

}  // namespace cavemap::mapping::localise
