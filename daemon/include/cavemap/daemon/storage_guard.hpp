#pragma once
// Whether the daemon may write another file of its own (a map snapshot, a filled map) into the
// state directory: not while the acquisition log is paused or stopped for want of space on the
// same filesystem, and not when the file would take that filesystem below the log's
// min_free_mb (docs/acquisition-log.md, "Disk full, unwritable, low space"). The recording is
// what a dive cannot repeat; a snapshot can be asked for again.
//
// The log's writer thread reports its state; the API's threads ask. Thread-safe.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>

namespace cavemap::daemon {

// A byte count as the storage messages give it: "12.3 MiB".
[[nodiscard]] std::string format_mib(std::uint64_t bytes);

class StorageGuard {
 public:
  StorageGuard(std::filesystem::path state_dir, std::filesystem::path log_dir,
               std::uint64_t min_free_bytes);

  // From the acquisition log: paused or stopped for space (with its message), or not.
  void set_log_out_of_space(std::optional<std::string> why);

  // Why `bytes` more must not be written into the state directory now, or nothing.
  [[nodiscard]] std::optional<std::string> refuse(std::uint64_t bytes) const;

  [[nodiscard]] const std::filesystem::path& state_dir() const { return state_dir_; }

 private:
  std::filesystem::path state_dir_;
  std::filesystem::path log_dir_;
  std::uint64_t min_free_bytes_;
  mutable std::mutex mutex_;
  std::optional<std::string> log_out_of_space_;
};

}  // namespace cavemap::daemon
