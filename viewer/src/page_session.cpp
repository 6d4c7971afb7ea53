// The viewer page's WebSocket protocol (docs/viewer.md, "The page's protocol").

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <boost/asio/post.hpp>

#include "cavemap/mapping/map_params_json.hpp"
#include "cavemap/viewer/foxglove_messages.hpp"
#include "viewer_state.hpp"

namespace cavemap::viewer {
namespace {

using nlohmann::json;

constexpr int kMaxAuthFailures = 3;
constexpr std::size_t kBricksPerPage = 2048;
constexpr std::size_t kPageBytes = 2 << 20;
// The longest side of a slice the page gets (its panel is 320 pixels wide); larger planes are
// reduced by an integer factor.
constexpr int kMaxSliceSide = 480;

json vec_json(mapping::Vec3 v) {
  return json::array({v.x, v.y, v.z});
}

json pose_json(const PoseSample& p) {
  const mapping::pose::RovState& s = p.state;
  json j = {{"t", static_cast<double>(p.utc_ns) * 1e-9},
            {"x", s.position.x},
            {"y", s.position.y},
            {"z", s.position.z},
            {"heading_deg", s.heading_deg},
            {"pitch_deg", s.pitch_deg},
            {"roll_deg", s.roll_deg},
            {"sigma_m", s.sigma_m()},
            {"sigma_horizontal_m", s.sigma_horizontal_m},
            {"sigma_vertical_m", s.sigma_vertical_m},
            {"heading_source", mapping::pose::to_string(s.heading_source)}};
  if (p.lat_deg && p.lon_deg) {
    j["lat_deg"] = *p.lat_deg;
    j["lon_deg"] = *p.lon_deg;
  }
  return j;
}

}  // namespace

PageSession::PageSession(ViewerServer::State& state, std::weak_ptr<WsPeer> peer, bool authed)
    : state_(state), peer_(std::move(peer)), authed_(authed) {}

bool PageSession::send(const json& message) {
  auto p = peer_.lock();
  if (!p || !p->is_open()) return false;
  return p->send_text(message.dump(-1, ' ', false, json::error_handler_t::replace));
}

void PageSession::error(std::string_view message) {
  ++state_.counters.bad_client_messages;
  send({{"type", "error"}, {"message", message}});
}

void PageSession::on_open() {
  json hello = state_.sources.info;
  hello["type"] = "hello";
  hello["auth_required"] = !authed_;
  hello["update_interval_ms"] = state_.config.update_interval.count();
  hello["beam_width_deg"] = state_.sources.beam_width_deg;
  send(hello);
  if (authed_) welcome();
}

void PageSession::welcome() {
  send({{"type", "welcome"}});
  push_live();
  pump_map();
}

void PageSession::on_text(std::string_view text) {
  const json m = json::parse(text, nullptr, false);
  if (!m.is_object() || !m.contains("type") || !m["type"].is_string()) {
    return error("a message must be a JSON object with a \"type\"");
  }
  const std::string type = m["type"].get<std::string>();
  if (type == "auth") {
    if (authed_) return void(send({{"type", "welcome"}}));
    const std::string token = m.value("token", json("")).is_string() ? m.value("token", "") : "";
    if (token_matches(token, state_.config.token)) {
      authed_ = true;
      return welcome();
    }
    ++state_.counters.auth_failures;
    send({{"type", "auth_failed"}, {"message", "wrong token"}});
    if (++auth_failures_ >= kMaxAuthFailures) {
      if (auto p = peer_.lock()) p->close_when_flushed("too many wrong tokens");
    }
    return;
  }
  if (!authed_) return error("send {\"type\":\"auth\",\"token\":...} first");
  if (type == "slice") {
    const std::string axis_name = m.value("axis", json("")).is_string() ? m.value("axis", "") : "";
    const auto axis = mapping::parse_slice_axis(axis_name);
    if (!axis) return error("slice: \"axis\" must be \"x\", \"y\" or \"z\"");
    const auto pos = m.find("position");
    if (pos == m.end() || !pos->is_number() || !std::isfinite(pos->get<double>()) ||
        std::abs(pos->get<double>()) > 1e9) {
      return error("slice: \"position\" must be a number of metres");
    }
    SliceAsk ask{*axis, pos->get<double>(), 0};
    if (const auto id = m.find("id"); id != m.end() && id->is_number_integer()) {
      ask.id = id->get<std::int64_t>();
    }
    wanted_slice_ = ask;  // replaces one not started yet: only the latest plane matters
    return pump_slice();
  }
  if (type == "ping") return void(send({{"type", "pong"}}));
  error(fmt::format("unknown message type \"{}\"", type));
}

void PageSession::on_binary(std::string_view) {
  error("the page's protocol has no binary messages from the page");
}

void PageSession::on_drained() {
  pump_map();
}

void PageSession::pump_map() {
  if (!authed_) return;
  pump_layer(measured_, state_.sources.map, Layer::measured);
  pump_layer(fill_, state_.sources.fill, Layer::fill);
}

void PageSession::pump_layer(Mirror& m, const ViewerSources::SnapshotFn& source, Layer layer) {
  if (m.busy || !source) return;
  auto peer = peer_.lock();
  if (!peer || !peer->is_open() || peer->queued_bytes() > kMapBacklogBytes) return;
  SnapshotPtr snap = source();
  if (!snap) return;
  const auto now = Clock::now();
  if (m.in_round && snap->lineage() != m.lineage) {
    m.in_round = false;  // a new map while a round was under way: start over
    m.fresh = true;
  }
  if (!m.in_round) {
    if (m.fresh || snap->lineage() != m.lineage) {
      m = Mirror{};
      m.lineage = snap->lineage();
      m.fresh = false;
      m.reset = true;
      m.round_since = 0;
      send({{"type", "map"},
            {"layer", static_cast<int>(layer)},
            {"lineage", mapping::lineage_string(snap->lineage())},
            {"version", snap->version()},
            {"params", mapping::map_params_json(snap->params())}});
    } else if (snap->version() > m.version && now - m.last_round >= state_.config.update_interval) {
      m.round_since = m.version;
      m.reset = false;
    } else {
      return;
    }
    m.in_round = true;
    m.cursor.reset();
    m.round_version = snap->version();
    m.last_round = now;
  }
  BrickPageRequest request;
  request.since = m.round_since;
  request.after = m.cursor;
  request.max_bricks = kBricksPerPage;
  request.max_bytes = kPageBytes;
  request.reset = m.reset;
  request.layer = layer;
  m.busy = true;
  boost::asio::io_context& io = state_.io;
  const bool queued = state_.work.submit([weak = weak_from_this(), snap, request, &io, layer] {
    BrickPage page = encode_brick_page(*snap, request);
    boost::asio::post(io, [weak, layer, page = std::move(page)]() mutable {
      if (auto self = weak.lock()) self->on_page(layer, std::move(page));
    });
  });
  if (!queued) m.busy = false;  // the thread is full: the next tick asks again
}

void PageSession::on_page(Layer layer, BrickPage page) {
  Mirror& m = layer == Layer::measured ? measured_ : fill_;
  m.busy = false;
  m.reset = false;
  if (page.complete) {
    m.in_round = false;
    m.version = m.round_version;
  } else {
    m.cursor = page.last;
  }
  auto peer = peer_.lock();
  if (!peer || !peer->is_open()) return;
  ++state_.counters.map_frames;
  state_.counters.map_frame_bytes += page.bytes.size();
  state_.counters.map_cells_sent += page.cells;
  peer->send_binary(std::make_shared<const std::string>(std::move(page.bytes)));
}

void PageSession::pump_slice() {
  if (slice_busy_ || !wanted_slice_ || !state_.sources.map) return;
  SnapshotPtr snap = state_.sources.map();
  if (!snap) return error("slice: no map yet");
  const SliceAsk ask = *wanted_slice_;
  wanted_slice_.reset();
  slice_busy_ = true;
  boost::asio::io_context& io = state_.io;
  SliceCache& cache = state_.slice_cache;
  const std::atomic<bool>* cancel = state_.work.cancel_flag();
  const bool queued = state_.work.submit([weak = weak_from_this(), snap, ask, &io, &cache, cancel] {
    const std::optional<mapping::KeyBox>& box = cache.get(*snap);
    mapping::SliceRequest req;
    req.axis = ask.axis;
    req.position_m = ask.position_m;
    req.reduce = mapping::SliceReduce::max;
    // Bounded work, as the API's slices: a plane too wide is an error, and stop() cancels.
    req.max_cells = mapping::kMaxServedSliceCells;
    req.cancel = cancel;
    if (box) {
      const auto axes = mapping::plane_axes(ask.axis);
      const auto extent = [&](int a) {
        const auto lo = a == 0 ? box->lo.x : a == 1 ? box->lo.y : box->lo.z;
        const auto hi = a == 0 ? box->hi.x : a == 1 ? box->hi.y : box->hi.z;
        return static_cast<std::int64_t>(hi) - lo + 1;
      };
      const std::int64_t side = std::max(extent(axes[0]), extent(axes[1]));
      req.factor = static_cast<int>(
          std::clamp<std::int64_t>((side + kMaxSliceSide - 1) / kMaxSliceSide, 1, 1024));
    }
    auto slice = mapping::extract_slice(*snap, req, box);
    std::string frame;
    std::string failure;
    if (slice) {
      const auto axes = mapping::plane_axes(slice->axis);
      const json header = {{"axis", mapping::to_string(slice->axis)},
                           {"position", slice->position_m},
                           {"layer", slice->layer},
                           {"plane",
                            {std::string(1, mapping::axis_name(axes[0])),
                             std::string(1, mapping::axis_name(axes[1]))}},
                           {"origin", {slice->origin_u, slice->origin_v}},
                           {"pixel_m", slice->pixel_m},
                           {"factor", slice->factor},
                           {"width", slice->width},
                           {"height", slice->height},
                           {"resolution_m", snap->resolution()},
                           {"version", snap->version()},
                           {"log_odds_step", snap->scale().step},
                           {"id", ask.id}};
      frame = encode_slice_frame(*slice, header);
    } else {
      failure = slice.error();
    }
    boost::asio::post(
        io, [weak, frame = std::move(frame), failure = std::move(failure), id = ask.id]() mutable {
          auto self = weak.lock();
          if (!self) return;
          self->slice_busy_ = false;
          auto peer = self->peer_.lock();
          if (peer && peer->is_open()) {
            if (failure.empty()) {
              ++self->state_.counters.slices;
              peer->send_binary(std::make_shared<const std::string>(std::move(frame)));
            } else {
              self->send({{"type", "slice_error"}, {"message", failure}, {"id", id}});
            }
          }
          self->pump_slice();
        });
  });
  if (!queued) {
    slice_busy_ = false;
    wanted_slice_ = ask;
  }
}

void PageSession::push_live() {
  if (!authed_) return;
  auto peer = peer_.lock();
  if (!peer || !peer->is_open()) return;
  const LiveModel& live = state_.live;
  const bool fresh = live.poses_seen() != pose_cursor_ || live.beams_seen() != beam_cursor_ ||
                     live.fixes_seen() != fix_cursor_ ||
                     live.track_generation() != track_generation_ ||
                     live.track().size() != track_sent_;
  if (!fresh) return;
  if (peer->queued_bytes() > kLiveBacklogBytes) {
    ++state_.counters.live_skipped;
    return;
  }
  json m = {{"type", "live"}};
  if (live.poses_seen() != pose_cursor_ && live.pose()) m["pose"] = pose_json(*live.pose());
  pose_cursor_ = live.poses_seen();
  const auto& track = live.track();
  if (live.track_generation() != track_generation_ || track.size() < track_sent_) {
    track_generation_ = live.track_generation();
    track_sent_ = 0;
    m["track_reset"] = true;
  }
  if (track.size() > track_sent_) {
    json points = json::array();
    for (std::size_t i = track_sent_; i < track.size(); ++i) points.push_back(vec_json(track[i]));
    m["track_append"] = std::move(points);
    track_sent_ = track.size();
  }
  const auto beams = live.beams_since(beam_cursor_);
  beam_cursor_ = live.beams_seen();
  if (!beams.empty()) {
    json list = json::array();
    for (std::size_t i = 0; i < beams.size(); ++i) {
      const BeamSample& b = *beams[i];
      json j = {{"o", vec_json(b.origin)},
                {"d", vec_json(b.direction)},
                {"n", vec_json(b.plane_normal)},
                {"r", b.range_m}};
      if (i + 1 == beams.size()) j["profile"] = b.profile;  // the echo of the newest only
      list.push_back(std::move(j));
    }
    m["beams"] = std::move(list);
  }
  if (live.fixes_seen() != fix_cursor_ && live.fix()) {
    const GpsSample& f = *live.fix();
    m["fix"] = {{"t", static_cast<double>(f.utc_ns) * 1e-9},
                {"lat_deg", f.lat_deg},
                {"lon_deg", f.lon_deg},
                {"alt_m", f.alt_m},
                {"quality", f.quality},
                {"hdop", f.hdop ? json(*f.hdop) : json(nullptr)}};
  }
  fix_cursor_ = live.fixes_seen();
  ++state_.counters.live_messages;
  send(m);
}

void PageSession::push_status(const std::shared_ptr<const std::string>& text) {
  if (!authed_) return;
  auto peer = peer_.lock();
  if (!peer || !peer->is_open()) return;
  if (peer->queued_bytes() > kLiveBacklogBytes) {
    ++state_.counters.live_skipped;
    return;
  }
  peer->send_text(*text);
}

}  // namespace cavemap::viewer
