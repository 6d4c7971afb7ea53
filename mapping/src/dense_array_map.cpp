#include "cavemap/mapping/dense_array_map.hpp"

#include <stdexcept>

namespace cavemap::mapping {

DenseArrayMap::DenseArrayMap(MapParams params, CellKey min, CellKey size)
    : params_(std::move(params)),
      min_(min),
      size_(size),
      nx_(static_cast<std::uint32_t>(size.x > 0 ? size.x : 0)),
      ny_(static_cast<std::uint32_t>(size.y > 0 ? size.y : 0)),
      nz_(static_cast<std::uint32_t>(size.z > 0 ? size.z : 0)) {
  // Checked: a wrapped product would size the array below what index() addresses.
  unsigned long long cells = 0;
  if (__builtin_mul_overflow(static_cast<unsigned long long>(nx_), ny_, &cells) ||
      __builtin_mul_overflow(cells, static_cast<unsigned long long>(nz_), &cells) ||
      cells > cells_.max_size()) {
    throw std::length_error("DenseArrayMap: box too large");
  }
  cells_.assign(static_cast<std::size_t>(cells), kUnknownCell);
}

MapStats DenseArrayMap::stats(bool count_cells) const {
  MapStats s;
  s.bytes = cells_.size();
  if (count_cells) {
    for (const std::uint8_t c : cells_) s.known_cells += (c != kUnknownCell);
  }
  return s;
}

}  // namespace cavemap::mapping
