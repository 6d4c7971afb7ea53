// USB discovery's sysfs walk (drivers/usb) on any tree: the input describes a fake
// /sys/bus/usb/devices, one entry per line, "path" for a directory or "path=text" for an
// attribute file (idVendor, idProduct, serial, or anything else), paths relative to the
// devices folder. The tree is made in a private temporary folder, then listed and searched.
// Never a crash or an exception; every tty found is a ttyUSB/ttyACM name under a USB device
// (not an interface, not a root hub) whose IDs parse, in sysname order; find() takes only what
// the match allows; parse_usb_id and to_string agree on every text they are given.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "cavemap/drivers/usb/usb_discovery.hpp"

namespace {

namespace fs = std::filesystem;
using namespace cavemap::drivers::usb;

constexpr std::size_t kMaxEntries = 64;
constexpr std::size_t kMaxPath = 128;
constexpr std::size_t kMaxComponents = 6;
constexpr std::size_t kMaxText = 256;

// The fuzzer's own folder, made once per process, emptied before every input, removed at exit.
struct PrivateFolder {
  fs::path path;
  PrivateFolder() {
    // In memory where there is a tmpfs for it: every input builds and removes a small tree.
    const char* base = std::getenv("TMPDIR");
    const std::string dir = base != nullptr                ? base
                            : fs::is_directory("/dev/shm") ? "/dev/shm"
                                                           : "/tmp";
    std::string pattern = dir + "/fuzz-usb-sysfs-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    path = pattern;
  }
  ~PrivateFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  PrivateFolder(const PrivateFolder&) = delete;
  PrivateFolder& operator=(const PrivateFolder&) = delete;
};

const fs::path& sysfs_root() {
  static const PrivateFolder folder;
  return folder.path;
}

// A path that stays inside the tree: relative, no "." or "..", a small character set.
bool safe_relative_path(std::string_view p) {
  if (p.empty() || p.size() > kMaxPath || p.front() == '/') return false;
  std::size_t components = 0;
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = std::min(p.find('/', start), p.size());
    const std::string_view c = p.substr(start, end - start);
    if (c.empty() || c == "." || c == "..") return false;
    for (const char ch : c) {
      const auto u = static_cast<unsigned char>(ch);
      if (std::isalnum(u) == 0 && ch != '.' && ch != '_' && ch != '-' && ch != ':' && ch != '+') {
        return false;
      }
    }
    if (++components > kMaxComponents) return false;
    start = end + 1;
  }
  return true;
}

void build_tree(const fs::path& devices, std::string_view input, std::vector<std::string>& texts) {
  std::size_t entries = 0;
  while (!input.empty() && entries < kMaxEntries) {
    const std::size_t nl = std::min(input.find('\n'), input.size());
    const std::string_view line = input.substr(0, nl);
    input.remove_prefix(std::min(nl + 1, input.size()));
    const std::size_t eq = line.find('=');
    const std::string_view path = line.substr(0, eq);
    if (!safe_relative_path(path)) continue;
    ++entries;
    std::error_code ec;
    if (eq == std::string_view::npos) {
      fs::create_directories(devices / path, ec);
      continue;
    }
    const std::string_view text = line.substr(eq + 1, kMaxText);
    texts.emplace_back(text);
    const fs::path file = devices / path;
    fs::create_directories(file.parent_path(), ec);
    if (fs::is_directory(file, ec)) continue;
    std::ofstream(file, std::ios::binary) << text << '\n';
  }
}

bool is_tty_name(const std::string& n) {
  return n.starts_with("ttyUSB") || n.starts_with("ttyACM");
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const fs::path& root = sysfs_root();
  const fs::path devices = root / "bus" / "usb" / "devices";
  std::error_code ec;
  fs::remove_all(root / "bus", ec);
  // Half the inputs walk a tree that has no devices folder at all (a machine without USB).
  const bool usb_present = size == 0 || (data[0] & 1) == 0;
  std::vector<std::string> texts;
  if (usb_present) {
    fs::create_directories(devices, ec);
    build_tree(devices, input, texts);
  }

  std::error_code list_ec;
  const std::vector<UsbTty> ttys = list_usb_ttys(root, list_ec);
  if (!usb_present && (!list_ec || !ttys.empty())) __builtin_trap();
  for (std::size_t i = 0; i < ttys.size(); ++i) {
    const UsbTty& t = ttys[i];
    if (!is_tty_name(t.tty)) __builtin_trap();
    if (t.sysname.empty() || t.sysname.find(':') != std::string::npos ||
        t.sysname.starts_with("usb")) {
      __builtin_trap();
    }
    if (i > 0 && !(ttys[i - 1].sysname < t.sysname)) __builtin_trap();
    const auto again = parse_usb_id(to_string(t.id));
    if (!again || !(*again == t.id)) __builtin_trap();
  }

  // A GPS-only match takes a listed device with a GPS ID; a serial match only that serial.
  UsbMatch gps;
  gps.ids.assign(default_gps_ids().begin(), default_gps_ids().end());
  gps.bridge_ids.assign(default_bridge_ids().begin(), default_bridge_ids().end());
  gps.sysfs_root = root;
  std::error_code find_ec;
  if (const auto found = find(gps, find_ec)) {
    if (!gps.may_take(found->id, found->serial)) __builtin_trap();
    if (std::find_if(ttys.begin(), ttys.end(),
                     [&](const UsbTty& t) { return t.sysname == found->sysname; }) == ttys.end()) {
      __builtin_trap();
    }
  }
  UsbMatch by_serial = gps;
  by_serial.serial = texts.empty() ? std::string("X") : texts.front();
  if (const auto found = find(by_serial, find_ec)) {
    if (found->serial != by_serial.serial) __builtin_trap();
  }
  (void)by_serial.describe();

  // The ID parser on every attribute text: what it accepts prints back the same, lowercased.
  for (const std::string& text : texts) {
    if (const auto id = parse_usb_id(text)) {
      if (to_string(*id) != lower(text)) __builtin_trap();
    }
  }
  return 0;
}
