#pragma once
// cavemapd's NMEA 0183 output (docs/georeferencing.md, "Live: NMEA 0183"): the ROV's estimated
// position, at `nmea.rate_hz`, to every TCP client of `nmea.port` and, when configured, to a
// serial port or a pseudo-terminal for a plotter on a cable. GGA, RMC, HDT and GST, marked
// as an estimate; nothing at all while the position is unknown.
//
// The position comes through a PositionSource, a callback the App builds from the pose
// estimator (estimated_position_of), corrected by the live localisation filter when it runs;
// nothing here changes for it.
//
// The outputs are never devices: clients' bytes are read and thrown away, the serial port is
// written and never interpreted, and a path that is (or resolves to) a configured device's is
// refused at start and again at every open (nmea_output_config.hpp).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio/steady_timer.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/daemon/nmea_output_config.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::daemon {

class PoseComponent;
class NmeaServer;
class NmeaLineOutput;

struct EstimatedPosition {
  std::int64_t steady_ns = 0;  // when the ROV was there (CLOCK_MONOTONIC)
  double lat_deg = 0.0;        // WGS84
  double lon_deg = 0.0;
  double height_msl_m = 0.0;          // up from mean sea level: minus the depth
  std::optional<double> geoid_sep_m;  // the anchor's, when its fix gave one
  std::optional<double> heading_deg;  // true
  double sigma_horizontal_m = 0.0;
  double sigma_vertical_m = 0.0;
  int sources = 0;  // channels in the estimate: boat GPS (relative tether), tether, depth, heading
};
using PositionSource = std::function<std::optional<EstimatedPosition>()>;

// The pose estimator's state now (held samples, sigma grown), or nothing while it is unknown.
// The pose estimator's state now, passed through `correct` when given (the live localisation
// filter's latest correction, LocaliseStage::corrected_now).
using StateCorrection =
    std::function<mapping::pose::RovState(const mapping::pose::RovState& estimated)>;
[[nodiscard]] PositionSource estimated_position_of(const PoseComponent& pose,
                                                   StateCorrection correct = {});

class NmeaOutput : public Component {
 public:
  NmeaOutput(AppContext& context, PositionSource source);
  ~NmeaOutput() override;

  [[nodiscard]] std::string_view name() const override { return "nmea"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // The TCP port listened on (0 until listening): the configured one, or the one the system
  // chose for port 0.
  [[nodiscard]] std::uint16_t port() const;
  // One round of sentences now, as the timer does (tests).
  void emit();

 private:
  void arm_timer();

  AppContext& context_;
  const NmeaOutputConfig& config_;
  PositionSource source_;
  protocol::nmea::PositionSentences sentences_;
  boost::asio::steady_timer timer_;
  std::unique_ptr<NmeaServer> server_;
  std::unique_ptr<NmeaLineOutput> serial_;
  std::unique_ptr<NmeaLineOutput> pty_;
  std::uint64_t rounds_ = 0;   // sentence sets sent
  std::uint64_t unknown_ = 0;  // ticks with no position: nothing sent
  std::uint64_t sentences_sent_ = 0;
  bool running_ = false;
};

}  // namespace cavemap::daemon
