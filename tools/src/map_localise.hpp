#pragma once
// cavemap map --localise LOG... -o MAP: the pose estimator and the localisation filter re-run
// from a log's device bytes (docs/localisation.md), the map built from the corrected rays.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cavemap::tools {

struct MapLocaliseOptions {
  std::vector<std::string> inputs;  // acquisition logs of one run, in order
  std::string output;
  std::string config;  // a cavemapd.json whose pose, map and localise sections replace the log's
  std::optional<std::uint64_t> seed;
  std::optional<std::uint32_t> particles;
  std::string track;    // a CSV of the raw and corrected pose at every ray, when given
  bool refine = false;  // a second pass over the corrected rays (map_refine.hpp)
};

// Returns the exit code; throws CommandError.
int run_map_localise(const MapLocaliseOptions& options);

}  // namespace cavemap::tools
