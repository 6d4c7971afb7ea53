#include "cavemap/mapping/work_thread.hpp"

#include <chrono>
#include <exception>
#include <utility>

#include "cavemap/protocol/common/log.hpp"

namespace cavemap::mapping {

WorkThread::WorkThread(std::size_t max_queued, std::string subsystem)
    : max_queued_(max_queued), subsystem_(std::move(subsystem)) {}

WorkThread::~WorkThread() {
  stop();
}

void WorkThread::start() {
  std::lock_guard lock(mutex_);
  if (running_) return;
  running_ = true;
  cancel_.store(false);
  thread_ = std::thread([this] { run(); });
}

void WorkThread::stop() {
  {
    std::lock_guard lock(mutex_);
    if (!running_) return;
    running_ = false;
    jobs_.clear();
  }
  cancel_.store(true);
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool WorkThread::submit(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    if (!running_ || jobs_.size() >= max_queued_) {
      ++refused_;
      return false;
    }
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
  return true;
}

void WorkThread::run() {
  while (true) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return !running_ || !jobs_.empty(); });
      if (!running_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      job();
    } catch (const std::exception& e) {
      // A bug in one job costs that job's result, never the daemon.
      log::get(subsystem_)->error("a map job failed: {}", e.what());
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mutex_);
    ++done_;
    busy_s_ += s;
  }
}

std::uint64_t WorkThread::jobs_done() const {
  std::lock_guard lock(mutex_);
  return done_;
}

std::uint64_t WorkThread::jobs_refused() const {
  std::lock_guard lock(mutex_);
  return refused_;
}

std::size_t WorkThread::jobs_waiting() const {
  std::lock_guard lock(mutex_);
  return jobs_.size();
}

double WorkThread::busy_seconds() const {
  std::lock_guard lock(mutex_);
  return busy_s_;
}

}  // namespace cavemap::mapping
