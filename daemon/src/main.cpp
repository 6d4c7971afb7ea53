// cavemapd: the acquisition and mapping daemon. Parses the command line and the config file,
// sets up logging, and hands over to App. Exit codes: 0 clean stop, 2 bad command line or
// configuration (the message names the key), 1 anything else.

#include <cstdio>
#include <iostream>
#include <optional>

#include <CLI/CLI.hpp>

#include "cavemap/daemon/app.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/protocol/common/log.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace cavemap;
  CLI::App cli{"cavemapd: records every byte from the ROV's devices and maps the cave live"};
  std::string config_file = "/etc/cavemap/cavemapd.json";
  std::string check_file;
  std::string state_dir;
  std::string log_level;
  std::optional<unsigned> api_port;
  std::string api_bind;
  std::optional<unsigned> http_port;
  cli.add_option("-c,--config", config_file, "configuration file")->capture_default_str();
  cli.add_option("--check-config", check_file, "validate FILE, print the result and exit");
  cli.add_option("--state-dir", state_dir, "override state_dir (logs, map snapshots)");
  cli.add_option("--log-level", log_level, "override log_level (trace..critical)");
  cli.add_option("--api-port", api_port, "override api.port")->check(CLI::Range(0, 65535));
  cli.add_option("--api-bind", api_bind, "override api.bind");
  cli.add_option("--http-port", http_port, "override api.http.port (the viewer; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  cli.set_version_flag("--version", CAVEMAP_VERSION);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }

  log::configure(spdlog::level::info, log::style_from_environment());

  if (!check_file.empty()) {
    auto config = daemon::load_config(check_file);
    if (!config) {
      std::fprintf(stderr, "cavemapd: %s\n", config.error().c_str());
      return 2;
    }
    std::printf("%s: configuration is valid (%zu devices enabled)\n", check_file.c_str(),
                config->devices.size());
    return 0;
  }

  auto config = daemon::load_config(config_file);
  if (!config) {
    std::fprintf(stderr, "cavemapd: %s\n", config.error().c_str());
    return 2;
  }
  if (!state_dir.empty()) config->state_dir = state_dir;
  if (api_port) config->api.port = *api_port;
  if (!api_bind.empty()) config->api.bind = api_bind;
  if (http_port) config->api.http.port = *http_port;
  if (!log_level.empty() && !log::parse_level(log_level, config->log_level)) {
    std::fprintf(stderr, "cavemapd: --log-level: \"%s\" is not a log level\n", log_level.c_str());
    return 2;
  }
  log::configure(config->log_level, log::style_from_environment());

  try {
    daemon::App app(std::move(*config));
    return app.run();
  } catch (const std::exception& e) {
    log::get("core")->critical("fatal: {}", e.what());
    return 1;
  }
}
