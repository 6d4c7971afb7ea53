#pragma once
// A simulated VideoRay Cockpit "Data Export" port (docs/protocols/videoray.md, "Cockpit Data
// Export"): each cycle, the selected sentences in Cockpit's order, $VRDPT (depth, offset 0), $VRHDG
// (heading, no deviation, the variation when one is configured), $VRMTW (water temperature, C) and
// $PVRND (date, time, depth, heading, pitch, roll), with one decimal as the documentation's "d.d"
// shows, from a trajectory, with noise, dropouts, corrupted bytes and garbage. Checksums come
// from the production NMEA encoder (nmea::finish).
//
// Safety check: the export port is output only; any byte the host writes is a violation.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/rov/faults.hpp"
#include "cavemap/sim/rov/trajectory.hpp"

namespace cavemap::sim::rov {

class VideoRayCockpitSim {
 public:
  struct Options {
    PtyEndpoint::Options pty{{}, 4800, 1 << 16};
    double rate_hz = 5.0;  // Cockpit's "Maximum Rate"
    bool depth = true, heading = true, water_temp = true, attitude = true;
    // $PVRND's last field as the documentation prints it, "p.p.r.r", instead of two fields.
    bool joined_pitch_roll = false;
    std::optional<double> variation_deg;  // $VRHDG's variation, east positive
    SensorNoise noise;
    LinkFaults faults;
  };

  static tl::expected<std::unique_ptr<VideoRayCockpitSim>, std::error_code> create(
      boost::asio::io_context& io, Options options, Trajectory trajectory);
  VideoRayCockpitSim(boost::asio::io_context& io, Options options, Trajectory trajectory,
                     std::unique_ptr<PtyEndpoint> endpoint);
  ~VideoRayCockpitSim();
  VideoRayCockpitSim(const VideoRayCockpitSim&) = delete;
  VideoRayCockpitSim& operator=(const VideoRayCockpitSim&) = delete;

  void start();
  void stop();

  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }
  [[nodiscard]] std::string path() const { return endpoint_->path(); }
  [[nodiscard]] const std::vector<std::string>& violations() const { return violations_; }
  // One entry per cycle sent (all its sentences share the truth).
  [[nodiscard]] const std::vector<Emitted>& emitted() const { return emitted_; }
  [[nodiscard]] const FaultInjector& faults() const { return faults_; }

 private:
  void schedule();
  void cycle();

  Options options_;
  Trajectory trajectory_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  boost::asio::steady_timer timer_;
  FaultInjector faults_;
  std::int64_t start_ns_ = 0;
  std::uint64_t cycles_ = 0;
  bool running_ = false;
  std::vector<std::string> violations_;
  std::vector<Emitted> emitted_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace cavemap::sim::rov
