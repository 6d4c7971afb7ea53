#pragma once
// The nodes of the copy-on-write hybrid octree (octree_map.hpp): inner nodes with eight children
// and dense bricks of 8-bit cells at the leaves, shared between maps by reference counting.
//
// Sharing is Fairfield et al.'s deferred reference counting (thesis Figure 7) in its modern form,
// a persistent tree with path copying: a node's count is the number of parent pointers (or map
// roots) that hold it. Copying a map takes one more reference on the root, which defers the
// counting of everything below, exactly as DRCO's defCount does; a write that meets a node with a
// count above one copies that node, takes a reference on each of its children (pushing the
// deferred count down one level) and drops one on the original. The counts are atomic so that a
// map's snapshots may be read, and released, on other threads: a writer only ever modifies a node
// it holds the sole reference to, and sees that with an acquire load that pairs with the release
// of the last other holder.
//
// Internal header: use octree_map.hpp.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>

namespace cavemap::mapping::octree_detail {

// Bytes held by live nodes and bricks in the whole process (every map and snapshot together):
// the true footprint when maps share structure.
struct LiveCounters {
  std::atomic<std::int64_t> bytes{0};
  std::atomic<std::int64_t> bricks{0};
  std::atomic<std::int64_t> inner_nodes{0};
};
LiveCounters& live_counters();

struct Node {
  std::atomic<std::uint32_t> refs{1};
  std::uint8_t level = 0;     // 0 = brick; an inner node at level l has children at l − 1
  std::uint64_t version = 0;  // the newest map version written anywhere in this subtree
};

struct Inner : Node {
  Node* child[8] = {};
};

// A cell as the writer stores it. Not a character type: a store through it cannot alias the
// writer's own state (its cache, the caller's loop variables), which a store through
// std::uint8_t may, so the compiler need not reload all of that after every cell update
// (measured: the update loop kept its iterator and the clamps in memory). Readers see the cells
// as bytes (bytes()), which may read any object.
enum class Cell : std::uint8_t {};

template <int Log2B>
struct Brick : Node {
  static constexpr int kSide = 1 << Log2B;
  static constexpr int kCells = kSide * kSide * kSide;
  Cell cells[static_cast<std::size_t>(kCells)];
  [[nodiscard]] std::uint8_t* bytes() { return reinterpret_cast<std::uint8_t*>(cells); }
  [[nodiscard]] const std::uint8_t* bytes() const {
    return reinterpret_cast<const std::uint8_t*>(cells);
  }
};

// Fixed-size blocks for nodes and bricks, carved from 2 MiB slabs that the kernel may back with
// transparent huge pages: a new brick costs a free-list pop, not a malloc and a page fault per
// 4 KiB (measured: page faults were most of the octree's time on a fresh map). Blocks freed on any
// thread go back to their slab (a mutex on allocation and release only, never on a cell update);
// a slab whose blocks are all free is returned to the system, but for one kept as a spare.
class BlockPool {
 public:
  explicit BlockPool(std::size_t block_size);
  ~BlockPool();
  BlockPool(const BlockPool&) = delete;
  BlockPool& operator=(const BlockPool&) = delete;
  [[nodiscard]] void* allocate();  // throws std::bad_alloc
  void deallocate(void* p) noexcept;
  [[nodiscard]] std::size_t reserved_bytes() const;
  [[nodiscard]] std::size_t block_size() const;  // what one block really costs
  void trim();  // releases the spare slab, and the current one if nothing in it is in use

 private:
  struct Impl;
  Impl* impl_;
};

// The pool for blocks of `size` bytes (one per node type).
BlockPool& pool_for(std::size_t size);
// Gives every pool's unused slabs (the spare, and the current one if it is empty) back to the
// system. Memory measurements call it; a long-running process may too.
void trim_block_pools();

template <class T>
BlockPool& pool_of() {
  static BlockPool& pool = pool_for(sizeof(T));
  return pool;
}

inline void retain(Node* n) {
  // Relaxed is enough for an increment: the caller already holds a reference (shared_ptr's rule).
  n->refs.fetch_add(1, std::memory_order_relaxed);
}

// True when the caller's reference is the only one, so the node may be modified in place.
[[nodiscard]] inline bool exclusive(const Node* n) {
  return n->refs.load(std::memory_order_acquire) == 1;
}

inline Inner* new_inner(std::uint8_t level) {
  auto* n = new (pool_of<Inner>().allocate()) Inner;
  n->level = level;
  auto& c = live_counters();
  c.bytes.fetch_add(static_cast<std::int64_t>(sizeof(Inner)), std::memory_order_relaxed);
  c.inner_nodes.fetch_add(1, std::memory_order_relaxed);
  return n;
}

template <int Log2B>
Brick<Log2B>* new_brick() {
  auto* b = new (pool_of<Brick<Log2B>>().allocate()) Brick<Log2B>;
  std::memset(b->bytes(), 128, sizeof b->cells);  // unknown: p = 0.5
  auto& c = live_counters();
  c.bytes.fetch_add(static_cast<std::int64_t>(sizeof(Brick<Log2B>)), std::memory_order_relaxed);
  c.bricks.fetch_add(1, std::memory_order_relaxed);
  return b;
}

template <int Log2B>
void release(Node* n) {
  // acq_rel: the thread that drops the last reference must see every other holder's accesses
  // before it frees the node.
  if (n->refs.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
  auto& c = live_counters();
  if (n->level == 0) {
    auto* b = static_cast<Brick<Log2B>*>(n);
    b->~Brick<Log2B>();
    pool_of<Brick<Log2B>>().deallocate(b);
    c.bytes.fetch_sub(static_cast<std::int64_t>(sizeof(Brick<Log2B>)), std::memory_order_relaxed);
    c.bricks.fetch_sub(1, std::memory_order_relaxed);
    return;
  }
  auto* in = static_cast<Inner*>(n);
  for (Node* child : in->child) {
    if (child != nullptr) release<Log2B>(child);  // depth ≤ 32 levels
  }
  in->~Inner();
  pool_of<Inner>().deallocate(in);
  c.bytes.fetch_sub(static_cast<std::int64_t>(sizeof(Inner)), std::memory_order_relaxed);
  c.inner_nodes.fetch_sub(1, std::memory_order_relaxed);
}

// A private copy of a shared node (count 1). Its children gain a reference each; the original
// is not released here.
template <int Log2B>
Node* clone(const Node* n) {
  if (n->level == 0) {
    auto* b = new_brick<Log2B>();
    std::memcpy(b->bytes(), static_cast<const Brick<Log2B>*>(n)->bytes(), sizeof b->cells);
    b->version = n->version;
    return b;
  }
  const auto* src = static_cast<const Inner*>(n);
  Inner* in = new_inner(src->level);
  in->version = src->version;
  for (int i = 0; i < 8; ++i) {
    in->child[i] = src->child[i];
    if (in->child[i] != nullptr) retain(in->child[i]);
  }
  return in;
}

}  // namespace cavemap::mapping::octree_detail
