// What a browser or a Foxglove client may send the viewer: any text or binary message, on the
// page's protocol and on Foxglove's, and any request target. Each must be answered (an error, a
// status) or acted on, never crash; a session keeps working after any of them.
//
// The first byte picks the target: 0 page text, 1 page binary, 2 Foxglove text, 3 Foxglove
// binary, anything else a request target (the file table and the token parameter).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>

#include "cavemap/viewer/web_files.hpp"
#include "viewer_state.hpp"

namespace {

using namespace cavemap;

class FakePeer final : public viewer::WsPeer {
 public:
  [[nodiscard]] std::uint64_t id() const override { return 1; }
  [[nodiscard]] const std::string& remote() const override { return remote_; }
  bool send_text(std::string text) override {
    sent_ += text.size();
    return open_;
  }
  bool send_binary(std::shared_ptr<const std::string> bytes) override {
    sent_ += bytes->size();
    return open_;
  }
  [[nodiscard]] std::size_t queued_bytes() const override { return 0; }
  [[nodiscard]] bool is_open() const override { return open_; }
  void close(std::string_view) override { open_ = false; }
  void close_when_flushed(std::string_view) override { open_ = false; }
  std::size_t sent_ = 0;

 private:
  std::string remote_ = "fuzz";
  bool open_ = true;
};

struct World {
  boost::asio::io_context io;
  viewer::LiveModel live;
  std::shared_ptr<const mapping::MapSnapshot> map;
  std::unique_ptr<viewer::ViewerServer::State> state;
  World() {
    mapping::OctreeMap m;
    for (int i = 0; i < 64; ++i) m.set(mapping::CellKey{i, i % 7, 0}, 200);
    map = std::make_shared<const mapping::MapSnapshot>(m.snapshot());
    viewer::ViewerSources sources;
    sources.map = [this] { return map; };
    viewer::HttpConfig http;
    http.token = "secret";
    // The work thread is not started: map work is refused and asked for again, as when full.
    state = std::make_unique<viewer::ViewerServer::State>(io, http, std::move(sources), live);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static World world;
  if (size == 0) return 0;
  const std::string_view message(reinterpret_cast<const char*>(data) + 1, size - 1);
  auto peer = std::make_shared<FakePeer>();
  switch (data[0]) {
    case 0:
    case 1: {
      for (const bool authed : {false, true}) {
        auto page = std::make_shared<viewer::PageSession>(*world.state, peer, authed);
        page->on_open();
        if (data[0] == 0) {
          page->on_text(message);
        } else {
          page->on_binary(message);
        }
        page->push_live();
        page->pump_map();
        page->on_text(R"({"type":"ping"})");
      }
      break;
    }
    case 2:
    case 3: {
      auto fox = std::make_shared<viewer::FoxgloveSession>(*world.state, peer, "foxglove.sdk.v1");
      fox->on_open();
      if (data[0] == 2) {
        fox->on_text(message);
      } else {
        fox->on_binary(message);
      }
      fox->push_live();
      fox->pump_map();
      fox->on_text(R"({"op":"unsubscribe","subscriptionIds":[0,1,2]})");
      break;
    }
    default: {
      const viewer::WebFiles files;
      if (files.find(message) != nullptr) __builtin_trap();  // an empty table serves nothing
      (void)viewer::query_parameter(message, "token");
      (void)viewer::target_path(message);
      (void)viewer::token_matches(viewer::query_parameter(message, "token"), "secret");
      break;
    }
  }
  world.io.poll();
  world.io.restart();
  return 0;
}
