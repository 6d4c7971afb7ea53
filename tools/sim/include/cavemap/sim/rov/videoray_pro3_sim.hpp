#pragma once
// A simulated VideoRay Pro III as cavemap sees it on a tap of the control-box link
// (docs/protocols/videoray.md, "Pro III"): the ROV's 7-byte replies `28 31 02 hh hh dd dd`,
// elicited at the rate the pilot's control box polls, from a trajectory, with noise, quantisation
// (whole degrees; the 10-bit depth count, 0.1 m steps with the default calibration), dropouts and
// corrupted bytes. On a merged tap, the control box's 8-byte packets come too.
//
// Safety check: the Pro III protocol has no read request, so any byte the host writes to this
// link would be a command to the vehicle. Every such write is recorded in violations(); tests
// fail on any.

#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/videoray/options.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/rov/faults.hpp"
#include "cavemap/sim/rov/trajectory.hpp"

namespace cavemap::sim::rov {

class VideoRayPro3Sim {
 public:
  struct Options {
    PtyEndpoint::Options pty{{}, 9600, 1 << 16};
    // The sensor's calibration and compass convention: the simulator encodes with their
    // inverse, so a decoder with the same options recovers the truth to within a step.
    protocol::videoray::Pro3Options calibration;
    double reply_hz = 20.0;   // the pilot's control box's polling rate
    bool merged_tap = false;  // the tap also carries the control box's packets
    SensorNoise noise;
    LinkFaults faults;
  };

  static tl::expected<std::unique_ptr<VideoRayPro3Sim>, std::error_code> create(
      boost::asio::io_context& io, Options options, Trajectory trajectory);
  VideoRayPro3Sim(boost::asio::io_context& io, Options options, Trajectory trajectory,
                  std::unique_ptr<PtyEndpoint> endpoint);
  ~VideoRayPro3Sim();
  VideoRayPro3Sim(const VideoRayPro3Sim&) = delete;
  VideoRayPro3Sim& operator=(const VideoRayPro3Sim&) = delete;

  // Time zero of the trajectory is now (CLOCK_MONOTONIC, as records' steady_ns).
  void start();
  void stop();
  // The ROV stops answering (power loss, a broken tether) without the port going away.
  void set_answering(bool answering) { answering_ = answering; }

  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }
  [[nodiscard]] std::string path() const { return endpoint_->path(); }
  [[nodiscard]] std::int64_t start_steady_ns() const { return start_ns_; }
  [[nodiscard]] RovTruth truth_at_steady_ns(std::int64_t steady_ns) const;

  [[nodiscard]] const std::vector<std::string>& violations() const { return violations_; }
  [[nodiscard]] std::uint64_t replies_sent() const { return replies_; }
  [[nodiscard]] std::uint64_t controls_sent() const { return controls_; }
  [[nodiscard]] const FaultInjector& faults() const { return faults_; }
  // Every reply sent (corrupted ones included), in order.
  [[nodiscard]] const std::vector<Emitted>& emitted() const { return emitted_; }

 private:
  void tick();
  void schedule();
  void on_host_bytes(protocol::Bytes bytes);
  [[nodiscard]] protocol::ByteVector pilot_control_packet();

  boost::asio::io_context& io_;
  Options options_;
  Trajectory trajectory_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  boost::asio::steady_timer timer_;
  FaultInjector faults_;
  std::mt19937_64 pilot_rng_;
  std::int64_t start_ns_ = 0;
  std::uint64_t ticks_ = 0;
  bool running_ = false;
  bool answering_ = true;
  std::vector<std::string> violations_;
  std::uint64_t replies_ = 0;
  std::uint64_t controls_ = 0;
  std::vector<Emitted> emitted_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace cavemap::sim::rov
