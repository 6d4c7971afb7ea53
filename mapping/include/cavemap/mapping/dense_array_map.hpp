#pragma once
// The thesis's baseline (§2.3.1): one flat array of 8-bit cells over a fixed box, with the same
// cell interface as the octree (get, update, set, probability). For tests and benchmarks.
//
// Every cell of the box costs a byte whether it is ever seen or not, and a copy copies all of
// them. Cells outside the box read as unknown; writes there are counted and dropped.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/map_params.hpp"

namespace cavemap::mapping {

class DenseArrayMap {
 public:
  // The box is [min, min + size) in cells. Throws std::length_error if it does not fit in memory.
  DenseArrayMap(MapParams params, CellKey min, CellKey size);

  [[nodiscard]] const MapParams& params() const { return params_; }
  [[nodiscard]] double resolution() const { return params_.resolution_m; }
  [[nodiscard]] const LogOddsScale& scale() const { return params_.scale; }
  [[nodiscard]] CellKey min() const { return min_; }
  [[nodiscard]] CellKey size() const { return size_; }
  [[nodiscard]] bool contains(CellKey k) const { return index(k) != kOutside; }

  [[nodiscard]] std::uint8_t get(CellKey k) const {
    const std::size_t i = index(k);
    return i != kOutside ? cells_[i] : kUnknownCell;
  }
  [[nodiscard]] double probability(CellKey k) const { return params_.scale.probability(get(k)); }
  void update(CellKey k, int delta) {
    if (delta == 0) return;
    const std::size_t i = index(k);
    if (i == kOutside) {
      ++outside_writes_;
      return;
    }
    cells_[i] = apply_delta(cells_[i], delta, params_.scale.clamp_lo, params_.scale.clamp_hi);
  }
  void set(CellKey k, std::uint8_t value) {
    const std::size_t i = index(k);
    if (i == kOutside) {
      ++outside_writes_;
      return;
    }
    cells_[i] = value;
  }
  // Writes dropped because they fell outside the box.
  [[nodiscard]] std::uint64_t outside_writes() const { return outside_writes_; }

  // f(CellKey, value) for every cell that is not unknown, x fastest.
  template <class F>
  void for_each_known_cell(F&& f) const {
    std::size_t i = 0;
    for (std::int32_t z = 0; z < size_.z; ++z) {
      for (std::int32_t y = 0; y < size_.y; ++y) {
        for (std::int32_t x = 0; x < size_.x; ++x, ++i) {
          if (cells_[i] != kUnknownCell) f(CellKey{min_.x + x, min_.y + y, min_.z + z}, cells_[i]);
        }
      }
    }
  }
  [[nodiscard]] MapStats stats(bool count_cells = false) const;

 private:
  static constexpr std::size_t kOutside = static_cast<std::size_t>(-1);
  [[nodiscard]] std::size_t index(CellKey k) const {
    // Unsigned differences: a key below min wraps to a huge value and fails the bound.
    const std::uint32_t dx = static_cast<std::uint32_t>(k.x) - static_cast<std::uint32_t>(min_.x);
    const std::uint32_t dy = static_cast<std::uint32_t>(k.y) - static_cast<std::uint32_t>(min_.y);
    const std::uint32_t dz = static_cast<std::uint32_t>(k.z) - static_cast<std::uint32_t>(min_.z);
    if (dx >= nx_ || dy >= ny_ || dz >= nz_) return kOutside;
    return (static_cast<std::size_t>(dz) * ny_ + dy) * nx_ + dx;
  }

  MapParams params_;
  CellKey min_, size_;
  std::uint32_t nx_, ny_, nz_;
  std::vector<std::uint8_t> cells_;
  std::uint64_t outside_writes_ = 0;
};

}  // namespace cavemap::mapping
