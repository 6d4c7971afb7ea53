// cavemap view MAP.cvm: the live viewer's page (docs/viewer.md) for a map made offline
// (`cavemap map`, `cavemap fill`, a daemon's snapshot), served until Ctrl-C.

#include <csignal>
#include <cstdio>
#include <memory>

#include <fmt/format.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/signal_set.hpp>

#include "cavemap/mapping/map_file.hpp"
#include "cavemap/viewer/viewer_server.hpp"
#include "subcommands.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

namespace cavemap::tools {
namespace {

struct ViewOptions {
  std::string map;
  std::string fill;
  viewer::HttpConfig http;
};

std::shared_ptr<const mapping::MapSnapshot> load(const std::string& path) {
  auto map = mapping::load_map<mapping::kDefaultBrickLog2>(path);
  if (!map) throw CommandError(map.error());
  return std::make_shared<const mapping::MapSnapshot>(map->snapshot());
}

int run_view(const ViewOptions& o) {
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(o.http.bind, ec);
  if (ec) throw CommandError(fmt::format("--bind: \"{}\" is not an IP address", o.http.bind));
  if (!address.is_loopback() && o.http.token.empty()) {
    throw CommandError(
        fmt::format("--token is required when --bind ({}) is not a loopback address", o.http.bind));
  }
  const auto map = load(o.map);
  std::shared_ptr<const mapping::MapSnapshot> fill;
  if (!o.fill.empty()) fill = load(o.fill);
  const mapping::MapStats stats = map->stats(/*count_cells=*/true);

  viewer::ViewerSources sources;
  sources.map = [map] { return map; };
  if (fill) sources.fill = [fill] { return fill; };
  const nlohmann::json status = {{"class", "STATUS"},
                                 {"mode", "file"},
                                 {"file", o.map},
                                 {"devices", nlohmann::json::array()},
                                 {"map",
                                  {{"state", "file"},
                                   {"version", map->version()},
                                   {"bricks", stats.bricks},
                                   {"known_cells", stats.known_cells},
                                   {"memory_bytes", stats.bytes}}}};
  sources.status = [status] { return status; };
  sources.info = {{"release", CAVEMAP_VERSION}, {"mode", "file"}, {"source", o.map}};
  const viewer::LiveModel live;  // a map file has no ROV

  boost::asio::io_context io;
  viewer::ViewerServer server(io, o.http, std::move(sources), live);
  server.start();
  if (server.port() == 0) {
    throw CommandError(
        fmt::format("cannot listen on {}:{} (see the message above)", o.http.bind, o.http.port));
  }
  std::printf("cavemap view: %s (version %llu, %llu bricks, %.2f M known cells)%s\n", o.map.c_str(),
              static_cast<unsigned long long>(map->version()),
              static_cast<unsigned long long>(stats.bricks),
              static_cast<double>(stats.known_cells) / 1e6,
              fill ? fmt::format(" with the fill layer {}", o.fill).c_str() : "");
  std::printf("open http://%s:%u/ in a browser%s; Ctrl-C stops\n",
              address.is_unspecified() ? "127.0.0.1" : o.http.bind.c_str(), server.port(),
              o.http.token.empty() ? "" : " (it asks for the token)");
  std::fflush(stdout);
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code e, int) {
    if (e) return;
    server.stop();
    io.stop();
  });
  io.run();
  return 0;
}

}  // namespace

void add_view(CLI::App& app, Action& action) {
  auto o = std::make_shared<ViewOptions>();
  auto* cmd = app.add_subcommand(
      "view", "serve the 3-D viewer's page for a map file (open the address it prints)");
  cmd->add_option("map", o->map, "the map file (.cvm)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--fill", o->fill, "a fill layer to show beside it (cavemap fill's output)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--bind", o->http.bind, "address to listen on")->capture_default_str();
  cmd->add_option("--port", o->http.port, "port (0: any free one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--token", o->http.token, "ask every connection for this token");
  cmd->add_option("--web-root", o->http.web_root,
                  "the page's files (default: share/cavemap/web beside the binary)");
  cmd->add_option("--three-dir", o->http.three_dir, "Debian's libjs-three")->capture_default_str();
  cmd->callback([&action, o] { action = [o] { return run_view(*o); }; });
}

}  // namespace cavemap::tools
