#include "cavemap/sim/rov/videoray_pro3_sim.hpp"

#include <cmath>

#include <fmt/format.h>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"

namespace cavemap::sim::rov {
namespace {

namespace pro3 = protocol::videoray::pro3;

// The pilot's control box on a merged tap: LABUST's bit layout (docs/protocols/videoray.md, "Pro
// III"), thruster currents 0-220 and lights 0-200. Every fourth packet carries port 40, starboard
// 49, vertical 2, which spells the reply leader `28 31 02` inside a control packet.
constexpr int kLeaderMimicEvery = 4;
constexpr std::uint16_t kDefinedControlBits = 0x7F43;  // bits 0, 1, 6, 8-14

}  // namespace

tl::expected<std::unique_ptr<VideoRayPro3Sim>, std::error_code> VideoRayPro3Sim::create(
    boost::asio::io_context& io, Options options, Trajectory trajectory) {
  auto endpoint = PtyEndpoint::create(io, options.pty);
  if (!endpoint) return tl::unexpected(endpoint.error());
  return std::make_unique<VideoRayPro3Sim>(io, std::move(options), std::move(trajectory),
                                           std::move(*endpoint));
}

VideoRayPro3Sim::VideoRayPro3Sim(boost::asio::io_context& io, Options options,
                                 Trajectory trajectory, std::unique_ptr<PtyEndpoint> endpoint)
    : io_(io),
      options_(std::move(options)),
      trajectory_(std::move(trajectory)),
      endpoint_(std::move(endpoint)),
      timer_(io),
      faults_(options_.noise, options_.faults),
      pilot_rng_(options_.faults.seed ^ 0x5eed) {
  endpoint_->on_receive([this](protocol::Bytes b, protocol::RxTime) { on_host_bytes(b); });
}

VideoRayPro3Sim::~VideoRayPro3Sim() {
  *alive_ = false;
  stop();
}

void VideoRayPro3Sim::start() {
  if (running_) return;
  running_ = true;
  start_ns_ = drivers::now().steady_ns;
  ticks_ = 0;
  schedule();
}

void VideoRayPro3Sim::stop() {
  running_ = false;
  timer_.cancel();
}

RovTruth VideoRayPro3Sim::truth_at_steady_ns(std::int64_t steady_ns) const {
  return trajectory_(static_cast<double>(steady_ns - start_ns_) * 1e-9);
}

void VideoRayPro3Sim::schedule() {
  // Ticks on a fixed grid from start, so the rate does not drift with handler latency.
  ++ticks_;
  const auto period = std::chrono::duration<double>(1.0 / options_.reply_hz);
  const auto due =
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(start_ns_)) +
      std::chrono::duration_cast<std::chrono::nanoseconds>(period * static_cast<double>(ticks_));
  timer_.expires_at(due);
  std::weak_ptr<bool> alive = alive_;
  timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired() || !running_) return;
    tick();
    schedule();
  });
}

void VideoRayPro3Sim::tick() {
  if (!endpoint_->connected()) return;  // cable pulled: nothing reaches the tap
  if (options_.merged_tap) {
    endpoint_->write(pilot_control_packet());
    ++controls_;
  }
  if (!answering_ || faults_.drop()) return;
  const std::int64_t now_ns = drivers::now().steady_ns;
  const RovTruth s = truth_at_steady_ns(now_ns);
  const SensorNoise& n = faults_.noise();
  const double depth = s.depth_m + faults_.gaussian(n.depth_sd_m);
  const double heading = s.heading_deg + faults_.gaussian(n.heading_sd_deg);
  const pro3::Reply reply{
      static_cast<std::uint16_t>(pro3::raw_heading_for(heading, options_.calibration)),
      static_cast<std::uint16_t>(pro3::raw_depth_for(depth, options_.calibration))};
  endpoint_->write(faults_.damage(pro3::encode_reply(reply)));
  emitted_.push_back({now_ns, s});
  ++replies_;
}

protocol::ByteVector VideoRayPro3Sim::pilot_control_packet() {
  // Built here, in the simulator, on purpose: cavemap's own code has no way to make one.
  std::uniform_int_distribution<int> current(0, pro3::kMaxThrusterCurrent);
  std::uniform_int_distribution<int> lights(0, pro3::kMaxLights);
  std::uniform_int_distribution<int> bits(0, 0xFFFF);
  protocol::ByteVector p{pro3::kControlLeader, pro3::kModelPro3};
  if (controls_ % kLeaderMimicEvery == 0) {
    for (std::uint8_t b : {pro3::kReplyLeader, pro3::kModelPro3, pro3::kReplyDataType}) {
      p.push_back(b);
    }
  } else {
    for (int i = 0; i < 3; ++i) p.push_back(static_cast<std::uint8_t>(current(pilot_rng_)));
  }
  p.push_back(static_cast<std::uint8_t>(lights(pilot_rng_)));
  protocol::put_u16le(p, static_cast<std::uint16_t>(bits(pilot_rng_) & kDefinedControlBits));
  return p;
}

void VideoRayPro3Sim::on_host_bytes(protocol::Bytes bytes) {
  // A Pro III has no read-only request: whatever the host sends is a command to the vehicle.
  const bool control =
      bytes.size() >= 2 && bytes[0] == pro3::kControlLeader && bytes[1] == pro3::kModelPro3;
  violations_.push_back(fmt::format("host wrote {} bytes to a Pro III{}: {}", bytes.size(),
                                    control ? " (a control packet: thrusters, lights, camera)" : "",
                                    protocol::hex_dump(bytes)));
}

}  // namespace cavemap::sim::rov
