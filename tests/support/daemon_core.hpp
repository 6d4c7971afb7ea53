#pragma once
// An in-process daemon core for tests and benchmarks of the daemon's components: the event loop
// on its own thread (one thread owns the API, as in cavemapd), the API server, the watch hub and
// the AppContext that components are built from. Header-only: only targets that link
// cavemap::daemon include it.
//
//   core.config.... = ...;          // first: the server and components read it
//   core.make_context();            // api, watch, context
//   ... build and start components on core.context ...
//   core.run_loop();                // api->start(), then the loop thread
//   core.on_loop([&] { ...; return 0; });
//   core.stop_loop();               // after the components have stopped

#include <future>
#include <memory>
#include <string_view>
#include <thread>
#include <utility>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/component.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"

namespace cavemap::test {

struct DaemonCore {
  boost::asio::io_context io;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> guard =
      boost::asio::make_work_guard(io);
  daemon::DaemonConfig config;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  std::unique_ptr<daemon::ApiServer> api;
  std::unique_ptr<daemon::WatchHub> watch;
  std::unique_ptr<daemon::AppContext> context;
  std::thread loop;

  void make_context() {
    api = std::make_unique<daemon::ApiServer>(io, config.api, nlohmann::json{{"class", "VERSION"}});
    watch = std::make_unique<daemon::WatchHub>(*api);
    context = std::make_unique<daemon::AppContext>(daemon::AppContext{
        io, config, bus, raw_sink, *api, *watch, [](std::string_view) {}, nullptr});
  }
  void run_loop() {
    api->start();
    loop = std::thread([this] { io.run(); });
  }
  // Runs fn on the loop thread and waits for its result.
  template <class F>
  auto on_loop(F fn) {
    std::packaged_task<decltype(fn())()> task(std::move(fn));
    auto result = task.get_future();
    boost::asio::post(io, [&task] { task(); });
    return result.get();
  }
  unsigned port() {
    return on_loop([this] { return unsigned{api->bound_port()}; });
  }
  void stop_loop() {
    guard.reset();
    io.stop();
    loop.join();
  }
};

}  // namespace cavemap::test
