#pragma once
// cavemapd.json, parsed into typed structs and validated (docs/config.md lists every key;
// systemd/cavemapd.sample.json shows every key with its default).
//
// The file is JSON; // and /* */ comments are allowed so the sample can explain itself.
// Any unknown key, wrong type or out-of-range value is an error naming the key path.

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <spdlog/common.h>
#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include "cavemap/daemon/acquisition_log_config.hpp"
#include "cavemap/daemon/nmea_output_config.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/pose/pose_config.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/viewer/http_config.hpp"

namespace cavemap::daemon {

struct ApiConfig {
  std::string bind = "127.0.0.1";
  unsigned port = 4730;
  std::string token;  // required (non-empty) when bind is not a loopback address
  // Enough for a laptop's tools and a browser viewer in several tabs (each holds a watch and
  // a request connection); at the limit the longest-idle client without a watch makes room.
  std::size_t max_clients = 64;
  std::size_t max_line_bytes = 64 * 1024;         // a longer request is refused
  std::size_t max_queue_bytes = 8 * 1024 * 1024;  // a client this far behind is dropped
  std::chrono::seconds idle_timeout{300};         // clients with no request and no watch
  viewer::HttpConfig http;                        // the live viewer (docs/viewer.md)
};

struct DaemonConfig {
  spdlog::level::level_enum log_level = spdlog::level::info;
  std::filesystem::path state_dir = "/var/lib/cavemap";
  ApiConfig api;
  std::vector<drivers::DeviceConfig> devices;       // in the order sonar, rov, tether, gps
  mapping::MapConfig map;                           // the map worker (docs/config.md, "map")
  std::chrono::milliseconds status_interval{5000};  // STATUS= to systemd, status log line
  mapping::pose::PoseConfig pose;                   // the pose estimator (docs/pose.md)
  mapping::localise::LocaliseConfig localise;  // the localisation filter (docs/localisation.md)
  AcquisitionLogConfig acquisition_log;
  NmeaOutputConfig nmea;  // the ROV's position for chart plotters (docs/georeferencing.md)
  nlohmann::json source;  // the file as parsed, for the acquisition log's "config at start"
};

// The device roles and their default drivers; devices.<role> is the only accepted key.
struct DeviceRole {
  std::string_view name;
  std::string_view default_driver;
};
[[nodiscard]] std::span<const DeviceRole> device_roles();

// Every key with its default, from the sections' key tables (protocol/common/config_keys.hpp).
// As a file has them: each device with its role's default driver on a serial link, under
// "devices.<role>." (systemd/cavemapd.sample.json shows these).
[[nodiscard]] protocol::KeyDefaults default_file_keys();
// As docs/config.md lists them: the devices' keys of every link under "devices.<role>.", each
// driver's own keys under "drivers.<name>.".
[[nodiscard]] protocol::KeyDefaults documented_keys();

// The configuration as it may be written down (the acquisition log's `config` event): every
// secret (api.token, and any "token", "password" or "secret" key at any depth) replaced by
// "<redacted>".
[[nodiscard]] nlohmann::json redacted(const nlohmann::json& source);

// The largest configuration file read: the sample is 8 kB; anything near this is not one.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;

// Errors are one line naming the key: "devices.sonar.baud: 115201 is not a supported baud rate".
// A file must be a regular file of at most kMaxConfigBytes; what is not (a directory, a FIFO,
// /dev/zero) is refused before anything is read, saying what it is. A JSON syntax error quotes
// at most a few characters of the text (it could be a commented-out secret).
[[nodiscard]] tl::expected<DaemonConfig, std::string> parse_config(std::string_view text);
[[nodiscard]] tl::expected<DaemonConfig, std::string> load_config(
    const std::filesystem::path& file);

// A warning when `file` holds a secret (api.token) and every user of the machine may read it.
[[nodiscard]] std::optional<std::string> exposed_secret_warning(const std::filesystem::path& file,
                                                                const DaemonConfig& config);

}  // namespace cavemap::daemon
