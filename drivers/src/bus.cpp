#include "cavemap/drivers/bus.hpp"

#include <algorithm>
#include <utility>

namespace cavemap::drivers {

Bus::SubscriptionId Bus::subscribe(Handler handler) {
  const SubscriptionId id = next_id_++;
  entries_.push_back({id, std::move(handler)});
  return id;
}

void Bus::unsubscribe(SubscriptionId id) {
  for (auto& e : entries_) {
    if (e.id != id) continue;
    if (depth_ > 0) {
      // Erasing now would invalidate the loop in publish(); empty it and sweep later.
      e.handler = nullptr;
      pending_erase_ = true;
    } else {
      std::erase_if(entries_, [id](const Entry& x) { return x.id == id; });
    }
    return;
  }
}

void Bus::publish(std::string_view device, const protocol::Record& record) {
  ++published_;
  ++depth_;
  // Index loop: a handler may subscribe (push_back) while we iterate. New subscribers do not
  // see the record being published.
  const std::size_t n = entries_.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (entries_[i].handler) entries_[i].handler(device, record);
  }
  --depth_;
  if (depth_ == 0 && pending_erase_) {
    std::erase_if(entries_, [](const Entry& x) { return !x.handler; });
    pending_erase_ = false;
  }
}

}  // namespace cavemap::drivers
