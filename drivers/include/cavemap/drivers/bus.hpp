#pragma once
// The in-process record bus: synchronous fan-out on the event-loop thread.
//
// Publishing calls every subscriber in subscription order before returning. Subscribers that
// need the record later (the map worker, the API's watchers) copy it into their own bounded
// queue. Subscribing or unsubscribing from inside a handler is allowed.

#include <cstdint>
#include <deque>
#include <functional>
#include <string_view>

#include "cavemap/protocol/records.hpp"

namespace cavemap::drivers {

class Bus {
 public:
  using Handler = std::function<void(std::string_view device, const protocol::Record& record)>;
  using SubscriptionId = std::uint64_t;

  SubscriptionId subscribe(Handler handler);
  void unsubscribe(SubscriptionId id);
  void publish(std::string_view device, const protocol::Record& record);

  [[nodiscard]] std::uint64_t published() const { return published_; }

 private:
  struct Entry {
    SubscriptionId id;
    Handler handler;
  };
  std::deque<Entry> entries_;  // a deque: push_back keeps references to running handlers valid
  SubscriptionId next_id_ = 1;
  int depth_ = 0;  // > 0 while publishing
  bool pending_erase_ = false;
  std::uint64_t published_ = 0;
};

}  // namespace cavemap::drivers
