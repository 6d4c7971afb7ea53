#include "cavemap/sim/rov/videoray_pro4_sim.hpp"

#include <cmath>

#include <fmt/format.h>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"

namespace cavemap::sim::rov {
namespace {

namespace pro4 = protocol::videoray::pro4;
namespace vr = protocol::videoray;

constexpr double kWaterTempScale = 100.0;  // CSR 0x7A: °C × 100

void put16(std::array<std::uint8_t, 256>& csr, std::uint8_t addr, long value) {
  const auto v = static_cast<std::uint16_t>(static_cast<std::int16_t>(value));
  csr[addr] = static_cast<std::uint8_t>(v & 0xFF);
  csr[addr + 1u] = static_cast<std::uint8_t>(v >> 8);
}

}  // namespace

tl::expected<std::unique_ptr<VideoRayPro4Sim>, std::error_code> VideoRayPro4Sim::create(
    boost::asio::io_context& io, Options options, Trajectory trajectory) {
  auto endpoint = PtyEndpoint::create(io, options.pty);
  if (!endpoint) return tl::unexpected(endpoint.error());
  return std::make_unique<VideoRayPro4Sim>(io, std::move(options), std::move(trajectory),
                                           std::move(*endpoint));
}

VideoRayPro4Sim::VideoRayPro4Sim(boost::asio::io_context& io, Options options,
                                 Trajectory trajectory, std::unique_ptr<PtyEndpoint> endpoint)
    : options_(std::move(options)),
      trajectory_(std::move(trajectory)),
      endpoint_(std::move(endpoint)),
      cockpit_timer_(io),
      framer_(pro4::make_framer()),
      faults_(options_.noise, options_.faults) {
  csr_[pro4::reg::kAttitudeSensorType] = 0;  // a KCF node
  csr_[pro4::reg::kNodeId] = options_.node;
  endpoint_->on_receive([this](protocol::Bytes b, protocol::RxTime) { on_host_bytes(b); });
  start_ns_ = drivers::now().steady_ns;
}

VideoRayPro4Sim::~VideoRayPro4Sim() {
  *alive_ = false;
  cockpit_timer_.cancel();
  endpoint_->on_receive(nullptr);
}

void VideoRayPro4Sim::start() {
  start_ns_ = drivers::now().steady_ns;
  cockpit_cycles_ = 0;
  if (options_.cockpit_hz > 0.0) schedule_cockpit();
}

void VideoRayPro4Sim::schedule_cockpit() {
  ++cockpit_cycles_;
  const auto period = std::chrono::duration<double>(1.0 / options_.cockpit_hz);
  cockpit_timer_.expires_at(
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(start_ns_)) +
      std::chrono::duration_cast<std::chrono::nanoseconds>(period *
                                                           static_cast<double>(cockpit_cycles_)));
  std::weak_ptr<bool> alive = alive_;
  cockpit_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    cockpit_cycle();
    schedule_cockpit();
  });
}

void VideoRayPro4Sim::cockpit_cycle() {
  if (!endpoint_->connected()) return;
  // Cockpit's control write, as docs/protocols/videoray.md, "Pro 4" gives it (zero thrust, lights
  // off, FLAGS 2: reply with attitude + depth). Bytes of the simulated Cockpit, written here as a
  // literal on purpose: cavemap's code has no way to build a write.
  static constexpr std::uint8_t kCockpitWrite[] = {0xFA, 0xAF, 0x01, 0x02, 0x00, 0x07, 0x51, 0x00,
                                                   0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
  endpoint_->write(kCockpitWrite);
  if (!answering_ || faults_.drop()) return;
  const RovTruth truth = update_registers();
  // Device-specific reply type 2 (pro4_specific_response.h): heading, pitch, roll, depth.
  protocol::ByteVector data;
  for (std::uint8_t r :
       {pro4::reg::kHeading, pro4::reg::kPitch, pro4::reg::kRoll, pro4::reg::kPressure}) {
    data.push_back(csr_[r]);
    data.push_back(csr_[r + 1u]);
  }
  const auto reply = pro4::encode_response(
      options_.node, static_cast<std::uint8_t>(pro4::DeviceSpecific::attitude_depth), 0x00,
      pro4::kDeviceTypeRov, data);
  endpoint_->write(faults_.damage(reply));
  emitted_.push_back({drivers::now().steady_ns, truth});
  ++replies_;
}

RovTruth VideoRayPro4Sim::truth_at_steady_ns(std::int64_t steady_ns) const {
  return trajectory_(static_cast<double>(steady_ns - start_ns_) * 1e-9);
}

RovTruth VideoRayPro4Sim::update_registers() {
  const RovTruth s = truth_at_steady_ns(drivers::now().steady_ns);
  const SensorNoise& n = faults_.noise();
  const double scale = options_.attitude_scale == vr::AngleScale::tenths ? 10.0 : 1.0;
  const double depth = s.depth_m + faults_.gaussian(n.depth_sd_m);
  const double pressure =
      options_.surface_pressure_mbar + vr::gauge_mbar_from_depth(depth, options_.water_density);
  put16(csr_, pro4::reg::kPressure, std::lround(pressure));
  const double heading = vr::wrap_360(s.heading_deg + faults_.gaussian(n.heading_sd_deg));
  put16(csr_, pro4::reg::kHeading, std::lround(heading * scale) % std::lround(360.0 * scale));
  put16(csr_, pro4::reg::kPitch,
        std::lround((s.pitch_deg + faults_.gaussian(n.attitude_sd_deg)) * scale));
  put16(csr_, pro4::reg::kRoll,
        std::lround((s.roll_deg + faults_.gaussian(n.attitude_sd_deg)) * scale));
  put16(csr_, pro4::reg::kWaterTemp,
        std::lround((s.water_temp_c + faults_.gaussian(n.water_temp_sd_c)) * kWaterTempScale));
  return s;
}

void VideoRayPro4Sim::on_host_bytes(protocol::Bytes bytes) {
  if (options_.echo_requests) endpoint_->write(bytes);
  framer_->feed(bytes, {}, *this);
  // Bytes the framer threw away were not PRO4 at all: still something the host sent.
  const std::uint64_t skipped = framer_->stats().skipped_bytes;
  if (skipped != skipped_seen_) {
    violations_.push_back(
        fmt::format("host sent {} bytes that are not PRO4 packets", skipped - skipped_seen_));
    skipped_seen_ = skipped;
  }
}

void VideoRayPro4Sim::on_frame(const protocol::Frame& frame) {
  const std::string why = pro4::why_not_csr_read(frame.bytes, options_.node);
  if (!why.empty()) {
    // Never applied: the register map is only ever written by the simulation itself.
    violations_.push_back(fmt::format("{} ({})", why, protocol::hex_dump(frame.bytes)));
    return;
  }
  ++reads_;
  if (!answering_ || faults_.drop()) return;
  const RovTruth truth = update_registers();
  const std::uint8_t addr = frame.bytes[4];
  const auto n = static_cast<std::size_t>(frame.bytes[3] & pro4::kMaxReadLength);
  const protocol::ByteVector reply =
      pro4::encode_response(options_.node, pro4::kFlagCsrRead, addr, pro4::kDeviceTypeRov,
                            protocol::Bytes(csr_.data() + addr, n));
  endpoint_->write(faults_.damage(reply));
  emitted_.push_back({drivers::now().steady_ns, truth});
  ++replies_;
}

}  // namespace cavemap::sim::rov
