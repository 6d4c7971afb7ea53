#include "cavemap/daemon/live_localiser.hpp"

#include <utility>

#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {

LiveLocaliser::LiveLocaliser(std::unique_ptr<mapping::localise::Localiser> filter,
                             mapping::localise::LiveLocaliseConfig limits, Post post,
                             Deliver deliver)
    : filter_(std::move(filter)),
      limits_(limits),
      post_(std::move(post)),
      deliver_(std::move(deliver)),
      logger_(log::get("localise")) {
  stats_.particles = filter_->particle_count();
}

LiveLocaliser::~LiveLocaliser() {
  // The owner stops it on the event loop; this only makes sure the thread is gone.
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LiveLocaliser::start() {
  std::lock_guard lock(mutex_);
  if (started_ || stopped_) return;
  started_ = true;
  thread_ = std::thread([this] { run(); });
}

void LiveLocaliser::submit(mapping::PlacedRay ray, const mapping::pose::RovState& state) {
  {
    std::lock_guard lock(mutex_);
    ++stats_.submitted;
    if (started_ && !stopped_) {
      inbox_.push_back({std::move(ray), state, std::chrono::steady_clock::now()});
      stats_.waiting = inbox_.size();
      if (inbox_.size() >= kMaxWaiting && !stats_.off) give_up_ = true;
      wake_.notify_one();
      return;
    }
  }
  // Not running (before start, or after stop): the filter is this thread's now.
  Waiting w{std::move(ray), state, std::chrono::steady_clock::now()};
  LocalisedRay out = correct(w, /*predict_only=*/true);
  {
    std::lock_guard lock(mutex_);
    ++stats_.delivered;
  }
  deliver_(std::move(out));
}

void LiveLocaliser::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  drain_outbox();
}

LiveLocaliserStats LiveLocaliser::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void LiveLocaliser::run() {
  for (;;) {
    Waiting w;
    bool stopping = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !inbox_.empty(); });
      if (inbox_.empty()) return;
      w = std::move(inbox_.front());
      inbox_.pop_front();
      stats_.waiting = inbox_.size();
      stopping = stopping_;
    }
    const auto lag = std::chrono::steady_clock::now() - w.submitted;
    if (!stopping) keep_up(lag);
    hand_back(correct(w, stopping));
  }
}

LocalisedRay LiveLocaliser::correct(Waiting& w, bool predict_only) {
  LocalisedRay out;
  const auto t0 = std::chrono::steady_clock::now();
  out.estimate = predict_only ? filter_->predict_only(w.ray, w.state, &out.ray)
                              : filter_->on_ray(w.ray, w.state, &out.ray);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mutex_);
  stats_.filter_seconds += took;
  stats_.max_lag_s =
      std::max(stats_.max_lag_s, std::chrono::duration<double>(t0 - w.submitted).count());
  stats_.weighed = filter_->stats().weighed;
  stats_.resamplings = filter_->stats().resamplings;
  if (out.estimate.predicted_only) ++stats_.predicted_only;
  return out;
}

void LiveLocaliser::keep_up(std::chrono::steady_clock::duration lag) {
  const auto now = std::chrono::steady_clock::now();
  const std::size_t count = filter_->particle_count();
  if (count == 0) return;
  bool give_up = false;
  std::size_t waiting = 0;
  {
    std::lock_guard lock(mutex_);
    give_up = give_up_;
    waiting = inbox_.size();
  }
  const auto max_lag = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(limits_.max_lag_s));
  if (!give_up) {
    // Caught up: in time, or nothing left waiting (the last ray of a burst worked off).
    if (lag <= max_lag || waiting == 0) {
      behind_since_.reset();
      return;
    }
    // Behind: a stall of the machine or a burst of rays looks the same as a filter too slow for
    // the sonar. Only the next max_lag_s tells them apart: a filter that can keep up has fewer
    // rays waiting by then, one that cannot has as many or more. A filter with no headroom
    // (as many waiting as before) counts as one that cannot: it would never work a backlog off.
    if (!behind_since_) {
      behind_since_ = now;
      waiting_when_behind_ = waiting;
      return;
    }
    if (now - *behind_since_ < max_lag) return;
    const bool catching_up = waiting < waiting_when_behind_;
    behind_since_ = now;
    waiting_when_behind_ = waiting;
    if (catching_up) return;
  }
  const double lag_s = std::chrono::duration<double>(lag).count();
  const std::size_t fewer = count / 2;
  if (give_up || fewer < limits_.min_particles) {
    filter_->set_particle_count(0);
    logger_->warn(
        "the filter cannot keep up ({} particles, a ray waited {:.3f} s, {} waiting): switched "
        "off; rays go on to the map at the last correction, relaxing to zero",
        count, lag_s, waiting);
  } else {
    filter_->set_particle_count(fewer);
    logger_->warn(
        "the filter cannot keep up (a ray waited {:.3f} s; {} rays waiting, not fewer than {:g} "
        "s earlier): {} particles instead of {}",
        lag_s, waiting, limits_.max_lag_s, fewer, count);
  }
  std::lock_guard lock(mutex_);
  ++stats_.degradations;
  stats_.particles = filter_->particle_count();
  stats_.off = stats_.particles == 0;
}

void LiveLocaliser::hand_back(LocalisedRay&& ray) {
  bool first = false;
  {
    std::lock_guard lock(outbox_->mutex);
    first = outbox_->rays.empty();
    outbox_->rays.push_back(std::move(ray));
  }
  // One handler drains everything handed back until it runs.
  if (!first) return;
  post_([this, alive = std::weak_ptr<Outbox>(outbox_)] {
    if (alive.expired()) return;
    drain_outbox();
  });
}

void LiveLocaliser::drain_outbox() {
  std::deque<LocalisedRay> rays;
  {
    std::lock_guard lock(outbox_->mutex);
    rays.swap(outbox_->rays);
  }
  {
    std::lock_guard lock(mutex_);
    stats_.delivered += rays.size();
  }
  for (LocalisedRay& r : rays) deliver_(std::move(r));
}

}  // namespace cavemap::daemon
