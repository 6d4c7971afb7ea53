#include "cavemap/daemon/config.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <boost/asio/ip/address.hpp>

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
  a.max_clients = static_cast<std::size_t>(node.get_int("max_clients", 16, 1, 1024));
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
  root.finish();
  return c;
}

}  // namespace

std::span<const DeviceRole> device_roles() {
  return kRoles;
}

tl::expected<DaemonConfig, std::string> parse_config(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::exception& e) {
    // parse_error names the line and column ("parse error at line 3, column 12: ..."); a
    // number too large for a double is an out_of_range error ("number overflow parsing ...").
    return tl::unexpected(fmt::format("not valid JSON: {}", e.what()));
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
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return tl::unexpected(fmt::format("{}: cannot open: {}", file.string(), std::strerror(errno)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return tl::unexpected(fmt::format("{}: read error", file.string()));
  auto c = parse_config(text.str());
  if (!c) return tl::unexpected(fmt::format("{}: {}", file.string(), c.error()));
  return c;
}

}  // namespace cavemap::daemon
