#include "cavemap/drivers/port_holders.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace cavemap::drivers {

std::vector<std::string> port_holders(const std::string& path) {
  constexpr std::size_t kMaxListed = 8;
  std::vector<std::string> out;
  struct stat target {};
  if (::stat(path.c_str(), &target) != 0) return out;
  const bool is_device = S_ISCHR(target.st_mode) || S_ISBLK(target.st_mode);
  const std::string self = std::to_string(::getpid());
  std::error_code ec;
  for (const auto& proc : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string pid = proc.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0])) || pid == self) continue;
    std::error_code fd_ec;
    for (const auto& fd : std::filesystem::directory_iterator(proc.path() / "fd", fd_ec)) {
      struct stat st {};
      if (::stat(fd.path().c_str(), &st) != 0) continue;
      const bool same = is_device ? (st.st_mode & S_IFMT) == (target.st_mode & S_IFMT) &&
                                        st.st_rdev == target.st_rdev
                                  : st.st_dev == target.st_dev && st.st_ino == target.st_ino;
      if (!same) continue;
      std::string comm;
      std::getline(std::ifstream(proc.path() / "comm"), comm);
      out.push_back(fmt::format("pid {} ({})", pid, comm.empty() ? "?" : comm));
      break;
    }
    if (out.size() == kMaxListed) break;
  }
  return out;
}

}  // namespace cavemap::drivers
