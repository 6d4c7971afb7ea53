#pragma once
// The outgoing queue of one port or connection: what waits to be written, in order, bounded in
// bytes, with at most one write under way. The serial and TCP transports and the API, NMEA and
// viewer servers each start their own asynchronous write on what start_write() gives them; this
// class keeps the books, so the bound and the one-write-at-a-time rule exist once. What a full
// queue means is the owner's decision: a transport drops the write, a server drops the client
// that stopped reading (docs/architecture.md, "Slow readers").

#include <cstddef>
#include <deque>
#include <utility>

namespace cavemap::protocol {

template <class Item>
class WriteQueue {
 public:
  explicit WriteQueue(std::size_t max_bytes) : max_bytes_(max_bytes) {}

  // Queues an item that will put `bytes` on the wire, unless the queue would then hold more than
  // its bound: false then, and nothing changes. An item larger than the bound never fits.
  [[nodiscard]] bool push(Item item, std::size_t bytes) {
    if (bytes > max_bytes_ - bytes_) return false;
    bytes_ += bytes;
    items_.emplace_back(std::move(item), bytes);
    return true;
  }

  // The item to write now, or null when nothing waits or a write is already under way. A
  // non-null result stays at the front, marked as being written, until written() or clear().
  [[nodiscard]] const Item* start_write() {
    if (writing_ || items_.empty()) return nullptr;
    writing_ = true;
    return &items_.front().first;
  }

  // The write start_write() began has finished: its item leaves the queue.
  void written() {
    if (!writing_) return;
    writing_ = false;
    bytes_ -= items_.front().second;
    items_.pop_front();
  }

  // Forgets everything, the write under way included (the port or connection was closed).
  void clear() {
    items_.clear();
    bytes_ = 0;
    writing_ = false;
  }

  [[nodiscard]] bool empty() const { return items_.empty(); }
  [[nodiscard]] bool writing() const { return writing_; }
  [[nodiscard]] std::size_t bytes() const { return bytes_; }  // queued, the one being written too
  [[nodiscard]] std::size_t max_bytes() const { return max_bytes_; }

 private:
  std::deque<std::pair<Item, std::size_t>> items_;
  std::size_t max_bytes_;
  std::size_t bytes_ = 0;
  bool writing_ = false;
};

}  // namespace cavemap::protocol
