#pragma once
// The occupancy map: a hybrid octree of dense bricks with copy-on-write structural sharing
// (docs/map.md).
//
// - Cells are 8-bit log-odds (log_odds.hpp); a brick holds B³ of them, B = 2^Log2B, x fastest.
// - Unallocated space is unknown. The tree grows upward as the map does, in any direction, with
//   the origin at the centre of its root: the root at level L covers bricks [−2^(L−1), 2^(L−1))
//   on every axis, so the child index at every level, the root included, is one bit of each
//   brick coordinate in two's complement. Cell keys span the whole int32 range.
// - Copying a map is O(1) (one reference on the root). A write copies only the shared nodes on
//   its path, so two maps never see each other's writes.
// - The writer keeps the path to the brick it touched last. A write to the same brick is one
//   compare and an indexed add; a write elsewhere climbs only to the lowest common ancestor of
//   the two bricks (the highest differing bit of their coordinates) and descends from there, so a
//   slice crossing into the next brick costs one or two levels, not the tree's depth.
// - snapshot() gives readers an immutable view, safe to read and release on any thread while the
//   single writer goes on: no lock anywhere on the write path.
// - Every node records the newest version written below it, so the bricks changed since a
//   version are found without visiting the rest.
//
// Thread safety: a map object is used by one thread at a time (its caches are not shared). Maps
// and snapshots that share nodes may live on different threads.

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <utility>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/octree_node.hpp"

namespace cavemap::mapping {

struct BrickKey {
  std::int32_t x = 0, y = 0, z = 0;
  // Branch-free: this compare is on the path of every cell update.
  friend constexpr bool operator==(BrickKey a, BrickKey b) {
    return ((a.x ^ b.x) | (a.y ^ b.y) | (a.z ^ b.z)) == 0;
  }
};

// The order in which bricks are visited and stored: Morton (Z-order) on the two's-complement
// coordinates, z the most significant axis within each bit, non-negative before negative.
[[nodiscard]] constexpr bool brick_order_less(BrickKey a, BrickKey b) {
  // Chan's trick: the axis whose coordinates differ in the highest bit decides.
  const auto less_msb = [](std::uint32_t p, std::uint32_t q) { return p < q && p < (p ^ q); };
  const auto ux = [](std::int32_t v) { return static_cast<std::uint32_t>(v); };
  std::uint32_t ka = ux(a.z), kb = ux(b.z);
  std::uint32_t diff = ka ^ kb;
  if (const std::uint32_t dy = ux(a.y) ^ ux(b.y); less_msb(diff, dy)) {
    ka = ux(a.y);
    kb = ux(b.y);
    diff = dy;
  }
  if (const std::uint32_t dx = ux(a.x) ^ ux(b.x); less_msb(diff, dx)) {
    ka = ux(a.x);
    kb = ux(b.x);
  }
  return ka < kb;
}

// A fresh identity for a map's history (its "lineage"): snapshots share their map's; a copy or a
// new map gets a new one. Clients mirroring a map by versions resynchronise when it changes.
std::uint64_t new_map_lineage();

namespace octree_detail {
// A number never handed out before in this process (from 1): each writable map's cache epoch.
std::uint64_t new_write_epoch();
}  // namespace octree_detail

template <int Log2B>
struct BrickGeometry {
  static_assert(Log2B >= 1 && Log2B <= 6, "bricks of 2³ to 64³ cells");
  static constexpr int kLog2 = Log2B;
  static constexpr int kSide = 1 << Log2B;
  static constexpr int kCells = kSide * kSide * kSide;
  static constexpr int kMask = kSide - 1;
  // The root level that covers every int32 cell key.
  static constexpr int kMaxLevel = 32 - Log2B;

  [[nodiscard]] static constexpr BrickKey brick_of(CellKey k) {
    return {k.x >> Log2B, k.y >> Log2B, k.z >> Log2B};  // arithmetic shift: floor division
  }
  [[nodiscard]] static constexpr int index_of(CellKey k) {
    return ((k.z & kMask) << (2 * Log2B)) | ((k.y & kMask) << Log2B) | (k.x & kMask);
  }
  [[nodiscard]] static constexpr CellKey origin_of(BrickKey b) {
    // In unsigned arithmetic: the shift of a negative brick coordinate is well defined.
    return {static_cast<std::int32_t>(static_cast<std::uint32_t>(b.x) << Log2B),
            static_cast<std::int32_t>(static_cast<std::uint32_t>(b.y) << Log2B),
            static_cast<std::int32_t>(static_cast<std::uint32_t>(b.z) << Log2B)};
  }
  [[nodiscard]] static constexpr CellKey cell_at(BrickKey b, int index) {
    const CellKey o = origin_of(b);
    return {o.x + (index & kMask), o.y + ((index >> Log2B) & kMask),
            o.z + ((index >> (2 * Log2B)) & kMask)};
  }
};

// One allocated brick as a reader sees it.
template <int Log2B>
struct BrickView {
  BrickKey key;
  const std::uint8_t* cells;  // BrickGeometry<Log2B>::kCells values, x fastest, then y, then z
  std::uint64_t version;      // the map version that last wrote it
  [[nodiscard]] CellKey origin() const { return BrickGeometry<Log2B>::origin_of(key); }
};

namespace octree_detail {

// Whether a root at `level` covers brick b: b >> (level − 1) is 0 or −1 on every axis.
[[nodiscard]] constexpr bool covers(int level, BrickKey b) {
  if (level <= 0) return false;
  const int s = level - 1;
  const auto ok = [s](std::int32_t v) {
    const std::int32_t t = v >> s;
    return t == 0 || t == -1;
  };
  return ok(b.x) && ok(b.y) && ok(b.z);
}

// The smallest root level that covers b.
[[nodiscard]] constexpr int required_level(BrickKey b) {
  const auto mag = [](std::int32_t v) { return static_cast<std::uint32_t>(v >= 0 ? v : ~v); };
  const std::uint32_t m = mag(b.x) | mag(b.y) | mag(b.z);
  return static_cast<int>(std::bit_width(m)) + 1;
}

// Which child of a node at `level` holds brick b.
[[nodiscard]] constexpr int child_index(int level, BrickKey b) {
  const int s = level - 1;
  return ((b.x >> s) & 1) | (((b.y >> s) & 1) << 1) | (((b.z >> s) & 1) << 2);
}

// The level of the lowest common ancestor of two bricks under a root at root_level.
[[nodiscard]] constexpr int common_level(BrickKey a, BrickKey b, int root_level) {
  const auto d = static_cast<std::uint32_t>(a.x ^ b.x) | static_cast<std::uint32_t>(a.y ^ b.y) |
                 static_cast<std::uint32_t>(a.z ^ b.z);
  return std::min(static_cast<int>(std::bit_width(d)), root_level);
}

template <int Log2B>
[[nodiscard]] const Brick<Log2B>* find_brick(const Node* root, BrickKey b) {
  if (root == nullptr || !covers(root->level, b)) return nullptr;
  const Node* n = root;
  for (int level = root->level; level > 0; --level) {
    n = static_cast<const Inner*>(n)->child[child_index(level, b)];
    if (n == nullptr) return nullptr;
  }
  return static_cast<const Brick<Log2B>*>(n);
}

// Depth-first over the bricks whose version is above `since`, in a fixed order (Morton order of
// the two's-complement brick coordinates), so equal maps are visited identically.
template <int Log2B, class F>
void visit_bricks(const Node* n, std::int64_t ox, std::int64_t oy, std::int64_t oz,
                  std::uint64_t since, F& f) {
  if (n->version <= since) return;
  if (n->level == 0) {
    const auto* b = static_cast<const Brick<Log2B>*>(n);
    f(BrickView<Log2B>{BrickKey{static_cast<std::int32_t>(ox), static_cast<std::int32_t>(oy),
                                static_cast<std::int32_t>(oz)},
                       b->bytes(), b->version});
    return;
  }
  const std::int64_t half = std::int64_t{1} << (n->level - 1);
  const auto* in = static_cast<const Inner*>(n);
  for (int i = 0; i < 8; ++i) {
    if (in->child[i] == nullptr) continue;
    visit_bricks<Log2B>(in->child[i], ox + (i & 1) * half, oy + ((i >> 1) & 1) * half,
                        oz + ((i >> 2) & 1) * half, since, f);
  }
}

template <int Log2B, class F>
void visit_root(const Node* root, std::uint64_t since, F& f) {
  if (root == nullptr || root->version <= since) return;
  // The root is centred on the origin: a set bit at its level is the negative half.
  const std::int64_t half = std::int64_t{1} << (root->level - 1);
  const auto* in = static_cast<const Inner*>(root);
  for (int i = 0; i < 8; ++i) {
    if (in->child[i] == nullptr) continue;
    visit_bricks<Log2B>(in->child[i], (i & 1) ? -half : 0, ((i >> 1) & 1) ? -half : 0,
                        ((i >> 2) & 1) ? -half : 0, since, f);
  }
}

// Depth-first over the bricks of the subtrees `enter` accepts, in the same order as
// visit_bricks: enter(lo, side) is asked for every node, with its cube of side³ brick keys from
// lo, and a node it refuses is not entered (the work is the nodes asked, not the whole map).
template <int Log2B, class Enter, class F>
void visit_bricks_if(const Node* n, std::int64_t ox, std::int64_t oy, std::int64_t oz, Enter& enter,
                     F& f) {
  const std::int64_t side = std::int64_t{1} << n->level;
  if (!enter(ox, oy, oz, side)) return;
  if (n->level == 0) {
    const auto* b = static_cast<const Brick<Log2B>*>(n);
    f(BrickView<Log2B>{BrickKey{static_cast<std::int32_t>(ox), static_cast<std::int32_t>(oy),
                                static_cast<std::int32_t>(oz)},
                       b->bytes(), b->version});
    return;
  }
  const std::int64_t half = side / 2;
  const auto* in = static_cast<const Inner*>(n);
  for (int i = 0; i < 8; ++i) {
    if (in->child[i] == nullptr) continue;
    visit_bricks_if<Log2B>(in->child[i], ox + (i & 1) * half, oy + ((i >> 1) & 1) * half,
                           oz + ((i >> 2) & 1) * half, enter, f);
  }
}

template <int Log2B, class Enter, class F>
void visit_root_if(const Node* root, Enter& enter, F& f) {
  if (root == nullptr) return;
  const std::int64_t half = std::int64_t{1} << (root->level - 1);
  const auto* in = static_cast<const Inner*>(root);
  for (int i = 0; i < 8; ++i) {
    if (in->child[i] == nullptr) continue;
    visit_bricks_if<Log2B>(in->child[i], (i & 1) ? -half : 0, ((i >> 1) & 1) ? -half : 0,
                           ((i >> 2) & 1) ? -half : 0, enter, f);
  }
}

template <int Log2B>
void count_nodes(const Node* n, MapStats& s, bool count_cells) {
  if (n->level == 0) {
    ++s.bricks;
    if (count_cells) {
      const auto* b = static_cast<const Brick<Log2B>*>(n);
      std::uint64_t known = 0;
      for (const Cell c : b->cells) known += (c != Cell{kUnknownCell});
      s.known_cells += known;
    }
    return;
  }
  ++s.inner_nodes;
  for (const Node* c : static_cast<const Inner*>(n)->child) {
    if (c != nullptr) count_nodes<Log2B>(c, s, count_cells);
  }
}

template <int Log2B>
MapStats tree_stats(const Node* root, std::uint64_t version, bool count_cells) {
  MapStats s;
  s.version = version;
  if (root != nullptr) {
    s.root_level = root->level;
    count_nodes<Log2B>(root, s, count_cells);
  }
  // What the blocks really take in the pool (sizes rounded to its alignment).
  s.bytes = s.bricks * pool_of<Brick<Log2B>>().block_size() +
            s.inner_nodes * pool_of<Inner>().block_size();
  return s;
}

}  // namespace octree_detail

template <int Log2B>
class BasicOctreeMap;

// An immutable view of a map at one version. Copying one is O(1) and thread-safe; every const
// member may be called from any number of threads at once.
template <int Log2B>
class BasicMapSnapshot {
 public:
  using Geometry = BrickGeometry<Log2B>;
  static constexpr int kBrickLog2 = Log2B;

  BasicMapSnapshot() = default;
  BasicMapSnapshot(const BasicMapSnapshot& o)
      : root_(o.root_), params_(o.params_), version_(o.version_), lineage_(o.lineage_) {
    if (root_ != nullptr) octree_detail::retain(root_);
  }
  BasicMapSnapshot(BasicMapSnapshot&& o) noexcept
      : root_(std::exchange(o.root_, nullptr)),
        params_(std::move(o.params_)),
        version_(o.version_),
        lineage_(o.lineage_) {}
  BasicMapSnapshot& operator=(BasicMapSnapshot o) noexcept {
    std::swap(root_, o.root_);
    std::swap(params_, o.params_);
    std::swap(version_, o.version_);
    std::swap(lineage_, o.lineage_);
    return *this;
  }
  ~BasicMapSnapshot() {
    if (root_ != nullptr) octree_detail::release<Log2B>(root_);
  }

  [[nodiscard]] const MapParams& params() const { return params_; }
  [[nodiscard]] double resolution() const { return params_.resolution_m; }
  [[nodiscard]] const LogOddsScale& scale() const { return params_.scale; }
  // Bricks written up to and including this version are in the snapshot.
  [[nodiscard]] std::uint64_t version() const { return version_; }
  [[nodiscard]] std::uint64_t lineage() const { return lineage_; }
  [[nodiscard]] bool empty() const { return root_ == nullptr; }

  [[nodiscard]] std::uint8_t get(CellKey k) const {
    const auto* b = octree_detail::find_brick<Log2B>(root_, Geometry::brick_of(k));
    return b != nullptr ? b->bytes()[Geometry::index_of(k)] : kUnknownCell;
  }
  [[nodiscard]] double probability(CellKey k) const { return params_.scale.probability(get(k)); }

  // f(const BrickView<Log2B>&) for every allocated brick, in a fixed order.
  template <class F>
  void for_each_brick(F&& f) const {
    octree_detail::visit_root<Log2B>(root_, 0, f);
  }
  // Only the bricks written after version `since` (and up to this snapshot's version).
  template <class F>
  void for_each_brick_changed_since(std::uint64_t since, F&& f) const {
    octree_detail::visit_root<Log2B>(root_, since, f);
  }
  // Only the bricks of the subtrees enter(x, y, z, side) accepts (in the same order): it is
  // asked about every node before it is entered, with the node's cube of side³ brick keys from
  // (x, y, z) (std::int64_t), so a reader that wants part of the map visits only that part.
  template <class Enter, class F>
  void for_each_brick_if(Enter&& enter, F&& f) const {
    octree_detail::visit_root_if<Log2B>(root_, enter, f);
  }
  // Only the bricks inside the inclusive box of brick keys [lo, hi].
  template <class F>
  void for_each_brick_in(BrickKey lo, BrickKey hi, F&& f) const {
    for_each_brick_if(
        [&](std::int64_t x, std::int64_t y, std::int64_t z, std::int64_t side) {
          return x <= hi.x && y <= hi.y && z <= hi.z && x + side > lo.x && y + side > lo.y &&
                 z + side > lo.z;
        },
        f);
  }
  [[nodiscard]] MapStats stats(bool count_cells = false) const {
    return octree_detail::tree_stats<Log2B>(root_, version_, count_cells);
  }

  // Fast clustered reads: remembers the path to the last brick, like the writer does. One
  // accessor per thread; it keeps the snapshot it reads alive.
  class Accessor {
   public:
    explicit Accessor(BasicMapSnapshot snapshot) : snap_(std::move(snapshot)) {
      if (snap_.root_ != nullptr) {
        reached_ = snap_.root_->level;
        path_[static_cast<std::size_t>(reached_)] = snap_.root_;
      }
    }
    [[nodiscard]] std::uint8_t get(CellKey k) {
      const BrickKey b = Geometry::brick_of(k);
      if (valid_ && b == key_) {
        return brick_ != nullptr ? brick_->bytes()[Geometry::index_of(k)] : kUnknownCell;
      }
      brick_ = find(b);
      key_ = b;
      valid_ = true;
      return brick_ != nullptr ? brick_->bytes()[Geometry::index_of(k)] : kUnknownCell;
    }
    [[nodiscard]] const BasicMapSnapshot& snapshot() const { return snap_; }

   private:
    const octree_detail::Brick<Log2B>* find(BrickKey b) {
      using namespace octree_detail;
      const Node* root = snap_.root_;
      if (root == nullptr) return nullptr;
      if (!covers(root->level, b)) {
        reached_ = root->level;  // only the root is on the path now
        return nullptr;
      }
      // path_[l] is valid for l ≥ reached_ (the root always). Start at the lowest common
      // ancestor with the previous brick; if that lies below where the previous descent ended,
      // it does not exist, and neither does b's brick.
      int level = valid_ ? common_level(b, key_, root->level) : root->level;
      if (level < reached_) return nullptr;
      for (; level > 0; --level) {
        const Node* c = static_cast<const Inner*>(path_[static_cast<std::size_t>(level)])
                            ->child[child_index(level, b)];
        if (c == nullptr) {
          reached_ = level;
          return nullptr;
        }
        path_[static_cast<std::size_t>(level - 1)] = c;
      }
      reached_ = 0;
      return static_cast<const Brick<Log2B>*>(path_[0]);
    }

    BasicMapSnapshot snap_;
    std::array<const octree_detail::Node*, Geometry::kMaxLevel + 1> path_{};
    const octree_detail::Brick<Log2B>* brick_ = nullptr;
    BrickKey key_;
    int reached_ = 0;
    bool valid_ = false;
  };
  [[nodiscard]] Accessor accessor() const { return Accessor(*this); }

 private:
  friend class BasicOctreeMap<Log2B>;
  BasicMapSnapshot(octree_detail::Node* root, MapParams params, std::uint64_t version,
                   std::uint64_t lineage)
      : root_(root), params_(std::move(params)), version_(version), lineage_(lineage) {}

  octree_detail::Node* root_ = nullptr;  // holds one reference
  MapParams params_;
  std::uint64_t version_ = 0;
  std::uint64_t lineage_ = 0;
};

// The writable map. One thread uses it at a time; it is the single writer of its own nodes.
template <int Log2B>
class BasicOctreeMap {
 public:
  using Geometry = BrickGeometry<Log2B>;
  using Snapshot = BasicMapSnapshot<Log2B>;
  static constexpr int kBrickLog2 = Log2B;
  static constexpr int kBrickSide = Geometry::kSide;
  static constexpr int kBrickCells = Geometry::kCells;

  explicit BasicOctreeMap(MapParams params = {})
      : params_(std::move(params)), lineage_(new_map_lineage()) {}
  // A writable map that starts as the snapshot's content (O(1)); writes never reach the
  // snapshot. Its versions continue after the snapshot's.
  explicit BasicOctreeMap(const Snapshot& s)
      : root_(s.root_), params_(s.params_), version_(s.version_ + 1), lineage_(new_map_lineage()) {
    if (root_ != nullptr) octree_detail::retain(root_);
  }
  // O(1): shares every node with `o` until one of them writes.
  BasicOctreeMap(const BasicOctreeMap& o)
      : root_(o.root_), params_(o.params_), version_(o.version_), lineage_(new_map_lineage()) {
    if (root_ != nullptr) octree_detail::retain(root_);
    o.new_epoch();  // o's cached bricks are shared now: its next write to each must copy
  }
  BasicOctreeMap(BasicOctreeMap&& o) noexcept
      : root_(std::exchange(o.root_, nullptr)),
        params_(std::move(o.params_)),
        version_(o.version_),
        lineage_(o.lineage_) {
    o.new_epoch();
  }
  BasicOctreeMap& operator=(const BasicOctreeMap& o) {
    if (this != &o) *this = BasicOctreeMap(o);
    return *this;
  }
  BasicOctreeMap& operator=(BasicOctreeMap&& o) noexcept {
    if (this == &o) return *this;
    if (root_ != nullptr) octree_detail::release<Log2B>(root_);
    root_ = std::exchange(o.root_, nullptr);
    params_ = std::move(o.params_);
    version_ = o.version_;
    lineage_ = o.lineage_;
    new_epoch();
    o.new_epoch();
    return *this;
  }
  ~BasicOctreeMap() {
    if (root_ != nullptr) octree_detail::release<Log2B>(root_);
  }

  [[nodiscard]] const MapParams& params() const { return params_; }
  [[nodiscard]] double resolution() const { return params_.resolution_m; }
  [[nodiscard]] const LogOddsScale& scale() const { return params_.scale; }
  void set_anchor(std::optional<GeoAnchor> anchor) { params_.anchor = anchor; }
  // The version that writes are stamped with now.
  [[nodiscard]] std::uint64_t version() const { return version_; }
  [[nodiscard]] std::uint64_t lineage() const { return lineage_; }
  [[nodiscard]] bool empty() const { return root_ == nullptr; }

  // The cell's value; unallocated cells are unknown (128).
  [[nodiscard]] std::uint8_t get(CellKey k) const {
    const std::uint8_t* cells = brick_cells(Geometry::brick_of(k));
    return cells != nullptr ? cells[Geometry::index_of(k)] : kUnknownCell;
  }
  // The cells of brick b (kBrickCells values, x fastest, then y, then z), or nullptr where no
  // brick is allocated (every cell unknown): for readers that read many cells of one brick.
  // Valid until the next call of any non-const member.
  [[nodiscard]] const std::uint8_t* brick_cells(BrickKey b) const {
    if (const CacheEntry& e = cache_[slot(b)]; is(e, b)) [[likely]] {
      return e.brick->bytes();
    }
    if (read_epoch_ != epoch_ || !(b == read_key_)) {
      read_brick_ = octree_detail::find_brick<Log2B>(root_, b);
      read_key_ = b;
      read_epoch_ = epoch_;
    }
    return read_brick_ != nullptr ? read_brick_->bytes() : nullptr;
  }
  [[nodiscard]] double probability(CellKey k) const { return params_.scale.probability(get(k)); }

  // The log-odds update of one cell by `delta` steps, with the map's clamps. 0 does nothing.
  void update(const CellKey& k, int delta) {
    const BrickKey b = Geometry::brick_of(k);
    const CacheEntry& e = cache_[slot(b)];
    octree_detail::Brick<Log2B>* brick = e.brick;
    if (!is(e, b)) [[unlikely]] {
      if (delta == 0) return;  // allocates nothing (in a cached brick, 0 leaves the cell as it is)
      brick = write_miss(k);
    }
    octree_detail::Cell& c = brick->cells[Geometry::index_of(k)];
    c = octree_detail::Cell{apply_delta(static_cast<std::uint8_t>(c), delta, params_.scale.clamp_lo,
                                        params_.scale.clamp_hi)};
  }
  // Sets a cell outright (wall filling, loading). Setting unknown where nothing is allocated
  // allocates nothing.
  void set(CellKey k, std::uint8_t value) {
    if (value == kUnknownCell && get(k) == kUnknownCell) return;
    *cell_for_write(k) = value;
  }
  // The cell's byte, private to this map, allocating its brick if need be. Valid until the next
  // call of any non-const member.
  [[nodiscard]] std::uint8_t* cell_for_write(CellKey k) {
    return writable_brick(k)->bytes() + Geometry::index_of(k);
  }
  // A whole brick's cells for writing (loaders, bulk writers): kBrickCells bytes.
  [[nodiscard]] std::uint8_t* brick_for_write(BrickKey b) {
    if (const CacheEntry& e = cache_[slot(b)]; is(e, b)) return e.brick->bytes();
    return write_slow(b)->bytes();
  }

  // An immutable view of the map as it is now, O(1). Later writes carry a newer version and copy
  // what they touch, so the snapshot never changes.
  [[nodiscard]] Snapshot snapshot() {
    if (root_ != nullptr) octree_detail::retain(root_);
    Snapshot s(root_, params_, version_, lineage_);
    ++version_;
    new_epoch();
    return s;
  }
  // Versions are normally advanced by snapshot(); a loader restores the saved one.
  void set_version(std::uint64_t v) {
    version_ = v;
    new_epoch();
  }
  void clear() {
    if (root_ != nullptr) octree_detail::release<Log2B>(root_);
    root_ = nullptr;
    new_epoch();
  }

  template <class F>
  void for_each_brick(F&& f) const {
    octree_detail::visit_root<Log2B>(root_, 0, f);
  }
  template <class F>
  void for_each_brick_changed_since(std::uint64_t since, F&& f) const {
    octree_detail::visit_root<Log2B>(root_, since, f);
  }
  [[nodiscard]] MapStats stats(bool count_cells = false) const {
    return octree_detail::tree_stats<Log2B>(root_, version_, count_cells);
  }

 private:
  // The brick cache (see cache_ below).
  struct CacheEntry {
    std::uint64_t epoch;  // the writing map's epoch_: 0 (never a map's) or another map's is empty
    BrickKey key;
    octree_detail::Brick<Log2B>* brick;
  };
  // The cache slot of a brick: the low three bits of each coordinate, so any 8×8×8 block of
  // bricks maps without conflicts. Measured on the benchmark's survey (docs/map.md): 512 slots
  // miss on 1.8 % of updates, the 64 (4×4×4) before them on 3.3 %; a miss costs a descent from
  // the lowest common ancestor, nearly all of it waiting for the nodes' memory. (Two ways of 256
  // sets missed on 1.5 %, but their second compare cost more than the misses saved.)
  static constexpr std::size_t kCacheSlots = 512;
  [[nodiscard]] static std::size_t slot(BrickKey b) {
    return static_cast<std::size_t>((b.x & 7) | ((b.y & 7) << 3) | ((b.z & 7) << 6));
  }
  [[nodiscard]] bool is(const CacheEntry& e, BrickKey b) const {
    return ((e.epoch ^ epoch_) |
            static_cast<std::uint32_t>((e.key.x ^ b.x) | (e.key.y ^ b.y) | (e.key.z ^ b.z))) == 0;
  }
  // The brick of cell k, private to this map: the fast path of every update is one compare.
  [[nodiscard]] octree_detail::Brick<Log2B>* writable_brick(CellKey k) {
    const BrickKey b = Geometry::brick_of(k);
    if (const CacheEntry& e = cache_[slot(b)]; is(e, b)) [[likely]]
      return e.brick;
    return write_miss(k);
  }
  // Everything cached may be shared or replaced from now on: a new epoch matches no entry.
  void new_epoch() const { epoch_ = octree_detail::new_write_epoch(); }

  // Makes the root private and large enough for b.
  void prepare_root(BrickKey b) {
    using namespace octree_detail;
    const int need = required_level(b);
    if (root_ == nullptr) {
      root_ = new_inner(static_cast<std::uint8_t>(need));
      return;
    }
    if (!exclusive(root_)) {
      Node* copy = clone<Log2B>(root_);
      release<Log2B>(root_);
      root_ = copy;
    }
    while (root_->level < need) grow_root();
  }

  // A new root one level up; the old root's children become grandchildren at the same index.
  void grow_root() {
    using namespace octree_detail;
    auto* old = static_cast<Inner*>(root_);
    Inner* top = new_inner(static_cast<std::uint8_t>(old->level + 1));
    top->version = old->version;
    for (int i = 0; i < 8; ++i) {
      Node* c = old->child[i];
      if (c == nullptr) continue;
      Inner* mid = new_inner(old->level);
      mid->version = c->version;
      mid->child[i] = c;
      retain(c);
      top->child[i] = mid;
    }
    release<Log2B>(old);
    root_ = top;
  }

  // A cache miss. Out of line, and from the cell key: the fast path then keeps nothing for the
  // call.
  [[gnu::noinline]] octree_detail::Brick<Log2B>* write_miss(const CellKey& k) {
    return write_slow(Geometry::brick_of(k));
  }
  // Descends to b's brick, copying shared nodes and allocating missing ones, and stamps the path
  // with the current version. Starts from the cached path where it is still this map's own.
  octree_detail::Brick<Log2B>* write_slow(BrickKey b) {
    using namespace octree_detail;
    int level;
    if (path_epoch_ == epoch_ && covers(root_->level, b)) {
      level = common_level(b, path_key_, root_->level);
    } else {
      prepare_root(b);
      level = root_->level;
      path_[static_cast<std::size_t>(level)] = root_;
    }
    for (; level > 0; --level) {
      auto* n = static_cast<Inner*>(path_[static_cast<std::size_t>(level)]);
      n->version = version_;
      Node*& c = n->child[child_index(level, b)];
      if (c == nullptr) {
        c = level == 1 ? static_cast<Node*>(new_brick<Log2B>())
                       : static_cast<Node*>(new_inner(static_cast<std::uint8_t>(level - 1)));
      } else if (!exclusive(c)) {
        Node* copy = clone<Log2B>(c);
        release<Log2B>(c);
        c = copy;
      }
      path_[static_cast<std::size_t>(level - 1)] = c;
    }
    path_[0]->version = version_;
    path_key_ = b;
    path_epoch_ = epoch_;
    if (b == read_key_) read_epoch_ = 0;  // the read cache may hold the brick just replaced
    auto* brick = static_cast<octree_detail::Brick<Log2B>*>(path_[0]);
    cache_[slot(b)] = CacheEntry{epoch_, b, brick};
    return brick;
  }

  octree_detail::Node* root_ = nullptr;  // holds one reference
  MapParams params_;
  std::uint64_t version_ = 1;  // so that "changed since 0" is every brick
  std::uint64_t lineage_ = 0;

  // The write path: path_[l] is the node at level l on the way to brick path_key_, every one of
  // them private to this map, while path_epoch_ == epoch_. Anything that may share or replace
  // nodes (copies, snapshots, new versions, clearing) gives the map a new epoch.
  mutable std::uint64_t epoch_ = octree_detail::new_write_epoch();
  std::array<octree_detail::Node*, Geometry::kMaxLevel + 1> path_{};
  BrickKey path_key_;
  std::uint64_t path_epoch_ = 0;
  // The bricks written last, each under its map's epoch: every one private to that map while the
  // epoch lasts (each was reached through private nodes, and nothing shares a node without a new
  // epoch, which no entry matches). A slice's chords straddle brick boundaries and alternate
  // between neighbouring bricks; with a slot per brick of an 8×8×8 block that costs no descent.
  // The fast path of every get and update is one compare. One cache per thread, shared by the
  // maps written on it (entries carry their map's epoch): a copy costs no cache of its own, in
  // time or memory (a thousand particle maps), and a new epoch needs no clearing.
  static inline thread_local std::array<CacheEntry, kCacheSlots> cache_{};
  // The read cache: the brick last read (possibly shared, possibly absent = nullptr).
  mutable const octree_detail::Brick<Log2B>* read_brick_ = nullptr;
  mutable BrickKey read_key_;
  mutable std::uint64_t read_epoch_ = 0;
};

// The brick size, measured (docs/map.md, docs/benchmarks.md): 2^kDefaultBrickLog2 cells a side.
inline constexpr int kDefaultBrickLog2 = 3;
using OctreeMap = BasicOctreeMap<kDefaultBrickLog2>;
using MapSnapshot = BasicMapSnapshot<kDefaultBrickLog2>;

}  // namespace cavemap::mapping
