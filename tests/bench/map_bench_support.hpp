#pragma once
// Shared pieces of the map benchmarks: the workloads (a synthetic survey turned into cell-update
// lists once, by the slice model or the fan model, so every structure gets exactly the same work),
// the OctoMap adapter, process memory figures, and running a measurement in a child process under a
// memory limit so that a baseline that runs out of memory reports it instead of taking the
// machine down.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <octomap/OcTree.h>
#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/fan_model.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "map_workload.hpp"

namespace cavemap::bench {

struct CellUpdate {
  mapping::CellKey key;
  std::int8_t delta;
};

struct MapWorkload {
  std::vector<test::Sweep> survey;
  std::vector<std::vector<CellUpdate>> per_sweep;  // the model's updates, sweep by sweep, in order
  std::uint64_t updates = 0;
  std::uint64_t rays = 0;
  std::uint64_t bins = 0;
  mapping::CellKey lo, hi;  // bounding box of every update (inclusive)
  double beam_seconds = 0;  // the model producing the lists (the fan model with its map)
  std::string description;
};

// Built once per size and shared by the map benchmarks of one run: the survey through the slice
// model, which reads nothing of the map, so its list does not depend on the structure it feeds.
const MapWorkload& map_workload(const Context& ctx);
// The same survey through the default sensor model, the fan model, into an octree that is also
// its prior (as the map worker runs it): every update it applies to that map, in its order (a
// ping's arc cells first, then its free cells a brick at a time), the first observation's prior
// included. What users' maps get; replayed into a fresh octree it gives the model's map.
const MapWorkload& fan_workload(const Context& ctx);
// The beam model every benchmark uses (defaults, 0.1 m cells).
const mapping::BeamModel& bench_beam_model();
// A fresh fan model with the defaults (0.1 m cells). Fresh for every pass over a survey: it learns
// the background from the pings it reads, so a pass from a used one would map differently.
mapping::FanModel bench_fan_model();
inline constexpr double kBenchResolution = 0.1;
// The maps' parameters: the defaults with 0.1 m cells.
inline mapping::MapParams bench_params() {
  mapping::MapParams p;
  p.resolution_m = kBenchResolution;
  return p;
}

// The first cell (in brick order) that `ray`, through the bench's beam model, changes in the
// map `latest`, found on a private copy: what a delay benchmark waits to see in a later
// snapshot. None when the ray changes nothing.
std::optional<mapping::CellKey> first_cell_changed_by(const mapping::MapSnapshot& latest,
                                                      const mapping::PlacedRay& ray);

// OctoMap fed our deltas (as float log-odds) with our clamps: the same cell semantics.
void configure_octomap(octomap::OcTree& tree);
inline octomap::OcTreeKey octomap_key(mapping::CellKey k) {
  // OctoMap's lattice is ours offset by 2^15 (docs/method.md, "OctoMap's lattice and files").
  return {static_cast<octomap::key_type>(k.x + 32768), static_cast<octomap::key_type>(k.y + 32768),
          static_cast<octomap::key_type>(k.z + 32768)};
}

template <class Map>
void apply_updates(Map& map, const std::vector<CellUpdate>& updates) {
  for (const CellUpdate& u : updates) map.update(u.key, u.delta);
}
void apply_updates(octomap::OcTree& tree, const std::vector<CellUpdate>& updates);

// CPU seconds (user + system) of the calling thread while fn runs. The map benchmarks report
// these rather than wall-clock seconds: the machine they run on is shared, and a thread's own CPU
// time (page faults included, as system time) is what other load disturbs least.
double cpu_seconds(const std::function<void()>& fn);

// Resident set now and its peak since the last reset (bytes), from /proc/self/status.
std::uint64_t rss_bytes();
std::uint64_t peak_rss_bytes();
// Makes the peak equal to the current resident set (writes 5 to /proc/self/clear_refs).
void reset_peak_rss();

struct IsolatedResult {
  bool ok = false;
  bool out_of_memory = false;
  std::string error;
  nlohmann::json value;
};
// Runs fn in a forked child whose address space may grow by at most `budget_bytes`; fn's JSON
// comes back through a pipe. bad_alloc in the child is reported as out_of_memory.
IsolatedResult run_isolated(std::uint64_t budget_bytes, const std::function<nlohmann::json()>& fn);

std::string format_bytes(double bytes);

}  // namespace cavemap::bench
