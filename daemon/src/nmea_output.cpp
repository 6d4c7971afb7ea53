#include "cavemap/daemon/nmea_output.hpp"

#include <chrono>
#include <cmath>
#include <ctime>

#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/pose_component.hpp"
#include "nmea_line_output.hpp"
#include "nmea_server.hpp"

namespace cavemap::daemon {
namespace {

namespace pose = mapping::pose;

std::int64_t ns_since_epoch(auto clock_now) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(clock_now.time_since_epoch()).count();
}

// UTC date and time of day of a CLOCK_REALTIME time.
void utc_of(std::int64_t utc_ns, protocol::UtcDate& date, protocol::UtcTimeOfDay& tod) {
  const std::int64_t ms = utc_ns / 1'000'000;
  const std::time_t s = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  date = {tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday};
  tod.ms = (tm.tm_hour * 3600 + tm.tm_min * 60 + tm.tm_sec) * 1000 + ms % 1000;
}

}  // namespace

PositionSource estimated_position_of(const PoseComponent& component, StateCorrection correct) {
  return [&component, correct = std::move(correct)]() -> std::optional<EstimatedPosition> {
    const pose::PosePipeline& pipeline = component.pipeline();
    const auto& frame = pipeline.estimator().frame();
    auto state = pipeline.state_now();
    if (!state || !frame) return std::nullopt;
    if (correct) state = correct(*state);
    const pose::Geodetic g = frame->to_geodetic(state->position);
    const pose::GeoAnchor& anchor = frame->anchor();
    EstimatedPosition p;
    p.steady_ns = state->t_ns;
    p.lat_deg = g.lat_deg;
    p.lon_deg = g.lon_deg;
    // The ellipsoidal height less that of mean sea level at the anchor: the local z, without
    // the tangent plane's drop away from the anchor (8 cm at 1 km).
    p.height_msl_m = g.height_m - anchor.height_m;
    if (anchor.geoid_known) p.geoid_sep_m = anchor.height_m;
    if (state->heading_source != pose::HeadingSource::none) p.heading_deg = state->heading_deg;
    p.sigma_horizontal_m = state->sigma_horizontal_m;
    p.sigma_vertical_m = state->sigma_vertical_m;
    // The tether and the depth gauge are in every known state, the heading in every one the
    // pose estimator accepts; the boat's GPS when the tether is relative to it.
    p.sources = 2 + (p.heading_deg ? 1 : 0) +
                (pipeline.estimator().tether_mode() == pose::TetherMode::relative ? 1 : 0);
    return p;
  };
}

NmeaOutput::NmeaOutput(AppContext& context, PositionSource source)
    : context_(context),
      config_(context.config.nmea),
      source_(std::move(source)),
      sentences_(config_.sentences),
      timer_(context.io) {
  sentences_.sigma_per_hdop_m = context.config.pose.boat.gps_sigma_m;
  server_ = std::make_unique<NmeaServer>(context.io, config_);
  if (!config_.serial_path.empty()) {
    serial_ = std::make_unique<NmeaLineOutput>(context.io, config_, NmeaLineOutput::Kind::serial);
  }
  if (!config_.pty_link.empty()) {
    pty_ = std::make_unique<NmeaLineOutput>(context.io, config_, NmeaLineOutput::Kind::pty);
  }
}

NmeaOutput::~NmeaOutput() = default;

std::uint16_t NmeaOutput::port() const {
  return server_->port();
}

void NmeaOutput::start() {
  running_ = true;
  server_->start();
  if (serial_) serial_->start();
  if (pty_) pty_->start();
  arm_timer();
}

void NmeaOutput::arm_timer() {
  timer_.expires_after(std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / config_.rate_hz)));
  timer_.async_wait([this](boost::system::error_code ec) {
    if (ec || !running_) return;
    emit();
    arm_timer();
  });
}

void NmeaOutput::emit() {
  const std::optional<EstimatedPosition> p = source_ ? source_() : std::nullopt;
  if (!p || !std::isfinite(p->lat_deg) || !std::isfinite(p->lon_deg) ||
      !std::isfinite(p->height_msl_m)) {
    ++unknown_;
    return;
  }
  // The state's own time on the UTC clock: it may be a tick or two older than now.
  const std::int64_t steady_now = ns_since_epoch(std::chrono::steady_clock::now());
  const std::int64_t utc_now = ns_since_epoch(std::chrono::system_clock::now());
  protocol::nmea::PositionReport r;
  utc_of(utc_now - (steady_now - p->steady_ns), r.date, r.utc);
  r.lat_deg = p->lat_deg;
  r.lon_deg = p->lon_deg;
  r.height_msl_m = p->height_msl_m;
  r.geoid_sep_m = p->geoid_sep_m;
  r.heading_deg = p->heading_deg;
  r.sigma_horizontal_m = p->sigma_horizontal_m;
  r.sigma_vertical_m = p->sigma_vertical_m;
  r.sources = p->sources;
  std::string text;
  for (const std::string& s : protocol::nmea::encode_position_report(r, sentences_)) {
    text += s;
    ++sentences_sent_;
  }
  ++rounds_;
  server_->broadcast(text);
  if (serial_) serial_->write(text);
  if (pty_) pty_->write(text);
}

void NmeaOutput::stop() {
  if (!running_) return;
  running_ = false;
  timer_.cancel();
  server_->stop();
  if (serial_) serial_->stop();
  if (pty_) pty_->stop();
}

std::optional<nlohmann::json> NmeaOutput::status() const {
  nlohmann::json j = server_->status();
  j["talker"] = sentences_.talker;
  j["rate_hz"] = config_.rate_hz;
  j["rounds"] = rounds_;
  j["sentences"] = sentences_sent_;
  j["unknown"] = unknown_;
  j["serial"] = serial_ ? serial_->status() : nlohmann::json(nullptr);
  j["pty"] = pty_ ? pty_->status() : nlohmann::json(nullptr);
  return j;
}

}  // namespace cavemap::daemon
