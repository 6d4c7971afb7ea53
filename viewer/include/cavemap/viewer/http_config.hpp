#pragma once
// The live viewer's HTTP and WebSocket server (docs/viewer.md): the `api.http` section of
// cavemapd's configuration, and the options of `cavemap view`.

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>

namespace cavemap::viewer {

struct HttpConfig {
  bool enabled = true;
  std::string bind = "127.0.0.1";
  unsigned port = 4731;
  // Asked of every WebSocket (the page's data, Foxglove clients); required (here or as the JSON
  // API's api.token, which it defaults to) when bind is not a loopback address.
  std::string token;
  std::size_t max_connections = 32;                // HTTP and WebSocket together
  std::size_t max_queue_bytes = 32 * 1024 * 1024;  // a WebSocket this far behind is dropped
  std::chrono::milliseconds update_interval{500};  // map changes to a page at most this often
  std::chrono::seconds write_timeout{20};          // a write not finished by then drops the peer
  std::chrono::seconds idle_timeout{30};           // an HTTP connection with no request
  // The page's files (index.html, viewer.js, viewer.css). Empty: share/cavemap/web beside the
  // binary's directory (the build tree and the install prefix have the same layout).
  std::filesystem::path web_root;
  // Debian's libjs-three (three.min.js and examples/js/controls/OrbitControls.js).
  std::filesystem::path three_dir = "/usr/share/javascript/three";
};

}  // namespace cavemap::viewer
