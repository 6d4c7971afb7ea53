#pragma once
// Config section "acquisition_log" (docs/config.md, docs/acquisition-log.md).

#include <chrono>
#include <cstdint>
#include <filesystem>

namespace cavemap::daemon {

struct AcquisitionLogConfig {
  bool enabled = true;
  // Relative paths are under state_dir.
  std::filesystem::path directory = "logs";
  // Data reaches the disk (write(2), so it survives the process) at least this often ...
  std::chrono::milliseconds flush_interval{200};
  // ... and is fsynced (survives power loss) about this often.
  std::chrono::milliseconds fsync_interval{1000};
  // A new file after this many bytes or this long, whichever comes first.
  std::uint64_t rotate_bytes = std::uint64_t{1} << 30;
  std::chrono::seconds rotate_interval{3600};
  // Bytes waiting for the writer thread; beyond this, new data is dropped and counted (the
  // event loop never waits for the disk).
  std::size_t queue_bytes = 16 << 20;
  // Free space: warn below the first; below the second, close the file cleanly and pause
  // until space returns.
  std::uint64_t low_space_warn_bytes = std::uint64_t{1} << 30;
  std::uint64_t min_free_bytes = std::uint64_t{64} << 20;
  // Log decoded records as JSON channels besides the raw bytes.
  bool decoded = true;
  // Foxglove channels beside the raw bytes (pose, beam, track, GPS, the map as a point cloud),
  // so Lichtblick shows a recorded dive without cavemap (docs/viewer.md).
  bool foxglove = true;
  std::chrono::seconds foxglove_map_interval{30};  // the map's cloud and slice; 0: never
};

}  // namespace cavemap::daemon
