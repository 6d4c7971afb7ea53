// A Foxglove WebSocket protocol server session (foxglove.websocket.v1, and foxglove.sdk.v1 which
// newer clients ask for: the same messages), for Lichtblick and Foxglove (docs/viewer.md).
// Channels: foxglove::topics(), JSON encoding. No client publishing, parameters or services.

#include <algorithm>
#include <bit>
#include <cstring>

#include <fmt/format.h>
#include <boost/asio/post.hpp>

#include "cavemap/viewer/foxglove_messages.hpp"
#include "viewer_state.hpp"

namespace cavemap::viewer {
namespace {

using nlohmann::json;

constexpr auto kMinMapInterval = std::chrono::seconds(2);
constexpr auto kTrackInterval = std::chrono::seconds(1);
constexpr std::size_t kSceneBeams = 16;
constexpr std::size_t kMaxCloudPoints = 1'000'000;
// One standard deviation of a GPS position per unit of HDOP (a typical user range error).
constexpr double kGpsSigmaPerHdop = 3.0;
constexpr std::uint8_t kOpMessageData = 0x01;

std::size_t channel_index(const foxglove::Topic& t) {
  const auto all = foxglove::topics();
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].topic == t.topic) return i;
  }
  return all.size();
}

std::int64_t utc_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

FoxgloveSession::FoxgloveSession(ViewerServer::State& state, std::weak_ptr<WsPeer> peer,
                                 std::string protocol)
    : state_(state), peer_(std::move(peer)), protocol_(std::move(protocol)) {}

void FoxgloveSession::status(int level, std::string_view message) {
  if (level >= 2) ++state_.counters.bad_client_messages;
  if (auto p = peer_.lock(); p && p->is_open()) {
    p->send_text(json{{"op", "status"}, {"level", level}, {"message", message}}.dump(
        -1, ' ', false, json::error_handler_t::replace));
  }
}

void FoxgloveSession::on_open() {
  auto p = peer_.lock();
  if (!p) return;
  json info = {{"op", "serverInfo"},
               {"name", fmt::format("cavemap {}", state_.sources.info.value("release", "?"))},
               {"capabilities", json::array()},
               {"metadata", {{"frame", foxglove::kFrame}, {"subprotocol", protocol_}}},
               {"sessionId", fmt::format("{}", utc_now_ns())}};
  p->send_text(info.dump());
  json channels = json::array();
  const auto all = foxglove::topics();
  for (std::size_t i = 0; i < all.size(); ++i) {
    channels.push_back({{"id", i + 1},
                        {"topic", all[i].topic},
                        {"encoding", "json"},
                        {"schemaName", all[i].schema_name},
                        {"schema", foxglove::schema(all[i].schema_name)},
                        {"schemaEncoding", "jsonschema"}});
  }
  p->send_text(json{{"op", "advertise"}, {"channels", std::move(channels)}}.dump());
}

void FoxgloveSession::on_text(std::string_view text) {
  const json m = json::parse(text, nullptr, false);
  if (!m.is_object() || !m.contains("op") || !m["op"].is_string()) {
    return status(2, "a text message must be a JSON object with an \"op\"");
  }
  const std::string op = m["op"].get<std::string>();
  if (op == "subscribe") return subscribe(m);
  if (op == "unsubscribe") return unsubscribe(m);
  status(2, fmt::format("\"{}\" is not supported by this server (it only publishes)", op));
}

void FoxgloveSession::on_binary(std::string_view) {
  status(2, "client publishing is not supported (no clientPublish capability)");
}

void FoxgloveSession::on_drained() {
  pump_map();
}

std::optional<std::uint32_t> FoxgloveSession::subscription_of(std::size_t channel) const {
  for (const auto& [id, c] : subscriptions_) {
    if (c == channel) return id;
  }
  return std::nullopt;
}

void FoxgloveSession::subscribe(const json& m) {
  const auto subs = m.find("subscriptions");
  if (subs == m.end() || !subs->is_array()) {
    return status(2, "subscribe: \"subscriptions\" must be an array of {id, channelId}");
  }
  const std::size_t channels = foxglove::topics().size();
  for (const json& s : *subs) {
    if (!s.is_object() || !s.contains("id") || !s["id"].is_number_unsigned() ||
        !s.contains("channelId") || !s["channelId"].is_number_integer()) {
      status(2, "subscribe: each subscription needs an integer \"id\" and \"channelId\"");
      continue;
    }
    const std::uint64_t id = s["id"].get<std::uint64_t>();
    const std::int64_t channel = s["channelId"].get<std::int64_t>();
    if (id > UINT32_MAX) {
      status(2, fmt::format("subscribe: id {} does not fit 32 bits", id));
    } else if (channel < 1 || static_cast<std::uint64_t>(channel) > channels) {
      status(2, fmt::format("subscribe: channel {} is not advertised", channel));
    } else if (subscriptions_.count(static_cast<std::uint32_t>(id)) != 0) {
      status(2, fmt::format("subscribe: subscription id {} is already in use", id));
    } else if (subscription_of(static_cast<std::size_t>(channel - 1))) {
      status(2, fmt::format("subscribe: channel {} is already subscribed", channel));
    } else {
      const auto index = static_cast<std::size_t>(channel - 1);
      subscriptions_[static_cast<std::uint32_t>(id)] = index;
      map_version_sent_.erase(index);
      if (index == channel_index(foxglove::kMapPoints) ||
          index == channel_index(foxglove::kMapSlice)) {
        last_map_ = {};  // the first cloud or grid comes at once
      }
      if (index == channel_index(foxglove::kPoseTrack)) {
        track_generation_ = 0;
        last_track_ = {};
      }
    }
  }
  push_live();
  pump_map();
}

void FoxgloveSession::unsubscribe(const json& m) {
  const auto ids = m.find("subscriptionIds");
  if (ids == m.end() || !ids->is_array()) {
    return status(2, "unsubscribe: \"subscriptionIds\" must be an array of numbers");
  }
  for (const json& id : *ids) {
    if (!id.is_number_unsigned() || id.get<std::uint64_t>() > UINT32_MAX ||
        subscriptions_.erase(id.get<std::uint32_t>()) == 0) {
      status(1, fmt::format("unsubscribe: {} is not a subscription of this client", id.dump()));
    }
  }
}

bool FoxgloveSession::send_message(std::size_t channel, std::int64_t utc_ns,
                                   std::string_view payload) {
  const auto sub = subscription_of(channel);
  auto p = peer_.lock();
  if (!sub || !p || !p->is_open()) return false;
  static_assert(std::endian::native == std::endian::little, "Foxglove's binary is little-endian");
  auto frame = std::make_shared<std::string>();
  frame->resize(1 + 4 + 8);
  (*frame)[0] = static_cast<char>(kOpMessageData);
  const std::uint32_t id = *sub;
  const auto t = static_cast<std::uint64_t>(std::max<std::int64_t>(utc_ns, 0));
  std::memcpy(frame->data() + 1, &id, 4);
  std::memcpy(frame->data() + 5, &t, 8);
  frame->append(payload);
  ++state_.counters.foxglove_messages;
  state_.counters.foxglove_bytes += frame->size();
  return p->send_binary(std::move(frame));
}

void FoxgloveSession::push_live() {
  auto p = peer_.lock();
  if (!p || !p->is_open() || subscriptions_.empty()) return;
  if (p->queued_bytes() > kLiveBacklogBytes) {
    ++state_.counters.live_skipped;
    return;
  }
  const LiveModel& live = state_.live;
  const bool new_pose = live.poses_seen() != pose_cursor_;
  const bool new_beams = live.beams_seen() != beam_cursor_;
  if ((new_pose || new_beams) && subscription_of(channel_index(foxglove::kPoseScene))) {
    auto beams = live.beams_since(0);  // the fan: the newest kSceneBeams
    if (beams.size() > kSceneBeams) beams.erase(beams.begin(), beams.end() - kSceneBeams);
    const PoseSample* pose = live.pose() ? &*live.pose() : nullptr;
    const std::int64_t t = pose != nullptr ? pose->utc_ns : utc_now_ns();
    send_message(channel_index(foxglove::kPoseScene), t,
                 foxglove::pose_scene(pose, beams, state_.sources.beam_width_deg, t).dump());
  }
  if (new_pose && live.pose() && live.pose()->lat_deg &&
      subscription_of(channel_index(foxglove::kPoseLocation))) {
    const PoseSample& s = *live.pose();
    send_message(channel_index(foxglove::kPoseLocation), s.utc_ns,
                 foxglove::location_fix(*s.lat_deg, *s.lon_deg, s.state.position.z,
                                        s.state.sigma_horizontal_m, s.state.sigma_vertical_m, false,
                                        s.utc_ns)
                     .dump());
  }
  pose_cursor_ = live.poses_seen();
  beam_cursor_ = live.beams_seen();
  if (live.fixes_seen() != fix_cursor_ && live.fix() &&
      subscription_of(channel_index(foxglove::kGpsLocation))) {
    const GpsSample& f = *live.fix();
    const double sigma = f.hdop ? *f.hdop * kGpsSigmaPerHdop : -1.0;
    send_message(channel_index(foxglove::kGpsLocation), f.utc_ns,
                 foxglove::location_fix(f.lat_deg, f.lon_deg, f.alt_m, sigma,
                                        sigma < 0 ? -1.0 : 2.0 * sigma, true, f.utc_ns)
                     .dump());
  }
  fix_cursor_ = live.fixes_seen();
  const auto now = Clock::now();
  if ((live.track_generation() != track_generation_ || live.track().size() != track_size_) &&
      now - last_track_ >= kTrackInterval && subscription_of(channel_index(foxglove::kPoseTrack))) {
    const std::int64_t t = live.pose() ? live.pose()->utc_ns : utc_now_ns();
    send_message(channel_index(foxglove::kPoseTrack), t,
                 foxglove::track_scene(live.track(), t).dump());
    track_generation_ = live.track_generation();
    track_size_ = live.track().size();
    last_track_ = now;
  }
}

void FoxgloveSession::pump_map() {
  const std::size_t points = channel_index(foxglove::kMapPoints);
  const std::size_t slice = channel_index(foxglove::kMapSlice);
  const bool want_points = subscription_of(points).has_value();
  const bool want_slice = subscription_of(slice).has_value();
  if (map_busy_ || (!want_points && !want_slice) || !state_.sources.map) return;
  auto p = peer_.lock();
  if (!p || !p->is_open() || p->queued_bytes() > kMapBacklogBytes) return;
  const auto now = Clock::now();
  // Every 2 s at most, and a second more per MB the last cloud took: a big map is not re-sent
  // whole faster than a link can sensibly carry it.
  if (now - last_map_ < kMinMapInterval + std::chrono::seconds(last_cloud_bytes_ >> 20)) return;
  SnapshotPtr snap = state_.sources.map();
  if (!snap) return;
  const auto stale = [&](std::size_t channel) {
    const auto it = map_version_sent_.find(channel);
    return it == map_version_sent_.end() || it->second != snap->version() ||
           map_lineage_sent_ != snap->lineage();
  };
  const bool do_points = want_points && stale(points);
  const bool do_slice = want_slice && stale(slice);
  if (!do_points && !do_slice) return;
  std::optional<double> depth;
  if (state_.live.pose()) depth = state_.live.pose()->state.position.z;
  map_busy_ = true;
  last_map_ = now;
  boost::asio::io_context& io = state_.io;
  SliceCache& cache = state_.slice_cache;
  const std::atomic<bool>* cancel = state_.work.cancel_flag();
  const bool queued = state_.work.submit([weak = weak_from_this(), snap, do_points, do_slice, depth,
                                          &io, &cache, cancel] {
    const std::int64_t t = utc_now_ns();
    std::string cloud, grid;
    if (do_points) {
      foxglove::CloudOptions options;
      options.max_points = kMaxCloudPoints;
      options.cancel = cancel;
      cloud = foxglove::point_cloud(*snap, t, options).json;
    }
    if (do_slice) {
      // Bounded work (kMaxServedSliceCells); stop() cancels it.
      if (const auto& box = cache.get(*snap)) {
        grid = foxglove::depth_grid(*snap, *box, depth, t, mapping::kMaxServedSliceCells, cancel);
      }
    }
    boost::asio::post(io,
                      [weak, t, version = snap->version(), lineage = snap->lineage(),
                       cloud = std::move(cloud), grid = std::move(grid), do_points, do_slice]() {
                        auto self = weak.lock();
                        if (!self) return;
                        self->map_busy_ = false;
                        const std::size_t pc = channel_index(foxglove::kMapPoints);
                        const std::size_t sc = channel_index(foxglove::kMapSlice);
                        self->map_lineage_sent_ = lineage;
                        if (do_points && !cloud.empty() && self->send_message(pc, t, cloud)) {
                          self->map_version_sent_[pc] = version;
                        }
                        if (do_slice && !grid.empty() && self->send_message(sc, t, grid)) {
                          self->map_version_sent_[sc] = version;
                        }
                      });
  });
  if (!queued) map_busy_ = false;
}

}  // namespace cavemap::viewer
