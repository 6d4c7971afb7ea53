#pragma once
// A simulated VideoRay Pro 4 (docs/protocols/videoray.md, "Pro 4"): node 1 on a PRO4 link,
// answering CSR reads from a register map that follows a trajectory (pressure in mbar, heading,
// pitch and roll in degrees × 10 or whole degrees as its firmware is configured, water temperature
// in °C × 100), with noise, dropouts, corrupted bytes and, optionally, an RS-485 adapter's echo.
//
// Safety check: every request is framed with the production PRO4 framer and must be exactly a
// read pro4::csr_read() can build (LENGTH 0, FLAGS 0x80 | n, this node, no forbidden register).
// Anything else (a write, a device-specific request, a forbidden address, a broadcast, bytes
// that are not PRO4 at all) is recorded in violations() and never applied; tests fail on any.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/common/framer.hpp"
#include "cavemap/protocol/videoray/options.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/rov/faults.hpp"
#include "cavemap/sim/rov/trajectory.hpp"

namespace cavemap::sim::rov {

class VideoRayPro4Sim final : private protocol::FrameSink {
 public:
  struct Options {
    PtyEndpoint::Options pty{{}, 115200, 1 << 16};
    std::uint8_t node = 1;
    protocol::videoray::AngleScale attitude_scale = protocol::videoray::AngleScale::tenths;
    double surface_pressure_mbar = protocol::videoray::kStandardAtmosphereMbar;
    double water_density = protocol::videoray::kSeaWaterDensity;
    bool echo_requests = false;  // the host sees its own requests come back (RS-485 adapters)
    // > 0: Cockpit is the bus master, at this rate: each cycle a control write at 0x00 asking
    // for the attitude + depth device-specific reply, and the ROV's reply, as a tap on the bus
    // sees them. (For testing passive listening; these bytes are Cockpit's, not cavemap's.)
    double cockpit_hz = 0.0;
    SensorNoise noise;
    LinkFaults faults;
  };

  static tl::expected<std::unique_ptr<VideoRayPro4Sim>, std::error_code> create(
      boost::asio::io_context& io, Options options, Trajectory trajectory);
  VideoRayPro4Sim(boost::asio::io_context& io, Options options, Trajectory trajectory,
                  std::unique_ptr<PtyEndpoint> endpoint);
  VideoRayPro4Sim(const VideoRayPro4Sim&) = delete;
  VideoRayPro4Sim& operator=(const VideoRayPro4Sim&) = delete;
  ~VideoRayPro4Sim();

  // Time zero of the trajectory is now (CLOCK_MONOTONIC, as records' steady_ns).
  void start();
  // The ROV stops answering without the port going away.
  void set_answering(bool answering) { answering_ = answering; }

  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }
  [[nodiscard]] std::string path() const { return endpoint_->path(); }
  [[nodiscard]] std::int64_t start_steady_ns() const { return start_ns_; }
  [[nodiscard]] RovTruth truth_at_steady_ns(std::int64_t steady_ns) const;
  // The register map as it was last served.
  [[nodiscard]] const std::array<std::uint8_t, 256>& registers() const { return csr_; }

  [[nodiscard]] const std::vector<std::string>& violations() const { return violations_; }
  [[nodiscard]] std::uint64_t reads() const { return reads_; }  // valid reads received
  [[nodiscard]] std::uint64_t replies_sent() const { return replies_; }
  [[nodiscard]] const FaultInjector& faults() const { return faults_; }
  // Every reply sent (corrupted ones included), in order.
  [[nodiscard]] const std::vector<Emitted>& emitted() const { return emitted_; }

 private:
  void on_host_bytes(protocol::Bytes bytes);
  void on_frame(const protocol::Frame& frame) override;
  // Updates the register map from the trajectory and returns the truth it used.
  RovTruth update_registers();
  void schedule_cockpit();
  void cockpit_cycle();

  Options options_;
  Trajectory trajectory_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  boost::asio::steady_timer cockpit_timer_;
  std::uint64_t cockpit_cycles_ = 0;
  std::unique_ptr<protocol::Framer> framer_;
  FaultInjector faults_;
  std::array<std::uint8_t, 256> csr_{};
  std::int64_t start_ns_ = 0;
  bool answering_ = true;
  std::uint64_t skipped_seen_ = 0;
  std::vector<std::string> violations_;
  std::uint64_t reads_ = 0;
  std::uint64_t replies_ = 0;
  std::vector<Emitted> emitted_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace cavemap::sim::rov
