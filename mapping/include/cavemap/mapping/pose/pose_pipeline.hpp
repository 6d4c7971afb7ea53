#pragma once
// Records in, placed rays out: the pose estimator plus the bounded wait that places each sonar
// ping with the ROV's state at the ping's own time (docs/pose.md).
//
// A ping waits until every source its placement needs has reported something at or after the
// ping's time (so the state is interpolated, not held), except a source whose latest sample
// can be held at a cost within `hold_tolerance` of the ray's error, or until `max_wait_ms` has
// passed on the caller's clock, whichever comes first; then it is placed, or counted as
// unknown with the reason. Rays leave in ping order. Nothing here reads a clock: the caller says
// what time it is with advance() (cavemapd: a timer on the steady clock; `cavemap map`: the log's
// times), and flush() places everything still waiting (shutdown, end of a log).
//
// The hand-off to the map is a RaySink: a callback, called on the caller's thread for every
// placed ray, that must not block (the map worker copies the ray into its own bounded queue).

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include <spdlog/logger.h>
#include <tl/expected.hpp>

#include "cavemap/mapping/delay_window.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/pose_estimator.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::mapping::pose {

using RaySink = std::function<void(const PlacedRay&)>;

inline constexpr std::size_t kUnknownReasonCount = static_cast<std::size_t>(UnknownReason::count_);

struct RayCounters {
  std::uint64_t pings = 0;                                   // accepted, now waiting or done
  std::uint64_t placed = 0;                                  // handed to the sinks
  std::array<std::uint64_t, kUnknownReasonCount> unknown{};  // by reason
  std::uint64_t waited_out = 0;  // placed when max_wait ran out, a source not caught up
  std::uint64_t forced = 0;      // placed early: the queue was full, or flush()
  // Placed without waiting for that source's next sample: holding its latest one was within
  // hold_tolerance (by Source).
  std::array<std::uint64_t, kSourceCount> held{};
  [[nodiscard]] std::uint64_t unknown_total() const;
};

class PosePipeline {
 public:
  explicit PosePipeline(PoseConfig config);
  ~PosePipeline();
  PosePipeline(const PosePipeline&) = delete;
  PosePipeline& operator=(const PosePipeline&) = delete;

  // Every record from the bus, in arrival order. Sonar pings are checked and queued; the rest
  // go to the estimator. Also advances the clock to the record's receive time.
  IngestOutcome ingest(std::string_view device, const protocol::Record& record);
  // The caller's steady clock (ns); pings whose wait is over are placed.
  void advance(std::int64_t now_ns);
  // Places every waiting ping now, with what is known.
  void flush();

  void add_ray_sink(RaySink sink);

  [[nodiscard]] const PoseEstimator& estimator() const { return estimator_; }
  [[nodiscard]] PoseEstimator& estimator() { return estimator_; }
  [[nodiscard]] const RayCounters& rays() const { return rays_; }
  // How long the last placed rays waited: the caller's clock at placement less the ping's time.
  [[nodiscard]] DelayFigures wait_figures() const { return waits_.figures(); }
  [[nodiscard]] const SourceCounters& sonar_counters() const { return sonar_; }
  [[nodiscard]] std::size_t pending() const { return pending_.size(); }
  [[nodiscard]] std::int64_t now() const { return now_; }
  // The state at the pipeline's "now" (held samples, sigma grown): what the ROV is doing.
  [[nodiscard]] tl::expected<RovState, UnknownReason> state_now() const;
  // The state the last placed ray used.
  [[nodiscard]] const std::optional<RovState>& last_placed_state() const { return last_placed_; }

  static constexpr double kMaxBinLengthM = 10.0;       // a 300 m range in 30 bins; more is nonsense
  static constexpr double kMaxMountingOffsetM = 10.0;  // a head farther off the ROV is a typo

 private:
  struct Pending {
    std::int64_t t_ns;
    double range_m;  // the ping's last bin
    protocol::SonarPing ping;
  };
  IngestOutcome on_ping(const protocol::SonarPing& ping);
  IngestOutcome reject_ping(Rejection why, std::string detail);
  void drain(bool force_all);
  void place(Pending& p);
  [[nodiscard]] bool ready(const Pending& p, std::array<bool, kSourceCount>& held) const;
  [[nodiscard]] double hold_budget_m(const Pending& p) const;

  PoseEstimator estimator_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<RaySink> sinks_;
  std::deque<Pending> pending_;
  std::int64_t max_wait_ns_;
  double hold_tolerance_;
  std::int64_t sonar_latency_ns_;
  std::int64_t now_ = 0;
  std::int64_t last_ping_t_ = -1;
  RayCounters rays_;
  DelayWindow waits_;
  SourceCounters sonar_;
  std::optional<RovState> last_placed_;
  // The outcome of the previous ping (-1 placed, else the UnknownReason), for logging changes.
  int last_outcome_ = -2;
};

}  // namespace cavemap::mapping::pose
