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

#include "cavemap/drivers/driver_registry.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_levels.hpp"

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

using protocol::key;
using protocol::kMiB;

const protocol::ConfigKeys<viewer::HttpConfig>& http_keys() {
  using H = viewer::HttpConfig;
  static const protocol::ConfigKeys<H> keys = {
      key("enabled", &H::enabled),
      key("bind", &H::bind),
      key("port", &H::port, 0, 65535),
      key("token", &H::token).described_as("`api.token`"),
      key("max_connections", &H::max_connections, 1, 1024),
      key("max_queue_mb", &H::max_queue_bytes, 1, 1024, kMiB),
      key("update_interval_ms", &H::update_interval, 50, 60'000),
      key("write_timeout_s", &H::write_timeout, 1, 3600),
      key("idle_timeout_s", &H::idle_timeout, 1, 3600),
      key("web_root", &H::web_root),
      key("three_dir", &H::three_dir),
  };
  return keys;
}

const protocol::ConfigKeys<ApiConfig>& api_keys() {
  static const protocol::ConfigKeys<ApiConfig> keys = {
      key("bind", &ApiConfig::bind),
      key("port", &ApiConfig::port, 0, 65535),
      key("token", &ApiConfig::token),
      key("max_clients", &ApiConfig::max_clients, 1, 1024),
      key("max_line_bytes", &ApiConfig::max_line_bytes, 256, 16 << 20),
      key("max_queue_bytes", &ApiConfig::max_queue_bytes, 4096, 1 << 30),
      key("idle_timeout_s", &ApiConfig::idle_timeout, 1, 86400 * 7),
  };
  return keys;
}

const protocol::ConfigKeys<AcquisitionLogConfig>& acquisition_log_keys() {
  using A = AcquisitionLogConfig;
  constexpr std::int64_t kMaxMiB = std::int64_t{1} << 30;
  static const protocol::ConfigKeys<A> keys = {
      key("enabled", &A::enabled),
      key("directory", &A::directory),
      key("flush_interval_ms", &A::flush_interval, 10, 10'000),
      key("fsync_interval_ms", &A::fsync_interval, 10, 600'000),
      key("rotate_mb", &A::rotate_bytes, 1, 1 << 20, kMiB),
      key("rotate_interval_s", &A::rotate_interval, 1, 86400 * 7),
      key("queue_mb", &A::queue_bytes, 1, 4096, kMiB),
      key("low_space_warn_mb", &A::low_space_warn_bytes, std::int64_t{0}, kMaxMiB, kMiB),
      key("min_free_mb", &A::min_free_bytes, std::int64_t{0}, kMaxMiB, kMiB),
      key("decoded", &A::decoded),
      key("foxglove", &A::foxglove),
      key("foxglove_map_interval_s", &A::foxglove_map_interval, 0, 86400),
  };
  return keys;
}

// The top level's own keys; the sections are read by their parsers.
const protocol::ConfigKeys<DaemonConfig>& root_keys() {
  static const protocol::ConfigKeys<DaemonConfig> keys = {
      key("log_level", &DaemonConfig::log_level, log::kLevelNames),
      key("state_dir", &DaemonConfig::state_dir),
      key("status_interval_ms", &DaemonConfig::status_interval, 100, 3'600'000),
  };
  return keys;
}

void check_bind(ConfigNode& node, const std::string& bind, boost::asio::ip::address& address) {
  boost::system::error_code ec;
  address = boost::asio::ip::make_address(bind, ec);
  if (ec) node.fail("bind", fmt::format("\"{}\" is not an IP address", bind));
}

viewer::HttpConfig parse_http(ConfigNode& node, const std::string& api_token) {
  viewer::HttpConfig h;
  h.token = api_token;  // the JSON API's token unless set here
  read_keys(node, http_keys(), h);
  boost::asio::ip::address address;
  check_bind(node, h.bind, address);
  if (h.enabled && !address.is_loopback() && h.token.empty()) {
    node.fail("token", fmt::format("required (here or as api.token) when api.http.bind ({}) is "
                                   "not a loopback address",
                                   h.bind));
  }
  node.finish();
  return h;
}

ApiConfig parse_api(ConfigNode& node) {
  ApiConfig a;
  read_keys(node, api_keys(), a);
  boost::asio::ip::address address;
  check_bind(node, a.bind, address);
  if (!address.is_loopback() && a.token.empty()) {
    node.fail("token",
              fmt::format("required when api.bind ({}) is not a loopback address", a.bind));
  }
  {
    ConfigNode http = node.child("http");
    a.http = parse_http(http, a.token);
  }
  node.finish();
  return a;
}

AcquisitionLogConfig parse_acquisition_log(ConfigNode& node) {
  AcquisitionLogConfig a;
  read_keys(node, acquisition_log_keys(), a);
  if (a.directory.empty()) node.fail("directory", "must not be empty");
  if (a.fsync_interval < a.flush_interval) {
    node.fail("fsync_interval_ms", "must not be shorter than flush_interval_ms");
  }
  if (a.low_space_warn_bytes < a.min_free_bytes) {
    node.fail("low_space_warn_mb", "must not be below min_free_mb (the warning comes first)");
  }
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
  read_keys(root, root_keys(), c);
  if (c.state_dir.empty()) root.fail("state_dir", "must not be empty");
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
    if (c.localise.live.enabled &&
        c.localise.method == mapping::localise::LocaliseMethod::scan_graph) {
      root.fail("localise",
                "method scan_graph solves a whole dive at once: offline only (cavemap map "
                "--localise), not with live.enabled");
    }
  }
  root.finish();
  return c;
}

}  // namespace

std::span<const DeviceRole> device_roles() {
  return kRoles;
}

namespace {

// The sections every listing has; the devices differ.
protocol::KeyDefaults section_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", root_keys());
  add_defaults(out, "api.", api_keys());
  add_defaults(out, "api.http.", http_keys());
  add_defaults(out, "acquisition_log.", acquisition_log_keys());
  add_defaults(out, "nmea.", nmea_output_defaults());
  add_defaults(out, "pose.", mapping::pose::pose_defaults());
  add_defaults(out, "map.", mapping::map_defaults());
  add_defaults(out, "localise.", mapping::localise::localise_defaults());
  return out;
}

}  // namespace

protocol::KeyDefaults default_file_keys() {
  protocol::KeyDefaults out = section_defaults();
  for (const DeviceRole& role : kRoles) {
    const std::string prefix = fmt::format("devices.{}.", role.name);
    const drivers::DeviceConfig d =
        drivers::default_device_config(std::string(role.name), role.default_driver);
    add_defaults(out, prefix, drivers::device_defaults(d));
    add_defaults(out, prefix, drivers::find_driver(role.default_driver)->keys());
  }
  return out;
}

protocol::KeyDefaults documented_keys() {
  protocol::KeyDefaults out = section_defaults();
  add_defaults(out, "devices.<role>.", drivers::device_documented_keys());
  for (const drivers::DriverEntry& e : drivers::driver_entries()) {
    add_defaults(out, fmt::format("drivers.{}.", e.name), e.keys());
  }
  return out;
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
