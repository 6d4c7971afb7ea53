#pragma once
// The localisation filter on a thread of its own, between the pose estimator and the ray road
// (docs/localisation.md, "Live, in cavemapd").
//
// The event loop hands each placed ray over (submit: a push under a mutex, never a wait) and
// gets it back corrected, in ping order, through `deliver` on the loop (posted there by the
// filter's thread). A filter that cannot keep up never delays acquisition or loses a ray: when
// the ray it takes next has waited longer than max_lag_s, and max_lag_s later it is still behind
// with no fewer rays waiting (not a stall or a burst it is working off), it halves its
// particles; below min_particles it switches off, and with kMaxWaiting rays waiting it switches
// off at once; switched off, a ray costs microseconds (the last correction, relaxing
// to zero). stop() corrects what is still waiting with the prediction alone and delivers it
// before it returns, so nothing placed before shutdown misses the map.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <spdlog/logger.h>

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/localise/localiser.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::daemon {

// A ray as the filter corrected it, with what the filter said about it.
struct LocalisedRay {
  mapping::PlacedRay ray;
  mapping::localise::LocaliserEstimate estimate;
};

struct LiveLocaliserStats {
  std::uint64_t submitted = 0;
  std::uint64_t delivered = 0;
  std::uint64_t weighed = 0;
  std::uint64_t resamplings = 0;
  std::uint64_t predicted_only = 0;  // corrected by the prediction alone (off, or at stop)
  std::uint64_t degradations = 0;    // times the particle count was halved or the filter shut
  std::size_t particles = 0;         // now
  std::size_t waiting = 0;           // rays submitted and not yet taken by the filter
  bool off = false;
  double filter_seconds = 0.0;  // wall time in the filter's on_ray calls
  double max_lag_s = 0.0;       // the longest a ray waited for the filter
};

class LiveLocaliser {
 public:
  // Runs `handler` on the event loop (boost::asio::post in the daemon): called from the
  // filter's thread.
  using Post = std::function<void(std::function<void()>)>;
  // A corrected ray, on the event loop, in the order the rays were submitted.
  using Deliver = std::function<void(LocalisedRay&&)>;

  // With this many rays waiting the filter switches off at once (minutes of pings: far past any
  // max_lag_s), so that what waits stays bounded.
  static constexpr std::size_t kMaxWaiting = 8192;

  LiveLocaliser(std::unique_ptr<mapping::localise::Localiser> filter,
                mapping::localise::LiveLocaliseConfig limits, Post post, Deliver deliver);
  ~LiveLocaliser();
  LiveLocaliser(const LiveLocaliser&) = delete;
  LiveLocaliser& operator=(const LiveLocaliser&) = delete;

  void start();
  // On the event loop. After stop() the ray is corrected and delivered at once (prediction).
  void submit(mapping::PlacedRay ray, const mapping::pose::RovState& state);
  // On the event loop: joins the filter's thread and delivers every ray still owed.
  void stop();

  [[nodiscard]] LiveLocaliserStats stats() const;

 private:
  struct Waiting {
    mapping::PlacedRay ray;
    mapping::pose::RovState state;
    std::chrono::steady_clock::time_point submitted;
  };
  // What the filter's thread hands back; shared with the handlers it posts, which may run after
  // this object is gone (they then find nothing).
  struct Outbox {
    std::mutex mutex;
    std::deque<LocalisedRay> rays;
  };

  void run();
  LocalisedRay correct(Waiting& w, bool predict_only);
  void keep_up(std::chrono::steady_clock::duration lag);
  void hand_back(LocalisedRay&& ray);
  void drain_outbox();

  std::unique_ptr<mapping::localise::Localiser> filter_;  // the filter's thread's, once started
  mapping::localise::LiveLocaliseConfig limits_;
  Post post_;
  Deliver deliver_;
  std::shared_ptr<Outbox> outbox_ = std::make_shared<Outbox>();
  std::shared_ptr<spdlog::logger> logger_;

  mutable std::mutex mutex_;  // guards inbox_, stopping_, give_up_ and stats_
  std::condition_variable wake_;
  std::deque<Waiting> inbox_;
  bool started_ = false;
  bool stopping_ = false;
  bool stopped_ = false;
  bool give_up_ = false;  // too many waiting: off at the next ray
  LiveLocaliserStats stats_;
  // While the rays taken have waited longer than max_lag_s: when the filter last looked at how
  // many were waiting (at first falling behind, then every max_lag_s), and how many did then.
  std::optional<std::chrono::steady_clock::time_point> behind_since_;
  std::size_t waiting_when_behind_ = 0;
  std::thread thread_;
};

}  // namespace cavemap::daemon
