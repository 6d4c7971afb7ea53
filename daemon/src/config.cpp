#include "cavemap/daemon/config.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <functional>
#include <map>

#include <fmt/format.h>
#include <boost/asio/ip/address.hpp>

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

using protocol::ConfigError;
using protocol::ConfigNode;

constexpr std::array kRoles = {
    DeviceRole{"sonar", "seanet"},
    DeviceRole{"rov", "videoray-pro3"},  // the thesis's ROV is a Pro III (docs/rov.md)
    DeviceRole{"tether", "kcf-tether"},
    DeviceRole{"gps", "nmea-gps"},
};

viewer::HttpConfig parse_http(ConfigNode& node, const std::string& api_token) {
  viewer::HttpConfig h;
  constexpr std::int64_t kMiB = 1 << 20;
  h.enabled = node.get_bool("enabled", h.enabled);
  h.bind = node.get_string("bind", h.bind);
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(h.bind, ec);
  if (ec) node.fail("bind", fmt::format("\"{}\" is not an IP address", h.bind));
  h.port = static_cast<unsigned>(node.get_int("port", h.port, 0, 65535));
  h.token = node.get_string("token", api_token);  // the JSON API's token unless set here
  if (h.enabled && !address.is_loopback() && h.token.empty()) {
    node.fail("token", fmt::format("required (here or as api.token) when api.http.bind ({}) is "
                                   "not a loopback address",
                                   h.bind));
  }
  h.max_connections = static_cast<std::size_t>(node.get_int("max_connections", 32, 1, 1024));
  h.max_queue_bytes = static_cast<std::size_t>(node.get_int("max_queue_mb", 32, 1, 1024) * kMiB);
  h.update_interval =
      std::chrono::milliseconds(node.get_int("update_interval_ms", 500, 50, 60'000));
  h.write_timeout = std::chrono::seconds(node.get_int("write_timeout_s", 20, 1, 3600));
  h.idle_timeout = std::chrono::seconds(node.get_int("idle_timeout_s", 30, 1, 3600));
  h.web_root = node.get_string("web_root", "");
  h.three_dir = node.get_string("three_dir", h.three_dir.string());
  node.finish();
  return h;
}

ApiConfig parse_api(ConfigNode& node) {
  ApiConfig a;
  a.bind = node.get_string("bind", a.bind);
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(a.bind, ec);
  if (ec) node.fail("bind", fmt::format("\"{}\" is not an IP address", a.bind));
  a.port = static_cast<unsigned>(node.get_int("port", a.port, 0, 65535));
  a.token = node.get_string("token", "");
  if (!address.is_loopback() && a.token.empty()) {
    node.fail("token",
              fmt::format("required when api.bind ({}) is not a loopback address", a.bind));
  }
  a.max_clients = static_cast<std::size_t>(node.get_int("max_clients", 64, 1, 1024));
  a.max_line_bytes =
      static_cast<std::size_t>(node.get_int("max_line_bytes", 64 * 1024, 256, 16 << 20));
  a.max_queue_bytes =
      static_cast<std::size_t>(node.get_int("max_queue_bytes", 8 << 20, 4096, 1 << 30));
  a.idle_timeout = std::chrono::seconds(node.get_int("idle_timeout_s", 300, 1, 86400 * 7));
  {
    ConfigNode http = node.child("http");
    a.http = parse_http(http, a.token);
  }
  node.finish();
  return a;
}

AcquisitionLogConfig parse_acquisition_log(ConfigNode& node) {
  AcquisitionLogConfig a;
  constexpr std::int64_t kMiB = 1 << 20;
  a.enabled = node.get_bool("enabled", a.enabled);
  a.directory = node.get_string("directory", a.directory.string());
  if (a.directory.empty()) node.fail("directory", "must not be empty");
  a.flush_interval = std::chrono::milliseconds(node.get_int("flush_interval_ms", 200, 10, 10'000));
  a.fsync_interval =
      std::chrono::milliseconds(node.get_int("fsync_interval_ms", 1000, 10, 600'000));
  if (a.fsync_interval < a.flush_interval) {
    node.fail("fsync_interval_ms", "must not be shorter than flush_interval_ms");
  }
  a.rotate_bytes = static_cast<std::uint64_t>(node.get_int("rotate_mb", 1024, 1, 1 << 20)) *
                   static_cast<std::uint64_t>(kMiB);
  a.rotate_interval = std::chrono::seconds(node.get_int("rotate_interval_s", 3600, 1, 86400 * 7));
  a.queue_bytes = static_cast<std::size_t>(node.get_int("queue_mb", 16, 1, 4096) * kMiB);
  a.low_space_warn_bytes = static_cast<std::uint64_t>(
      node.get_int("low_space_warn_mb", 1024, 0, std::int64_t{1} << 30) * kMiB);
  a.min_free_bytes =
      static_cast<std::uint64_t>(node.get_int("min_free_mb", 64, 0, std::int64_t{1} << 30) * kMiB);
  if (a.low_space_warn_bytes < a.min_free_bytes) {
    node.fail("low_space_warn_mb", "must not be below min_free_mb (the warning comes first)");
  }
  a.decoded = node.get_bool("decoded", a.decoded);
  a.foxglove = node.get_bool("foxglove", a.foxglove);
  a.foxglove_map_interval =
      std::chrono::seconds(node.get_int("foxglove_map_interval_s", 30, 0, 86400));
  node.finish();
  return a;
}

// nlohmann's message ends with what it read last ("last read: '/* ..."): for an unterminated
// comment or string that is the rest of the file, commented-out secrets and all. Keep the
// start of one line of it.
std::string shorten_parse_error(std::string message) {
  constexpr std::string_view kLastRead = "last read: '";
  constexpr std::size_t kExcerpt = 24;
  const auto at = message.find(kLastRead);
  if (at == std::string::npos) return message;
  const std::size_t from = at + kLastRead.size();
  std::string excerpt = message.substr(from);
  if (!excerpt.empty() && excerpt.back() == '\'') excerpt.pop_back();
  // nlohmann writes control characters as <U+000A>: the end of the line quoted, too.
  const auto newline = std::min(excerpt.find_first_of("\n\r"), excerpt.find("<U+"));
  const bool cut = newline != std::string::npos || excerpt.size() > kExcerpt;
  excerpt = excerpt.substr(0, std::min(newline, kExcerpt));
  message.resize(from);
  message += excerpt + (cut ? "...'" : "'");
  return message;
}

DaemonConfig parse_root(ConfigNode& root) {
  DaemonConfig c;
  const std::string level = root.get_string("log_level", "info");
  if (!log::parse_level(level, c.log_level)) {
    root.fail(
        "log_level",
        fmt::format("\"{}\" is not one of trace, debug, info, warn, error, critical, off", level));
  }
  c.state_dir = root.get_string("state_dir", c.state_dir.string());
  if (c.state_dir.empty()) root.fail("state_dir", "must not be empty");
  c.status_interval =
      std::chrono::milliseconds(root.get_int("status_interval_ms", 5000, 100, 3'600'000));
  {
    ConfigNode api = root.child("api");
    c.api = parse_api(api);
  }
  {
    ConfigNode log = root.child("acquisition_log");
    c.acquisition_log = parse_acquisition_log(log);
  }
  std::vector<drivers::DeviceConfig> configured;  // enabled or not
  {
    ConfigNode devices = root.child("devices");
    for (const DeviceRole& role : kRoles) {
      if (!devices.has(role.name)) continue;
      ConfigNode node = devices.child(role.name);
      configured.push_back(
          drivers::parse_device_config(node, std::string(role.name), role.default_driver));
      if (configured.back().enabled) c.devices.push_back(configured.back());
    }
    // One port, one device: two on one path (a symlink to another's tty included) would
    // split its bytes between them.
    std::map<std::string, std::string> ports;  // resolved path -> role
    for (const drivers::DeviceConfig& d : c.devices) {
      if (d.link != drivers::DeviceConfig::Link::serial) continue;
      std::error_code ec;
      const std::filesystem::path resolved = std::filesystem::weakly_canonical(d.serial.path, ec);
      const std::string port = ec ? d.serial.path : resolved.string();
      const auto [it, added] = ports.emplace(port, d.name);
      if (!added) {
        devices.fail(d.name + ".path",
                     fmt::format("{} is devices.{}'s port too{}: two devices cannot share a "
                                 "serial port",
                                 d.serial.path, it->second,
                                 port != d.serial.path ? " (both are " + port + ")" : ""));
      }
    }
    devices.finish();
  }
  {
    ConfigNode nmea = root.child("nmea");
    c.nmea = parse_nmea_output(nmea, configured);
  }
  {
    ConfigNode pose = root.child("pose");
    c.pose = mapping::pose::parse_pose_config(pose);
  }
  {
    ConfigNode map = root.child("map");
    c.map = mapping::parse_map_config(map);
  }
  {
    // The filter: live when localise.live.enabled, offline in `cavemap map --localise` (which
    // reads the section the log recorded, docs/localisation.md).
    ConfigNode localise = root.child("localise");
    c.localise = mapping::localise::parse_localise_config(localise);
    if (c.localise.live.enabled && !c.pose.enabled) {
      root.fail("localise",
                "live.enabled needs pose.enabled: the filter corrects the pose "
                "estimator's pose");
    }
  }
  root.finish();
  return c;
}

}  // namespace

std::span<const DeviceRole> device_roles() {
  return kRoles;
}

nlohmann::json redacted(const nlohmann::json& source) {
  nlohmann::json out = source;
  const auto secret = [](std::string key) {
    for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    for (const char* word : {"token", "password", "secret"}) {
      if (key.find(word) != std::string::npos) return true;
    }
    return false;
  };
  const std::function<void(nlohmann::json&)> walk = [&](nlohmann::json& j) {
    if (j.is_object()) {
      for (auto& [key, value] : j.items()) {
        if (secret(key) && !value.is_object() && !value.is_array()) {
          value = "<redacted>";
        } else {
          walk(value);
        }
      }
    } else if (j.is_array()) {
      for (auto& v : j) walk(v);
    }
  };
  walk(out);
  return out;
}

tl::expected<DaemonConfig, std::string> parse_config(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    // parse_error names the line and column ("parse error at line 3, column 12: ..."); a
    // number too large for a double is an out_of_range error ("number overflow parsing ...").
    return tl::unexpected(fmt::format("not valid JSON: {}", shorten_parse_error(e.what())));
  }
  try {
    ConfigNode root(j, "");
    DaemonConfig c = parse_root(root);
    c.source = std::move(j);
    return c;
  } catch (const ConfigError& e) {
    return tl::unexpected(std::string(e.what()));
  }
}

tl::expected<DaemonConfig, std::string> load_config(const std::filesystem::path& file) {
  const auto fail = [&](const std::string& why) {
    return tl::unexpected(fmt::format("{}: {}", file.string(), why));
  };
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked right after.
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return fail(fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  const bool stated = ::fstat(fd, &st) == 0;
  const auto kind = [&]() -> std::string {
    if (!stated) return fmt::format("cannot stat: {}", std::strerror(errno));
    if (S_ISDIR(st.st_mode)) return "is a directory, not a configuration file";
    if (S_ISFIFO(st.st_mode)) return "is a FIFO (named pipe), not a regular file";
    if (S_ISCHR(st.st_mode)) return "is a character device, not a regular file";
    if (S_ISBLK(st.st_mode)) return "is a block device, not a regular file";
    if (S_ISSOCK(st.st_mode)) return "is a socket, not a regular file";
    if (!S_ISREG(st.st_mode)) return "is not a regular file";
    if (static_cast<std::uint64_t>(st.st_size) > kMaxConfigBytes) {
      return fmt::format("is {} bytes; a configuration file is at most {} bytes",
                         static_cast<std::uint64_t>(st.st_size), kMaxConfigBytes);
    }
    return {};
  }();
  if (!kind.empty()) {
    ::close(fd);
    return fail(kind);
  }
  // Read at most one byte past the limit: a file that grew since fstat is refused too.
  std::string text;
  text.resize(kMaxConfigBytes + 1);
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      return fail("read error: " + why);
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (got > kMaxConfigBytes) {
    return fail(
        fmt::format("is over {} bytes, the most a configuration file may be", kMaxConfigBytes));
  }
  text.resize(got);
  auto c = parse_config(text);
  if (!c) return fail(c.error());
  return c;
}

std::optional<std::string> exposed_secret_warning(const std::filesystem::path& file,
                                                  const DaemonConfig& config) {
  if (config.api.token.empty()) return std::nullopt;
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0 || (st.st_mode & S_IROTH) == 0) return std::nullopt;
  return fmt::format(
      "{} holds api.token and every user of this machine may read it (mode {:04o}): "
      "chmod 0640 {} (owner root, group cavemap)",
      file.string(), st.st_mode & 07777, file.string());
}

}  // namespace cavemap::daemon
