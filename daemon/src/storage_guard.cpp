#include "cavemap/daemon/storage_guard.hpp"

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <fmt/format.h>

namespace cavemap::daemon {
namespace {

// The nearest existing directory at or above `p` (the directories may not exist yet).
std::filesystem::path existing(std::filesystem::path p) {
  std::error_code ec;
  while (!p.empty() && !std::filesystem::exists(p, ec)) p = p.parent_path();
  return p.empty() ? std::filesystem::path("/") : p;
}

std::optional<dev_t> device_of(const std::filesystem::path& p) {
  struct stat st {};
  if (::stat(existing(p).c_str(), &st) != 0) return std::nullopt;
  return st.st_dev;
}

}  // namespace

std::string format_mib(std::uint64_t bytes) {
  return fmt::format("{:.1f} MiB", static_cast<double>(bytes) / (1 << 20));
}

StorageGuard::StorageGuard(std::filesystem::path state_dir, std::filesystem::path log_dir,
                           std::uint64_t min_free_bytes)
    : state_dir_(std::move(state_dir)),
      log_dir_(std::move(log_dir)),
      min_free_bytes_(min_free_bytes) {}

void StorageGuard::set_log_out_of_space(std::optional<std::string> why) {
  std::lock_guard lock(mutex_);
  log_out_of_space_ = std::move(why);
}

std::optional<std::string> StorageGuard::refuse(std::uint64_t bytes) const {
  {
    std::lock_guard lock(mutex_);
    if (log_out_of_space_) {
      const auto a = device_of(state_dir_), b = device_of(log_dir_);
      if (!a || !b || *a == *b) {
        return fmt::format(
            "not written: the acquisition log is stopped for want of space on "
            "the same disk ({}); free some and ask again",
            *log_out_of_space_);
      }
    }
  }
  struct statvfs s {};
  if (::statvfs(existing(state_dir_).c_str(), &s) != 0) return std::nullopt;
  const std::uint64_t free = static_cast<std::uint64_t>(s.f_bavail) * s.f_frsize;
  if (free < bytes || free - bytes < min_free_bytes_) {
    return fmt::format(
        "not written: {} would leave {} free on {}, less than the {} the "
        "acquisition log keeps (acquisition_log.min_free_mb)",
        format_mib(bytes), format_mib(free > bytes ? free - bytes : 0), state_dir_.string(),
        format_mib(min_free_bytes_));
  }
  return std::nullopt;
}

}  // namespace cavemap::daemon
