#include "cavemap/daemon/pose_component.hpp"

#include <algorithm>
#include <chrono>

#include <fmt/format.h>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

namespace pose = mapping::pose;

// How often waiting rays are looked at: a quarter of the wait, so a ray leaves at most a
// quarter late, and never busier than every 10 ms nor lazier than every 250 ms.
std::chrono::milliseconds tick_interval(double max_wait_ms) {
  return std::chrono::milliseconds(
      std::clamp<std::int64_t>(static_cast<std::int64_t>(max_wait_ms / 4.0), 10, 250));
}

std::int64_t steady_now_ns() {
  // RxTime::steady_ns is CLOCK_MONOTONIC, which is what std::chrono::steady_clock reads on Linux.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

nlohmann::json state_json(const tl::expected<pose::RovState, pose::UnknownReason>& state,
                          const pose::PoseEstimator& estimator) {
  if (!state) return {{"known", false}, {"reason", pose::to_string(state.error())}};
  const pose::RovState& s = *state;
  nlohmann::json j = {{"known", true},
                      {"x", s.position.x},
                      {"y", s.position.y},
                      {"z", s.position.z},
                      {"depth_m", -s.position.z},
                      {"heading_deg", s.heading_deg},
                      {"heading_source", pose::to_string(s.heading_source)},
                      {"pitch_deg", s.pitch_deg},
                      {"roll_deg", s.roll_deg},
                      {"attitude_measured", s.attitude_measured},
                      {"sigma_m", s.sigma_m()},
                      {"sigma_horizontal_m", s.sigma_horizontal_m},
                      {"sigma_vertical_m", s.sigma_vertical_m},
                      {"sigma_heading_deg", s.sigma_heading_deg},
                      {"tether_distance_m", s.tether_distance_m}};
  if (const auto& frame = estimator.frame()) {
    const pose::Geodetic g = frame->to_geodetic(s.position);
    j["lat_deg"] = g.lat_deg;
    j["lon_deg"] = g.lon_deg;
  }
  if (s.boat_known) {
    j["boat"] = {{"x", s.boat_antenna.x},
                 {"y", s.boat_antenna.y},
                 {"heading_deg", s.boat_heading_source == pose::HeadingSource::none
                                     ? nlohmann::json(nullptr)
                                     : nlohmann::json(s.boat_heading_deg)},
                 {"heading_source", pose::to_string(s.boat_heading_source)}};
  } else {
    j["boat"] = nullptr;
  }
  return j;
}

nlohmann::json counters_json(const pose::SourceCounters& c) {
  nlohmann::json rejected = nlohmann::json::object();
  for (std::size_t i = 0; i < pose::kRejectionCount; ++i) {
    if (c.rejected[i] != 0)
      rejected[pose::to_string(static_cast<pose::Rejection>(i))] = c.rejected[i];
  }
  return {{"accepted", c.accepted},
          {"no_fix", c.no_fix},
          {"ignored", c.ignored},
          {"rejected", c.rejected_total()},
          {"rejected_by_reason", std::move(rejected)}};
}

// Rays placed holding a source's latest sample (within pose.hold_tolerance), by source.
nlohmann::json held_json(const pose::RayCounters& rays) {
  nlohmann::json j = nlohmann::json::object();
  for (pose::Source s : {pose::Source::gps, pose::Source::tether, pose::Source::rov}) {
    j[pose::to_string(s)] = rays.held[static_cast<std::size_t>(s)];
  }
  return j;
}

}  // namespace

nlohmann::json to_json(const pose::GeoAnchor& a) {
  return {{"lat_deg", a.lat_deg},         {"lon_deg", a.lon_deg}, {"height_m", a.height_m},
          {"geoid_known", a.geoid_known}, {"source", a.source},   {"utc_ns", a.utc_ns}};
}

nlohmann::json pose_status_json(const pose::PosePipeline& pipeline) {
  const pose::PoseEstimator& est = pipeline.estimator();
  const pose::RayCounters& rays = pipeline.rays();
  nlohmann::json unknown = nlohmann::json::object();
  for (std::size_t i = 0; i < pose::kUnknownReasonCount; ++i) {
    if (rays.unknown[i] != 0)
      unknown[pose::to_string(static_cast<pose::UnknownReason>(i))] = rays.unknown[i];
  }
  nlohmann::json inputs = nlohmann::json::object();
  for (pose::Source s : {pose::Source::gps, pose::Source::tether, pose::Source::rov}) {
    inputs[pose::to_string(s)] = counters_json(est.counters(s));
  }
  inputs["sonar"] = counters_json(pipeline.sonar_counters());
  nlohmann::json channels = nlohmann::json::object();
  for (const pose::ChannelStatus& c : est.channels()) {
    channels[c.name] = {
        {"samples", c.samples},
        {"age_s", c.last_ns
                      ? nlohmann::json(static_cast<double>(pipeline.now() - *c.last_ns) * 1e-9)
                      : nlohmann::json(nullptr)}};
  }
  return {{"state", state_json(pipeline.state_now(), est)},
          {"anchor", est.frame() ? to_json(est.frame()->anchor()) : nlohmann::json(nullptr)},
          {"tether_mode", pose::kTetherModeNames.name(est.tether_mode())},
          {"rays",
           {{"pings", rays.pings},
            {"placed", rays.placed},
            {"unknown", rays.unknown_total()},
            {"unknown_by_reason", std::move(unknown)},
            {"pending", pipeline.pending()},
            {"waited_out", rays.waited_out},
            {"forced", rays.forced},
            {"held_by_source", held_json(rays)},
            {"wait_ms", mapping::to_json(pipeline.wait_figures())},
            {"last_sigma_m", pipeline.last_placed_state()
                                 ? nlohmann::json(pipeline.last_placed_state()->sigma_m())
                                 : nlohmann::json(nullptr)}}},
          {"inputs", std::move(inputs)},
          {"channels", std::move(channels)}};
}

PoseComponent::PoseComponent(AppContext& context)
    : context_(context), pipeline_(context.config.pose), timer_(context.io) {
  pipeline_.estimator().on_anchor([this](const pose::GeoAnchor& a) {
    for (const AnchorListener& l : anchor_listeners_) l(a);
  });
  context_.api.add_command(
      "pose", [this](const nlohmann::json&, ApiConnection& client) { client.send(pose_json()); });
  // Live: the state each placed ray used (`cavemap watch`); the hub limits the rate per client.
  context_.watch.add_stream("pose", 10, 1, "the ROV's state and sigma at each placed ray (POSE)");
  pipeline_.add_ray_sink([this](const mapping::PlacedRay& ray) {
    const auto& state = pipeline_.last_placed_state();
    if (!state || !context_.watch.watched("pose")) return;
    const nlohmann::json event = {
        {"class", "POSE"},
        {"time", static_cast<double>(ray.time_ns) * 1e-9},
        {"state", state_json(*state, pipeline_.estimator())},
        {"ray",
         {{"origin", {ray.origin.x, ray.origin.y, ray.origin.z}},
          {"direction", {ray.direction.x, ray.direction.y, ray.direction.z}},
          {"sigma_m", ray.sigma_m}}}};
    context_.watch.publish("pose", event, state->t_ns);
  });
}

PoseComponent::~PoseComponent() = default;

void PoseComponent::add_ray_sink(pose::RaySink sink) {
  pipeline_.add_ray_sink(std::move(sink));
}

void PoseComponent::add_anchor_listener(AnchorListener listener) {
  if (const auto& frame = pipeline_.estimator().frame()) listener(frame->anchor());
  anchor_listeners_.push_back(std::move(listener));
}

void PoseComponent::start() {
  running_ = true;
  subscription_ =
      context_.bus.subscribe([this](std::string_view device, const protocol::Record& record) {
        pipeline_.ingest(device, record);
      });
  arm_timer();
}

void PoseComponent::arm_timer() {
  timer_.expires_after(tick_interval(context_.config.pose.max_wait_ms));
  timer_.async_wait([this](boost::system::error_code ec) {
    if (ec || !running_) return;
    tick();
    arm_timer();
  });
}

void PoseComponent::tick() {
  pipeline_.advance(steady_now_ns());
}

void PoseComponent::stop() {
  if (!running_) return;
  running_ = false;
  timer_.cancel();
  if (subscription_) context_.bus.unsubscribe(*subscription_);
  subscription_.reset();
  const std::size_t waiting = pipeline_.pending();
  pipeline_.flush();
  const pose::RayCounters& rays = pipeline_.rays();
  // `cavemap demo` takes a run's totals from this line (tools/src/cmd_demo.cpp): keep its form.
  log::get("pose")->info("stopped: {} pings, {} rays placed, {} unknown ({} placed at shutdown)",
                         rays.pings, rays.placed, rays.unknown_total(), waiting);
}

std::optional<nlohmann::json> PoseComponent::status() const {
  return pose_status_json(pipeline_);
}

nlohmann::json PoseComponent::pose_json() const {
  nlohmann::json j = pose_status_json(pipeline_);
  j["class"] = "POSE";
  return j;
}

std::string PoseComponent::status_line() const {
  const auto state = pipeline_.state_now();
  const std::uint64_t placed = pipeline_.rays().placed;
  if (!state)
    return fmt::format("pose unknown ({}), {} rays", pose::to_string(state.error()), placed);
  return fmt::format("pose sigma {:.1f} m, {} rays", state->sigma_m(), placed);
}

}  // namespace cavemap::daemon
