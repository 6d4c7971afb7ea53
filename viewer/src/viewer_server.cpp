#include "cavemap/viewer/viewer_server.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "cavemap/protocol/common/log.hpp"
#include "viewer_state.hpp"

namespace cavemap::viewer {
namespace {

constexpr auto kTick = std::chrono::milliseconds(100);  // live updates: 10 Hz at most
constexpr auto kStatusInterval = std::chrono::seconds(1);
constexpr std::string_view kPageProtocol = "cavemap.viewer.v1";
// Foxglove's subprotocols: the newer SDK's first, then the original one Lichtblick asks for.
constexpr std::array<std::string_view, 2> kFoxgloveProtocols = {"foxglove.sdk.v1",
                                                                "foxglove.websocket.v1"};

template <class T>
std::vector<std::shared_ptr<T>> live_ones(std::vector<std::weak_ptr<T>>& list) {
  std::vector<std::shared_ptr<T>> out;
  std::erase_if(list, [&](const std::weak_ptr<T>& w) {
    auto s = w.lock();
    if (!s) return true;
    out.push_back(std::move(s));
    return false;
  });
  return out;
}

}  // namespace

bool token_matches(std::string_view given, std::string_view expected) {
  if (given.size() != expected.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < given.size(); ++i) {
    diff = static_cast<unsigned char>(diff | (given[i] ^ expected[i]));
  }
  return diff == 0;
}

const std::optional<mapping::KeyBox>& SliceCache::get(const mapping::MapSnapshot& snap) {
  if (!valid || lineage != snap.lineage() || version != snap.version()) {
    box = mapping::known_cell_box(snap);
    lineage = snap.lineage();
    version = snap.version();
    valid = true;
  }
  return box;
}

ViewerServer::State::State(boost::asio::io_context& io_, HttpConfig config_, ViewerSources sources_,
                           const LiveModel& live_)
    : io(io_),
      config(std::move(config_)),
      sources(std::move(sources_)),
      live(live_),
      log(log::get("viewer")),
      timer(io_) {}

UpgradeDecision ViewerServer::State::decide(const UpgradeRequest& request) {
  UpgradeDecision d;
  std::string_view chosen;
  for (const std::string& offered : request.subprotocols) {
    for (const std::string_view p : kFoxgloveProtocols) {
      if (chosen.empty() && offered == p) chosen = p;
    }
  }
  if (!chosen.empty()) {
    // A Foxglove client cannot answer a prompt: the token comes in the URL it connects to.
    if (!config.token.empty() &&
        !token_matches(query_parameter(request.target, "token"), config.token)) {
      ++counters.auth_failures;
      d.refuse_status = 401;
      d.refuse_reason = "this cavemapd needs its token: connect to ws://HOST:PORT/?token=TOKEN";
      return d;
    }
    d.subprotocol = std::string(chosen);
    d.make_handler = [this, p = d.subprotocol](std::weak_ptr<WsPeer> peer) {
      auto s = std::make_shared<FoxgloveSession>(*this, std::move(peer), p);
      foxglove.push_back(s);
      ++counters.foxglove_opened;
      return s;
    };
    return d;
  }
  if (target_path(request.target) != "/ws") {
    d.refuse_status = 404;
    d.refuse_reason =
        "WebSockets: /ws for the viewer page, or any path with the foxglove.websocket.v1 "
        "subprotocol";
    return d;
  }
  for (const std::string& offered : request.subprotocols) {
    if (offered == kPageProtocol) d.subprotocol = std::string(kPageProtocol);
  }
  d.make_handler = [this](std::weak_ptr<WsPeer> peer) {
    auto s = std::make_shared<PageSession>(*this, std::move(peer), config.token.empty());
    pages.push_back(s);
    ++counters.pages_opened;
    return s;
  };
  return d;
}

void ViewerServer::State::arm_tick() {
  timer.expires_after(kTick);
  timer.async_wait([this](boost::system::error_code ec) {
    if (ec || !running) return;
    tick();
    arm_tick();
  });
}

void ViewerServer::State::tick() {
  const auto now = Clock::now();
  auto page_list = live_ones(pages);
  auto fox_list = live_ones(foxglove);
  std::shared_ptr<const std::string> status_text;
  if (now - last_status >= kStatusInterval && !page_list.empty()) {
    last_status = now;
    nlohmann::json st = sources.status ? sources.status() : nlohmann::json::object();
    const nlohmann::json message = {{"type", "status"}, {"status", std::move(st)}};
    status_text = std::make_shared<const std::string>(
        message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  for (auto& p : page_list) {
    p->push_live();
    if (status_text) p->push_status(status_text);
    p->pump_map();
  }
  for (auto& f : fox_list) {
    f->push_live();
    f->pump_map();
  }
}

ViewerServer::ViewerServer(boost::asio::io_context& io, HttpConfig config, ViewerSources sources,
                           const LiveModel& live)
    : state_(std::make_unique<State>(io, std::move(config), std::move(sources), live)) {}

ViewerServer::~ViewerServer() {
  stop();
}

void ViewerServer::start() {
  State& s = *state_;
  if (s.running) return;
  s.running = true;
  std::filesystem::path root = s.config.web_root;
  if (root.empty()) root = WebFiles::default_web_root();
  s.http = std::make_unique<HttpServer>(s.io, s.config, WebFiles(root, s.config.three_dir),
                                        [&s](const UpgradeRequest& r) { return s.decide(r); });
  s.work.start();
  s.http->start();
  s.arm_tick();
}

void ViewerServer::stop() {
  State& s = *state_;
  if (!s.running) return;
  s.running = false;
  s.timer.cancel();
  s.work.stop();
  if (s.http) s.http->stop();
}

std::uint16_t ViewerServer::port() const {
  return state_->http ? state_->http->bound_port() : 0;
}

std::size_t ViewerServer::connections() const {
  return state_->http ? state_->http->connections() : 0;
}

nlohmann::json ViewerServer::status() const {
  const State& s = *state_;
  std::size_t pages = 0, fox = 0;
  for (const auto& p : s.pages) pages += p.expired() ? 0u : 1u;
  for (const auto& f : s.foxglove) fox += f.expired() ? 0u : 1u;
  const ViewerCounters& c = s.counters;
  nlohmann::json j = {{"port", port()},
                      {"pages", pages},
                      {"foxglove_clients", fox},
                      {"pages_opened", c.pages_opened},
                      {"foxglove_opened", c.foxglove_opened},
                      {"map_frames", c.map_frames},
                      {"map_frame_bytes", c.map_frame_bytes},
                      {"map_cells_sent", c.map_cells_sent},
                      {"slices", c.slices},
                      {"live_messages", c.live_messages},
                      {"live_skipped", c.live_skipped},
                      {"foxglove_messages", c.foxglove_messages},
                      {"foxglove_bytes", c.foxglove_bytes},
                      {"bad_client_messages", c.bad_client_messages},
                      {"auth_failures", c.auth_failures},
                      {"map_jobs", s.work.jobs_done()},
                      {"map_job_seconds", s.work.busy_seconds()}};
  if (s.http) {
    const HttpCounters& h = s.http->counters();
    j["connections"] = s.http->connections();
    j["http_requests"] = h.requests;
    j["http_refused"] = h.refused;
    j["http_bad_requests"] = h.bad_requests;
    j["websockets"] = h.websockets;
    j["dropped_slow"] = h.dropped_slow;
    j["bytes_sent"] = h.bytes_sent;
  }
  return j;
}

}  // namespace cavemap::viewer
