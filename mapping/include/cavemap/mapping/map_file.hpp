#pragma once
// Map files (`.cvm`): the map's parameters, its version and its allocated bricks, deflated, with
// CRC-32 checksums (zlib). Layout in docs/map.md; every integer little-endian.
//
//   offset size
//        0    8  magic 89 'C' 'V' 'M' 0D 0A 1A 0A (PNG's idea: detects text-mode mangling)
//        8    4  format version (1)
//       12    4  header size (104 in version 1; a reader skips what it does not know)
//       16    8  resolution, m (f64)
//       24    8  log-odds step, nat (f64)
//       32    1  clamp low   33 1 clamp high   34 1 brick log2   35 1 flags (bit 0: anchor)
//       36    4  zero
//       40   24  anchor latitude, longitude (deg), height (m) (f64 each; 0 without an anchor)
//       64    8  map version
//       72    8  brick count
//       80    8  payload size, inflated
//       88    8  payload size, as stored
//       96    4  compression (0 none, 1 zlib deflate)
//      100    4  CRC-32 of bytes 0..99
//      104       payload: per brick, x y z (i32 brick coordinates) then 2^(3·log2) cells
//      end-4  4  CRC-32 of everything before it
//
// Bricks are stored in the octree's traversal order (brick_order_less), which makes the file a
// deterministic function of the map and lets the reader refuse a repeated brick in O(1).
//
// Reading checks everything before it trusts anything: truncation, the magic, the version, both
// checksums, every field's range, the brick order, and that the payload holds exactly the bricks
// it claims.
// Memory is bounded by the bricks actually decoded (and by MapLoadLimits), never by a count read
// from the file.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/dense_array_map.hpp"
#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping {

inline constexpr std::array<std::uint8_t, 8> kMapFileMagic = {0x89, 'C',  'V',  'M',
                                                              0x0D, 0x0A, 0x1A, 0x0A};
inline constexpr std::uint32_t kMapFileFormatVersion = 1;
inline constexpr std::size_t kMapFileHeaderSize = 104;

struct MapFileHeader {
  MapParams params;
  std::uint64_t version = 0;
  int brick_log2 = 0;
  std::uint64_t bricks = 0;
};

struct MapLoadLimits {
  std::uint64_t max_cells = std::uint64_t{1} << 36;  // 64 Gi cells: more than any machine holds
};

// Builds a file in memory, brick by brick.
class MapFileEncoder {
 public:
  MapFileEncoder(const MapParams& params, std::uint64_t version, int brick_log2,
                 bool compress = true);
  ~MapFileEncoder();
  MapFileEncoder(const MapFileEncoder&) = delete;
  MapFileEncoder& operator=(const MapFileEncoder&) = delete;

  // `cells` holds 2^(3·brick_log2) bytes.
  void add_brick(BrickKey key, const std::uint8_t* cells);
  // The whole file. The encoder is spent afterwards.
  [[nodiscard]] std::vector<std::uint8_t> finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Checks a file in memory and decodes its bricks one at a time.
class MapFileDecoder {
 public:
  [[nodiscard]] static tl::expected<MapFileDecoder, std::string> open(
      std::span<const std::uint8_t> file, MapLoadLimits limits = {});
  MapFileDecoder(MapFileDecoder&&) noexcept;
  MapFileDecoder& operator=(MapFileDecoder&&) noexcept;
  ~MapFileDecoder();

  [[nodiscard]] const MapFileHeader& header() const;
  [[nodiscard]] std::size_t brick_cells() const;
  // The next brick into `cells` (brick_cells() bytes): true, or false after the last one.
  [[nodiscard]] tl::expected<bool, std::string> next(BrickKey& key, std::uint8_t* cells);

 private:
  struct Impl;
  explicit MapFileDecoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The whole file; errors name the path and the reason.
[[nodiscard]] tl::expected<std::vector<std::uint8_t>, std::string> read_file_bytes(
    const std::filesystem::path& path);
// Writes `path` so that it is either the old file or the new one, never a torn mix: a temporary
// beside it, fsync, rename over, fsync the directory.
[[nodiscard]] tl::expected<void, std::string> write_file_atomically(
    const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
// Only the header (checked, including both checksums): what a file holds without loading it.
[[nodiscard]] tl::expected<MapFileHeader, std::string> read_map_header(
    const std::filesystem::path& path);

// --- Octree maps -------------------------------------------------------------------------------

template <int Log2B>
[[nodiscard]] std::vector<std::uint8_t> encode_map(const BasicMapSnapshot<Log2B>& map) {
  MapFileEncoder enc(map.params(), map.version(), Log2B);
  map.for_each_brick([&](const BrickView<Log2B>& b) { enc.add_brick(b.key, b.cells); });
  return enc.finish();
}

// Decodes into a map of any brick size (bricks of another size are re-cut cell by cell). The
// map continues at the file's version + 1, so later writes count as changes since the file.
template <int Log2B>
[[nodiscard]] tl::expected<BasicOctreeMap<Log2B>, std::string> decode_map(
    std::span<const std::uint8_t> file, MapLoadLimits limits = {}) {
  auto dec = MapFileDecoder::open(file, limits);
  if (!dec) return tl::unexpected(dec.error());
  const MapFileHeader& h = dec->header();
  BasicOctreeMap<Log2B> map(h.params);
  std::vector<std::uint8_t> cells(dec->brick_cells());
  BrickKey key;
  const int side = 1 << h.brick_log2;
  while (true) {
    auto more = dec->next(key, cells.data());
    if (!more) return tl::unexpected(more.error());
    if (!*more) break;
    if (h.brick_log2 == Log2B) {
      std::uint8_t* dst = map.brick_for_write(key);
      std::copy(cells.begin(), cells.end(), dst);
      continue;
    }
    const CellKey origin{
        static_cast<std::int32_t>(static_cast<std::uint32_t>(key.x) << h.brick_log2),
        static_cast<std::int32_t>(static_cast<std::uint32_t>(key.y) << h.brick_log2),
        static_cast<std::int32_t>(static_cast<std::uint32_t>(key.z) << h.brick_log2)};
    std::size_t i = 0;
    for (int z = 0; z < side; ++z) {
      for (int y = 0; y < side; ++y) {
        for (int x = 0; x < side; ++x, ++i) {
          if (cells[i] != kUnknownCell) {
            *map.cell_for_write(CellKey{origin.x + x, origin.y + y, origin.z + z}) = cells[i];
          }
        }
      }
    }
  }
  map.set_version(h.version + 1);
  return map;
}

template <int Log2B>
[[nodiscard]] tl::expected<void, std::string> save_map(const BasicMapSnapshot<Log2B>& map,
                                                       const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = encode_map(map);
  return write_file_atomically(path, bytes);
}

template <int Log2B>
[[nodiscard]] tl::expected<BasicOctreeMap<Log2B>, std::string> load_map(
    const std::filesystem::path& path, MapLoadLimits limits = {}) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return tl::unexpected(bytes.error());
  auto map = decode_map<Log2B>(*bytes, limits);
  if (!map) return tl::unexpected(path.string() + ": " + map.error());
  return map;
}

// --- The dense array baseline ------------------------------------------------------------------

// Written as bricks of 2^kDefaultBrickLog2 cells, so an array map file loads as an octree too.
[[nodiscard]] std::vector<std::uint8_t> encode_map(const DenseArrayMap& map);
// Loads into an array exactly covering the file's bricks.
[[nodiscard]] tl::expected<DenseArrayMap, std::string> decode_dense_map(
    std::span<const std::uint8_t> file, MapLoadLimits limits = {});

}  // namespace cavemap::mapping
