#include "track_log.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "mapped_file.hpp"

namespace cavemap::tools {
namespace {

namespace acqlog = protocol::acqlog;

std::string format_of(const protocol::mcap::Channel& c) {
  const auto it = c.metadata.find(std::string(acqlog::kMetaFormat));
  return it == c.metadata.end() ? std::string() : it->second;
}

bool is_track_format(const std::string& f) {
  return f == acqlog::kPoseFormat || f == acqlog::kPlacedRayFormat;
}

std::optional<mapping::Vec3> pose_position(protocol::Bytes data) {
  const auto j = nlohmann::json::parse(data.begin(), data.end(), nullptr, false);
  if (!j.is_object()) return std::nullopt;
  mapping::Vec3 v;
  for (auto [key, out] : {std::pair{"x", &v.x}, std::pair{"y", &v.y}, std::pair{"z", &v.z}}) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return std::nullopt;
    *out = it->get<double>();
    if (!std::isfinite(*out)) return std::nullopt;
  }
  return v;
}

class TrackVisitor final : public protocol::mcap::McapVisitor {
 public:
  TrackVisitor(Track& track, std::set<std::string>& candidates)
      : track_(track), candidates_(candidates) {}
  void on_channel(const protocol::mcap::Channel& c) override {
    const std::string f = format_of(c);
    if (is_track_format(f)) candidates_.insert(c.topic);
    if (c.topic == track_.topic && is_track_format(f)) {
      channels_[c.id] = f;
      track_.format = f;
    }
    if (c.topic == acqlog::kAnchorTopic) anchor_channels_.insert(c.id);
  }
  void on_message(const protocol::mcap::MessageView& m, const protocol::mcap::Channel&,
                  const protocol::mcap::MessagePosition&) override {
    if (const auto it = channels_.find(m.channel_id); it != channels_.end()) {
      std::optional<mapping::Vec3> p;
      if (it->second == acqlog::kPoseFormat) {
        p = pose_position(m.data);
      } else if (auto ray = mapping::decode_placed_ray(m.data)) {
        p = ray->origin;
      }
      if (!p) {
        ++track_.bad_messages;
        return;
      }
      // log_time is the ping's UTC receive time on both formats.
      track_.points.push_back({static_cast<std::int64_t>(m.log_time), *p});
    } else if (!track_.anchor && anchor_channels_.count(m.channel_id) != 0) {
      const auto j = nlohmann::json::parse(m.data.begin(), m.data.end(), nullptr, false);
      if (j.is_object() && j.value("lat_deg", nlohmann::json()).is_number() &&
          j.value("lon_deg", nlohmann::json()).is_number() &&
          j.value("height_m", nlohmann::json()).is_number()) {
        track_.anchor = mapping::GeoAnchor{j["lat_deg"].get<double>(), j["lon_deg"].get<double>(),
                                           j["height_m"].get<double>()};
      }
    }
  }

 private:
  Track& track_;
  std::set<std::string>& candidates_;
  std::map<std::uint16_t, std::string> channels_;
  std::set<std::uint16_t> anchor_channels_;
};

}  // namespace

tl::expected<Track, std::string> read_track(const std::vector<std::filesystem::path>& logs,
                                            const std::string& topic) {
  Track track;
  track.topic = topic;
  std::set<std::string> candidates;
  for (const auto& log : logs) {
    auto file = MappedFile::open(log.string());
    if (!file) return tl::unexpected(file.error());
    TrackVisitor visitor(track, candidates);
    auto scanned = protocol::mcap::scan(file->bytes(), visitor);
    if (!scanned) {
      return tl::unexpected(fmt::format("{}: {}", log.string(), scanned.error().message));
    }
  }
  if (track.format.empty()) {
    std::string known;
    for (const auto& c : candidates) known += (known.empty() ? "" : ", ") + c;
    return tl::unexpected(fmt::format("no log has a track on {} (topics with one: {})", topic,
                                      known.empty() ? "none" : known));
  }
  std::stable_sort(track.points.begin(), track.points.end(),
                   [](const TrackPoint& a, const TrackPoint& b) { return a.utc_ns < b.utc_ns; });
  return track;
}

}  // namespace cavemap::tools
