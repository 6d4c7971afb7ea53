#pragma once
// Who else has a device open: when a serial port is busy (another cavemapd, a terminal
// program), the daemon names the process instead of only saying "busy" (docs/install.md,
// "One daemon per set of devices").

#include <string>
#include <vector>

namespace cavemap::drivers {

// The other processes that hold `path` (the device it names, symlinks followed) open, from
// /proc/*/fd: "pid 1234 (cavemapd)". Processes this one may not inspect are not listed.
[[nodiscard]] std::vector<std::string> port_holders(const std::string& path);

}  // namespace cavemap::drivers
