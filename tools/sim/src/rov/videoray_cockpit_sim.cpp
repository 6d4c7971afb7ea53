#include "cavemap/sim/rov/videoray_cockpit_sim.hpp"

#include <cmath>
#include <ctime>

#include <fmt/format.h>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/nmea/encoder.hpp"
#include "cavemap/protocol/videoray/units.hpp"

namespace cavemap::sim::rov {
namespace {

// "E"/"W" and the magnitude of an east-positive angle, as HDG writes it.
std::string signed_field(double east_positive) {
  return fmt::format("{:.1f},{}", std::fabs(east_positive), east_positive < 0.0 ? 'W' : 'E');
}

}  // namespace

tl::expected<std::unique_ptr<VideoRayCockpitSim>, std::error_code> VideoRayCockpitSim::create(
    boost::asio::io_context& io, Options options, Trajectory trajectory) {
  auto endpoint = PtyEndpoint::create(io, options.pty);
  if (!endpoint) return tl::unexpected(endpoint.error());
  return std::make_unique<VideoRayCockpitSim>(io, std::move(options), std::move(trajectory),
                                              std::move(*endpoint));
}

VideoRayCockpitSim::VideoRayCockpitSim(boost::asio::io_context& io, Options options,
                                       Trajectory trajectory, std::unique_ptr<PtyEndpoint> endpoint)
    : options_(std::move(options)),
      trajectory_(std::move(trajectory)),
      endpoint_(std::move(endpoint)),
      timer_(io),
      faults_(options_.noise, options_.faults) {
  endpoint_->on_receive([this](protocol::Bytes b, protocol::RxTime) {
    violations_.push_back(fmt::format("host wrote {} bytes to Cockpit's export port: {}", b.size(),
                                      protocol::hex_dump(b)));
  });
}

VideoRayCockpitSim::~VideoRayCockpitSim() {
  *alive_ = false;
  stop();
  endpoint_->on_receive(nullptr);
}

void VideoRayCockpitSim::start() {
  if (running_) return;
  running_ = true;
  start_ns_ = drivers::now().steady_ns;
  cycles_ = 0;
  schedule();
}

void VideoRayCockpitSim::stop() {
  running_ = false;
  timer_.cancel();
}

void VideoRayCockpitSim::schedule() {
  ++cycles_;
  const auto period = std::chrono::duration<double>(1.0 / options_.rate_hz);
  timer_.expires_at(
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(start_ns_)) +
      std::chrono::duration_cast<std::chrono::nanoseconds>(period * static_cast<double>(cycles_)));
  std::weak_ptr<bool> alive = alive_;
  timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired() || !running_) return;
    cycle();
    schedule();
  });
}

void VideoRayCockpitSim::cycle() {
  if (!endpoint_->connected() || faults_.drop()) return;
  const protocol::RxTime now = drivers::now();
  const RovTruth s = trajectory_(static_cast<double>(now.steady_ns - start_ns_) * 1e-9);
  const SensorNoise& n = faults_.noise();
  const double depth = s.depth_m + faults_.gaussian(n.depth_sd_m);
  const double heading =
      protocol::videoray::wrap_360(s.heading_deg + faults_.gaussian(n.heading_sd_deg));
  const double pitch = s.pitch_deg + faults_.gaussian(n.attitude_sd_deg);
  const double roll = s.roll_deg + faults_.gaussian(n.attitude_sd_deg);
  // One decimal, and 359.96 prints as 0.0, not 360.0.
  const double heading_1 = std::round(heading * 10.0) / 10.0 >= 360.0 ? 0.0 : heading;

  std::vector<std::string> sentences;
  if (options_.depth)
    sentences.push_back(protocol::nmea::finish(fmt::format("VRDPT,{:.1f},0.0", depth)));
  if (options_.heading) {
    sentences.push_back(protocol::nmea::finish(
        fmt::format("VRHDG,{:.1f},,,{}", heading_1,
                    options_.variation_deg ? signed_field(*options_.variation_deg) : ",")));
  }
  if (options_.water_temp) {
    sentences.push_back(protocol::nmea::finish(
        fmt::format("VRMTW,{:.1f},C", s.water_temp_c + faults_.gaussian(n.water_temp_sd_c))));
  }
  if (options_.attitude) {
    const std::time_t utc = static_cast<std::time_t>(now.utc_ns / 1'000'000'000);
    std::tm tm{};
    ::gmtime_r(&utc, &tm);
    const double seconds = tm.tm_sec + static_cast<double>(now.utc_ns % 1'000'000'000) * 1e-9;
    const std::string pr = options_.joined_pitch_roll ? fmt::format("{:.1f}.{:.1f}", pitch, roll)
                                                      : fmt::format("{:.1f},{:.1f}", pitch, roll);
    sentences.push_back(protocol::nmea::finish(
        fmt::format("PVRND,{:02}/{:02}/{:04},{:02}:{:02}:{:04.1f},{:.1f},{:.1f},{}", tm.tm_mon + 1,
                    tm.tm_mday, tm.tm_year + 1900, tm.tm_hour, tm.tm_min,
                    std::floor(seconds * 10) / 10, depth, heading_1, pr)));
  }
  for (const std::string& sentence : sentences) {
    endpoint_->write(faults_.damage(protocol::ByteVector(sentence.begin(), sentence.end())));
  }
  emitted_.push_back({now.steady_ns, s});
}

}  // namespace cavemap::sim::rov
