#pragma once
// A thread of its own for work on map snapshots (the API's slices and pages, wall fills, the
// viewer's brick frames, slices and point clouds), so the event loop never traverses the map.
// Jobs read copy-on-write snapshots only and post their results back to the loop themselves.
// The queue is bounded: a job refused when it is full is the caller's to answer (busy) or to ask
// for again. Each job's work is bounded by its caller (a page of bricks, a capped cloud, a slice
// of at most kMaxServedSliceCells), and long jobs stop at stop()'s cancel flag (cancel_flag()),
// so stop() joins quickly: shutdown never waits on a client. Each owner has its own thread, so a
// fill of seconds never delays a slice.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace cavemap::mapping {

class WorkThread {
 public:
  // `subsystem` names the logger a failed job is reported on.
  explicit WorkThread(std::size_t max_queued = 64, std::string subsystem = "map");
  ~WorkThread();
  WorkThread(const WorkThread&) = delete;
  WorkThread& operator=(const WorkThread&) = delete;

  void start();
  // Drops what has not started, raises the cancel flag, and waits for the job that has.
  void stop();
  // Raised by stop(): a long job checks it (SliceRequest::cancel, FillOptions::cancel) and
  // gives up.
  [[nodiscard]] const std::atomic<bool>* cancel_flag() const { return &cancel_; }
  // False (nothing queued) when the queue is full or the thread is stopped.
  bool submit(std::function<void()> job);

  [[nodiscard]] std::uint64_t jobs_done() const;
  [[nodiscard]] std::uint64_t jobs_refused() const;
  [[nodiscard]] std::size_t jobs_waiting() const;
  [[nodiscard]] double busy_seconds() const;

 private:
  void run();

  std::size_t max_queued_;
  std::string subsystem_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool running_ = false;
  std::atomic<bool> cancel_{false};
  std::uint64_t done_ = 0, refused_ = 0;
  double busy_s_ = 0;
  std::thread thread_;
};

}  // namespace cavemap::mapping
