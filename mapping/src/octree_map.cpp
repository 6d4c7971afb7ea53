#include "cavemap/mapping/octree_map.hpp"

#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <utility>
#include <vector>

namespace cavemap::mapping {

namespace octree_detail {

LiveCounters& live_counters() {
  static LiveCounters counters;
  return counters;
}

// Named (not anonymous): BlockPool::Impl holds these, and a type with internal linkage inside
// one with external linkage is an error wherever this file is not the main file (unity builds).
namespace slab_detail {

constexpr std::size_t kSlabBytes = std::size_t{2} << 20;  // one x86-64 huge page
// Blocks are 16-byte aligned: a brick's cells start 16 bytes in, so every row of 8 or more
// cells stays inside one cache line, and a 512-cell brick costs 528 bytes, not 576.
constexpr std::size_t kBlockAlign = 16;

// A slab: 2 MiB, 2 MiB-aligned (so a block finds its slab by masking its address), its
// bookkeeping in the first bytes, blocks after it.
struct Slab {
  std::size_t live = 0;  // blocks handed out
  void* free = nullptr;  // blocks given back, linked through their first word
  char* bump = nullptr;  // never-used space
  char* end = nullptr;
  Slab* prev = nullptr;  // in the pool's list of slabs with room, if linked
  Slab* next = nullptr;
  bool listed = false;
};
constexpr std::size_t kSlabHeader = (sizeof(Slab) + 63) / 64 * 64;

Slab* slab_of(void* p) {
  return reinterpret_cast<Slab*>(reinterpret_cast<std::uintptr_t>(p) & ~(kSlabBytes - 1));
}

Slab* map_slab() {
  // Twice the size, then trim to an aligned 2 MiB: mmap only promises page alignment.
  void* raw =
      ::mmap(nullptr, 2 * kSlabBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (base + kSlabBytes - 1) & ~(kSlabBytes - 1);
  if (aligned > base) ::munmap(raw, aligned - base);
  const std::uintptr_t tail = aligned + kSlabBytes;
  if (base + 2 * kSlabBytes > tail) {
    ::munmap(reinterpret_cast<void*>(tail), base + 2 * kSlabBytes - tail);
  }
  void* slab = reinterpret_cast<void*>(aligned);
  // Huge pages where the kernel allows them (transparent_hugepage=madvise): one fault per 2 MiB.
  ::madvise(slab, kSlabBytes, MADV_HUGEPAGE);
  auto* s = new (slab) Slab;
  s->bump = static_cast<char*>(slab) + kSlabHeader;
  s->end = static_cast<char*>(slab) + kSlabBytes;
  return s;
}

}  // namespace slab_detail

struct BlockPool::Impl {
  std::size_t block;
  std::mutex mutex;
  slab_detail::Slab* current = nullptr;  // where blocks come from
  slab_detail::Slab* room = nullptr;     // other slabs with free blocks (doubly linked)
  // One empty slab kept, so a map that breathes does not thrash mmap.
  slab_detail::Slab* spare = nullptr;
  std::size_t slabs = 0;

  [[nodiscard]] bool full(const slab_detail::Slab* s) const {
    return s->free == nullptr && static_cast<std::size_t>(s->end - s->bump) < block;
  }
  void link(slab_detail::Slab* s) {
    s->prev = nullptr;
    s->next = room;
    if (room != nullptr) room->prev = s;
    room = s;
    s->listed = true;
  }
  void unlink(slab_detail::Slab* s) {
    if (s->prev != nullptr) s->prev->next = s->next;
    if (s->next != nullptr) s->next->prev = s->prev;
    if (room == s) room = s->next;
    s->prev = s->next = nullptr;
    s->listed = false;
  }
  void release(slab_detail::Slab* s) {
    --slabs;
    ::munmap(s, slab_detail::kSlabBytes);
  }
};

BlockPool::BlockPool(std::size_t block_size) : impl_(new Impl) {
  impl_->block = (block_size + slab_detail::kBlockAlign - 1) / slab_detail::kBlockAlign *
                 slab_detail::kBlockAlign;
}

BlockPool::~BlockPool() {
  delete impl_;  // pools live for the whole process; slabs still in use are left alone
}

void* BlockPool::allocate() {
  std::lock_guard lock(impl_->mutex);
  Impl& m = *impl_;
  if (m.current == nullptr || m.full(m.current)) {
    if (m.room != nullptr) {
      m.current = m.room;
      m.unlink(m.current);
    } else if (m.spare != nullptr) {
      m.current = std::exchange(m.spare, nullptr);
    } else {
      m.current = slab_detail::map_slab();
      ++m.slabs;
    }
  }
  slab_detail::Slab* s = m.current;
  void* p;
  if (s->free != nullptr) {
    p = s->free;
    s->free = *static_cast<void**>(p);
  } else {
    p = s->bump;
    s->bump += m.block;
  }
  ++s->live;
  return p;
}

void BlockPool::deallocate(void* p) noexcept {
  std::lock_guard lock(impl_->mutex);
  Impl& m = *impl_;
  slab_detail::Slab* s = slab_detail::slab_of(p);
  *static_cast<void**>(p) = s->free;
  s->free = p;
  --s->live;
  if (s == m.current) return;
  if (s->live == 0) {
    // Empty: keep one for reuse, give the rest back to the system.
    if (s->listed) m.unlink(s);
    if (m.spare == nullptr) {
      s->free = nullptr;
      s->bump = reinterpret_cast<char*>(s) + slab_detail::kSlabHeader;
      m.spare = s;
    } else {
      m.release(s);
    }
    return;
  }
  if (!s->listed) m.link(s);
}

std::size_t BlockPool::reserved_bytes() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->slabs * slab_detail::kSlabBytes;
}

std::size_t BlockPool::block_size() const {
  return impl_->block;
}

void BlockPool::trim() {
  std::lock_guard lock(impl_->mutex);
  Impl& m = *impl_;
  if (m.spare != nullptr) m.release(std::exchange(m.spare, nullptr));
  if (m.current != nullptr && m.current->live == 0) m.release(std::exchange(m.current, nullptr));
}

namespace {
std::mutex& pools_mutex() {
  static std::mutex mutex;
  return mutex;
}
std::map<std::size_t, BlockPool*>& pools() {
  // Pools live for the whole process (nodes may be released during static destruction).
  static auto* all = new std::map<std::size_t, BlockPool*>;
  return *all;
}
}  // namespace

BlockPool& pool_for(std::size_t size) {
  std::lock_guard lock(pools_mutex());
  auto& p = pools()[size];
  if (p == nullptr) p = new BlockPool(size);
  return *p;
}

void trim_block_pools() {
  std::lock_guard lock(pools_mutex());
  for (auto& [size, pool] : pools()) pool->trim();
}

}  // namespace octree_detail

namespace octree_detail {
std::uint64_t new_write_epoch() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace octree_detail

std::uint64_t new_map_lineage() {
  // A random start per process, so lineages from before a restart are not reused, and a counter
  // after it, so that two maps in one process never collide.
  static std::atomic<std::uint64_t> next{[] {
    std::random_device rd;
    return (static_cast<std::uint64_t>(rd()) << 32) ^ static_cast<std::uint64_t>(rd());
  }()};
  return next.fetch_add(1, std::memory_order_relaxed);
}

// The sizes the benchmarks compare; the default is one of them.
template class BasicOctreeMap<3>;
template class BasicOctreeMap<4>;
template class BasicOctreeMap<5>;
template class BasicMapSnapshot<3>;
template class BasicMapSnapshot<4>;
template class BasicMapSnapshot<5>;

}  // namespace cavemap::mapping
