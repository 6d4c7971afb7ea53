#pragma once
// The viewer's own thread for map work (encoding bricks, point clouds, slices), so the event
// loop never traverses the map: the same pattern as the map API's query thread. Jobs read
// copy-on-write snapshots only and post their results back to the loop themselves. The queue is
// bounded: a job refused when it is full is simply asked for again on the next tick. Each job's
// work is bounded by its caller (a page of bricks, a capped cloud, a capped slice), so stop()
// joins quickly: it never waits on a client.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

namespace cavemap::viewer {

class WorkThread {
 public:
  explicit WorkThread(std::size_t max_queued = 64);
  ~WorkThread();
  WorkThread(const WorkThread&) = delete;
  WorkThread& operator=(const WorkThread&) = delete;

  void start();
  // Drops what has not started; waits for the job that has.
  void stop();
  // False (nothing queued) when the queue is full or the thread is stopped.
  bool submit(std::function<void()> job);

  [[nodiscard]] std::uint64_t jobs_done() const;
  [[nodiscard]] std::uint64_t jobs_refused() const;
  [[nodiscard]] double busy_seconds() const;

 private:
  void run();

  std::size_t max_queued_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool running_ = false;
  std::uint64_t done_ = 0, refused_ = 0;
  double busy_s_ = 0;
  std::thread thread_;
};

}  // namespace cavemap::viewer
