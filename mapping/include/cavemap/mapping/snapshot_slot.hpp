#pragma once
// Where the map's single writer publishes its latest snapshot for readers on other threads.
//
// The writer calls publish() between batches of rays (never inside one); readers call latest()
// and read the snapshot at leisure, for as long as they hold it. The mutex guards only the
// pointer swap — nanoseconds, never any cell work — and the snapshot replaced is released
// outside it. Readers never block the writer's cell updates: those take no lock at all.

#include <memory>
#include <mutex>

namespace cavemap::mapping {

template <class Snapshot>
class SnapshotSlot {
 public:
  void publish(Snapshot snapshot) {
    auto fresh = std::make_shared<const Snapshot>(std::move(snapshot));
    {
      std::lock_guard lock(mutex_);
      latest_.swap(fresh);
    }
    // `fresh` now holds the previous snapshot; dropping it here, unlocked, may free nodes.
  }
  // The latest published snapshot, or nullptr before the first.
  [[nodiscard]] std::shared_ptr<const Snapshot> latest() const {
    std::lock_guard lock(mutex_);
    return latest_;
  }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const Snapshot> latest_;
};

}  // namespace cavemap::mapping
