#include "cavemap/mapping/map_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <tuple>

#include <fmt/format.h>
#include <zlib.h>

namespace cavemap::mapping {
namespace {

static_assert(std::endian::native == std::endian::little,
              "map files are little-endian; a big-endian port needs byte swaps here");

constexpr std::size_t kCrcOffset = 100;
constexpr std::size_t kTrailerSize = 4;
constexpr std::size_t kKeyBytes = 12;

void put_u32(std::uint8_t* p, std::uint32_t v) {
  std::memcpy(p, &v, 4);
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  std::memcpy(p, &v, 8);
}
void put_f64(std::uint8_t* p, double v) {
  std::memcpy(p, &v, 8);
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
double get_f64(const std::uint8_t* p) {
  double v;
  std::memcpy(&v, p, 8);
  return v;
}
std::int32_t get_i32(const std::uint8_t* p) {
  std::int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::uint32_t crc32_of(const std::uint8_t* data, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32_z(0L, data, n));
}

std::size_t cells_of(int brick_log2) {
  return std::size_t{1} << (3 * brick_log2);
}

}  // namespace

// --- Encoder -----------------------------------------------------------------------------------

struct MapFileEncoder::Impl {
  MapParams params;
  std::uint64_t version;
  int brick_log2;
  bool compress;
  std::uint64_t bricks = 0;
  std::uint64_t raw_bytes = 0;
  std::vector<std::uint8_t> out;  // header space, then the payload as it is produced
  z_stream z{};

  void deflate_some(const std::uint8_t* data, std::size_t n, int flush) {
    z.next_in = const_cast<Bytef*>(data);  // zlib's API is not const-correct; it does not write
    z.avail_in = static_cast<uInt>(n);
    do {
      std::uint8_t chunk[16384];
      z.next_out = chunk;
      z.avail_out = sizeof chunk;
      ::deflate(&z, flush);
      out.insert(out.end(), chunk, chunk + (sizeof chunk - z.avail_out));
    } while (z.avail_out == 0);
  }
};

MapFileEncoder::MapFileEncoder(const MapParams& params, std::uint64_t version, int brick_log2,
                               bool compress)
    : impl_(std::make_unique<Impl>()) {
  impl_->params = params;
  impl_->version = version;
  impl_->brick_log2 = brick_log2;
  impl_->compress = compress;
  impl_->out.resize(kMapFileHeaderSize);
  if (compress) {
    // Level 1: maps are mostly long runs of a few values; the fastest level gets most of the
    // gain and keeps a periodic save of a large map short (docs/map.md has the figures).
    ::deflateInit(&impl_->z, Z_BEST_SPEED);
  }
}

MapFileEncoder::~MapFileEncoder() {
  if (impl_ && impl_->compress) ::deflateEnd(&impl_->z);
}

void MapFileEncoder::add_brick(BrickKey key, const std::uint8_t* cells) {
  Impl& m = *impl_;
  std::uint8_t k[kKeyBytes];
  std::memcpy(k, &key.x, 4);
  std::memcpy(k + 4, &key.y, 4);
  std::memcpy(k + 8, &key.z, 4);
  const std::size_t n = cells_of(m.brick_log2);
  if (m.compress) {
    m.deflate_some(k, kKeyBytes, Z_NO_FLUSH);
    m.deflate_some(cells, n, Z_NO_FLUSH);
  } else {
    m.out.insert(m.out.end(), k, k + kKeyBytes);
    m.out.insert(m.out.end(), cells, cells + n);
  }
  ++m.bricks;
  m.raw_bytes += kKeyBytes + n;
}

std::vector<std::uint8_t> MapFileEncoder::finish() {
  Impl& m = *impl_;
  if (m.compress) m.deflate_some(nullptr, 0, Z_FINISH);
  std::uint8_t* h = m.out.data();
  std::copy(kMapFileMagic.begin(), kMapFileMagic.end(), h);
  put_u32(h + 8, kMapFileFormatVersion);
  put_u32(h + 12, static_cast<std::uint32_t>(kMapFileHeaderSize));
  put_f64(h + 16, m.params.resolution_m);
  put_f64(h + 24, m.params.scale.step);
  h[32] = m.params.scale.clamp_lo;
  h[33] = m.params.scale.clamp_hi;
  h[34] = static_cast<std::uint8_t>(m.brick_log2);
  h[35] = m.params.anchor ? 1 : 0;
  put_u32(h + 36, 0);
  const GeoAnchor a = m.params.anchor.value_or(GeoAnchor{});
  put_f64(h + 40, a.lat_deg);
  put_f64(h + 48, a.lon_deg);
  put_f64(h + 56, a.height_m);
  put_u64(h + 64, m.version);
  put_u64(h + 72, m.bricks);
  put_u64(h + 80, m.raw_bytes);
  put_u64(h + 88, m.out.size() - kMapFileHeaderSize);
  put_u32(h + 96, m.compress ? 1 : 0);
  put_u32(h + kCrcOffset, crc32_of(h, kCrcOffset));
  const std::uint32_t crc = crc32_of(m.out.data(), m.out.size());
  std::uint8_t t[4];
  put_u32(t, crc);
  m.out.insert(m.out.end(), t, t + 4);
  return std::move(m.out);
}

// --- Decoder -----------------------------------------------------------------------------------

struct MapFileDecoder::Impl {
  MapFileHeader header;
  std::span<const std::uint8_t> payload;
  bool compressed = false;
  std::size_t offset = 0;  // into payload, when stored uncompressed
  z_stream z{};
  bool z_open = false;
  std::uint64_t decoded = 0;
  bool has_last = false;
  BrickKey last;

  ~Impl() {
    if (z_open) ::inflateEnd(&z);
  }

  // Exactly n bytes of the inflated payload, or an error.
  tl::expected<void, std::string> read(std::uint8_t* dst, std::size_t n) {
    if (!compressed) {
      if (payload.size() - offset < n) return tl::unexpected(std::string("payload truncated"));
      std::memcpy(dst, payload.data() + offset, n);
      offset += n;
      return {};
    }
    z.next_out = dst;
    z.avail_out = static_cast<uInt>(n);
    while (z.avail_out > 0) {
      const int rc = ::inflate(&z, Z_NO_FLUSH);
      if (rc == Z_STREAM_END && z.avail_out > 0) {
        return tl::unexpected(std::string("payload ends early"));
      }
      if (rc == Z_BUF_ERROR) return tl::unexpected(std::string("payload truncated"));
      if (rc != Z_OK && rc != Z_STREAM_END) {
        return tl::unexpected(
            fmt::format("payload does not inflate: {}", z.msg != nullptr ? z.msg : "zlib error"));
      }
      if (rc == Z_OK && z.avail_in == 0 && z.avail_out > 0) {
        return tl::unexpected(std::string("payload truncated"));
      }
    }
    return {};
  }

  tl::expected<void, std::string> check_end() {
    if (!compressed) {
      if (offset != payload.size()) {
        return tl::unexpected(
            fmt::format("{} bytes after the last brick", payload.size() - offset));
      }
      return {};
    }
    std::uint8_t extra;
    z.next_out = &extra;
    z.avail_out = 1;
    const int rc = ::inflate(&z, Z_FINISH);
    if (rc != Z_STREAM_END || z.avail_out == 0 || z.avail_in != 0) {
      return tl::unexpected(std::string("payload holds more than the bricks it declares"));
    }
    return {};
  }
};

MapFileDecoder::MapFileDecoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MapFileDecoder::MapFileDecoder(MapFileDecoder&&) noexcept = default;
MapFileDecoder& MapFileDecoder::operator=(MapFileDecoder&&) noexcept = default;
MapFileDecoder::~MapFileDecoder() = default;

const MapFileHeader& MapFileDecoder::header() const {
  return impl_->header;
}

std::size_t MapFileDecoder::brick_cells() const {
  return cells_of(impl_->header.brick_log2);
}

namespace {

struct ParsedHeader {
  MapFileHeader header;
  std::uint64_t header_size = 0;
  std::uint64_t stored_size = 0;
  std::uint64_t raw_size = 0;
  bool compressed = false;
};

// Checks the fixed header: enough bytes, magic, version, header checksum, every field. Needs only
// the first kMapFileHeaderSize bytes and the file's total size.
tl::expected<ParsedHeader, std::string> parse_header(std::span<const std::uint8_t> head,
                                                     std::uint64_t file_size,
                                                     const MapLoadLimits& limits) {
  using tl::unexpected;
  const std::size_t minimum = kMapFileHeaderSize + kTrailerSize;
  const std::size_t magic_bytes = std::min(head.size(), kMapFileMagic.size());
  if (!std::equal(kMapFileMagic.begin(), kMapFileMagic.begin() + magic_bytes, head.begin())) {
    return unexpected(std::string("not a cavemap map file (bad magic)"));
  }
  if (file_size < minimum || head.size() < kMapFileHeaderSize) {
    return unexpected(
        fmt::format("truncated: {} bytes, a map file has at least {}", file_size, minimum));
  }
  const std::uint8_t* h = head.data();
  const std::uint32_t format = get_u32(h + 8);
  if (format != kMapFileFormatVersion) {
    return unexpected(fmt::format("unsupported map file version {} (this build reads {})", format,
                                  kMapFileFormatVersion));
  }
  if (crc32_of(h, kCrcOffset) != get_u32(h + kCrcOffset)) {
    return unexpected(std::string("header checksum mismatch: the file is corrupt"));
  }
  ParsedHeader p;
  p.header_size = get_u32(h + 12);
  if (p.header_size < kMapFileHeaderSize || p.header_size > file_size - kTrailerSize) {
    return unexpected(fmt::format("header size {} is impossible", p.header_size));
  }
  MapFileHeader& m = p.header;
  m.params.resolution_m = get_f64(h + 16);
  m.params.scale.step = get_f64(h + 24);
  m.params.scale.clamp_lo = h[32];
  m.params.scale.clamp_hi = h[33];
  m.brick_log2 = h[34];
  const std::uint8_t flags = h[35];
  if (flags & 1) m.params.anchor = GeoAnchor{get_f64(h + 40), get_f64(h + 48), get_f64(h + 56)};
  m.version = get_u64(h + 64);
  m.bricks = get_u64(h + 72);
  p.raw_size = get_u64(h + 80);
  p.stored_size = get_u64(h + 88);
  const std::uint32_t compression = get_u32(h + 96);

  if (!(m.params.resolution_m > 0.0 && std::isfinite(m.params.resolution_m))) {
    return unexpected(fmt::format("resolution {} m is not positive", m.params.resolution_m));
  }
  if (!(m.params.scale.step > 0.0 && std::isfinite(m.params.scale.step))) {
    return unexpected(fmt::format("log-odds step {} is not positive", m.params.scale.step));
  }
  if (m.params.scale.clamp_lo > kUnknownCell || m.params.scale.clamp_hi < kUnknownCell) {
    return unexpected(fmt::format("clamps {}..{} do not contain unknown (128)",
                                  m.params.scale.clamp_lo, m.params.scale.clamp_hi));
  }
  if (m.brick_log2 < 1 || m.brick_log2 > 6) {
    return unexpected(fmt::format("brick size 2^{} is not supported (2^1..2^6)", m.brick_log2));
  }
  if ((flags & ~1U) != 0) return unexpected(fmt::format("unknown flags 0x{:02x}", flags));
  if (m.params.anchor) {
    const GeoAnchor& a = *m.params.anchor;
    if (!(a.lat_deg >= -90.0 && a.lat_deg <= 90.0 && a.lon_deg >= -180.0 && a.lon_deg <= 180.0 &&
          std::isfinite(a.height_m))) {
      return unexpected(fmt::format("geodetic anchor ({}, {}, {}) is not a position", a.lat_deg,
                                    a.lon_deg, a.height_m));
    }
  }
  if (compression > 1) return unexpected(fmt::format("unknown compression {}", compression));
  p.compressed = compression == 1;
  const std::uint64_t expected = p.header_size + p.stored_size + kTrailerSize;
  if (p.stored_size > file_size || expected > file_size) {
    return unexpected(fmt::format("truncated: {} bytes, the header promises {}", file_size,
                                  p.header_size + p.stored_size + kTrailerSize));
  }
  if (expected < file_size) {
    return unexpected(fmt::format("{} bytes after the end of the map", file_size - expected));
  }
  const std::uint64_t cells = cells_of(m.brick_log2);
  if (m.bricks > limits.max_cells / cells) {
    return unexpected(fmt::format("{} bricks of {} cells exceed the load limit of {} cells",
                                  m.bricks, cells, limits.max_cells));
  }
  if (p.raw_size != m.bricks * (kKeyBytes + cells)) {
    return unexpected(fmt::format("payload size {} does not hold {} bricks", p.raw_size, m.bricks));
  }
  if (!p.compressed && p.stored_size != p.raw_size) {
    return unexpected(
        fmt::format("stored payload size {} differs from its size {}", p.stored_size, p.raw_size));
  }
  return p;
}

}  // namespace

tl::expected<MapFileDecoder, std::string> MapFileDecoder::open(std::span<const std::uint8_t> file,
                                                               MapLoadLimits limits) {
  auto parsed =
      parse_header(file.first(std::min(file.size(), kMapFileHeaderSize)), file.size(), limits);
  if (!parsed) return tl::unexpected(parsed.error());
  const std::size_t body = file.size() - kTrailerSize;
  if (crc32_of(file.data(), body) != get_u32(file.data() + body)) {
    return tl::unexpected(std::string("checksum mismatch: the file is corrupt"));
  }
  auto impl = std::make_unique<Impl>();
  impl->header = parsed->header;
  impl->compressed = parsed->compressed;
  impl->payload = file.subspan(parsed->header_size, parsed->stored_size);
  if (impl->compressed) {
    if (::inflateInit(&impl->z) != Z_OK) return tl::unexpected(std::string("zlib: out of memory"));
    impl->z_open = true;
    impl->z.next_in = const_cast<Bytef*>(impl->payload.data());  // zlib does not write input
    impl->z.avail_in = static_cast<uInt>(impl->payload.size());
    if (impl->payload.size() != impl->z.avail_in) {
      return tl::unexpected(std::string("payload larger than 4 GiB compressed is not supported"));
    }
  }
  return MapFileDecoder(std::move(impl));
}

tl::expected<bool, std::string> MapFileDecoder::next(BrickKey& key, std::uint8_t* cells) {
  Impl& m = *impl_;
  if (m.decoded == m.header.bricks) {
    if (auto end = m.check_end(); !end) return tl::unexpected(end.error());
    return false;
  }
  std::uint8_t k[kKeyBytes];
  if (auto r = m.read(k, kKeyBytes); !r) return tl::unexpected(r.error());
  key = {get_i32(k), get_i32(k + 4), get_i32(k + 8)};
  // The brick's first cell must be a 32-bit cell key.
  const int spare = 31 - m.header.brick_log2;
  const auto fits = [spare](std::int32_t v) { return (v >> spare) == 0 || (v >> spare) == -1; };
  if (!fits(key.x) || !fits(key.y) || !fits(key.z)) {
    return tl::unexpected(fmt::format("brick {} ({}, {}, {}) lies outside the cell key range",
                                      m.decoded, key.x, key.y, key.z));
  }
  if (m.has_last && !brick_order_less(m.last, key)) {
    return tl::unexpected(fmt::format("brick {} ({}, {}, {}) is out of order or repeated",
                                      m.decoded, key.x, key.y, key.z));
  }
  if (auto r = m.read(cells, cells_of(m.header.brick_log2)); !r) {
    return tl::unexpected(r.error());
  }
  m.last = key;
  m.has_last = true;
  ++m.decoded;
  return true;
}

// --- Files -------------------------------------------------------------------------------------

tl::expected<std::vector<std::uint8_t>, std::string> read_file_bytes(
    const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return tl::unexpected(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  std::vector<std::uint8_t> bytes;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) return tl::unexpected(fmt::format("{}: cannot read", path.string()));
  in.seekg(0, std::ios::beg);
  bytes.resize(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (!in) return tl::unexpected(fmt::format("{}: read error", path.string()));
  return bytes;
}

tl::expected<void, std::string> write_file_atomically(const std::filesystem::path& path,
                                                      std::span<const std::uint8_t> bytes) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const auto fail = [&](std::string_view what) {
    const std::string message = fmt::format("{}: {}: {}", tmp.string(), what, std::strerror(errno));
    ::unlink(tmp.c_str());
    return tl::unexpected(message);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) return fail("cannot create");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      errno = saved;
      return fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    return fail("fsync failed");
  }
  if (::close(fd) != 0) return fail("close failed");
  if (::rename(tmp.c_str(), path.c_str()) != 0) return fail("cannot rename into place");
  // The rename itself must reach the disk, or a power cut could bring back the old name.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

tl::expected<MapFileHeader, std::string> read_map_header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return tl::unexpected(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  in.seekg(0, std::ios::beg);
  std::array<std::uint8_t, kMapFileHeaderSize> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  const auto got = static_cast<std::size_t>(in.gcount());
  auto parsed = parse_header(std::span<const std::uint8_t>(head.data(), got),
                             static_cast<std::uint64_t>(std::max<std::streamoff>(size, 0)), {});
  if (!parsed) return tl::unexpected(fmt::format("{}: {}", path.string(), parsed.error()));
  return parsed->header;
}

// --- The dense array ---------------------------------------------------------------------------

std::vector<std::uint8_t> encode_map(const DenseArrayMap& map) {
  using Geometry = BrickGeometry<kDefaultBrickLog2>;
  // Cut the box into the octree's bricks, keeping those with any known cell, in file order.
  std::map<std::tuple<std::int32_t, std::int32_t, std::int32_t>, bool> seen;
  std::vector<BrickKey> keys;
  map.for_each_known_cell([&](CellKey k, std::uint8_t) {
    const BrickKey b = Geometry::brick_of(k);
    if (seen.emplace(std::make_tuple(b.x, b.y, b.z), true).second) keys.push_back(b);
  });
  std::sort(keys.begin(), keys.end(), brick_order_less);
  MapFileEncoder enc(map.params(), 1, kDefaultBrickLog2);
  std::vector<std::uint8_t> cells(Geometry::kCells);
  for (const BrickKey b : keys) {
    for (int i = 0; i < Geometry::kCells; ++i) {
      cells[static_cast<std::size_t>(i)] = map.get(Geometry::cell_at(b, i));
    }
    enc.add_brick(b, cells.data());
  }
  return enc.finish();
}

tl::expected<DenseArrayMap, std::string> decode_dense_map(std::span<const std::uint8_t> file,
                                                          MapLoadLimits limits) {
  // Two passes over the bricks: the first finds the box, the second fills it.
  auto first = MapFileDecoder::open(file, limits);
  if (!first) return tl::unexpected(first.error());
  const MapFileHeader h = first->header();
  const int side = 1 << h.brick_log2;
  std::vector<std::uint8_t> cells(first->brick_cells());
  std::int64_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool any = false;
  BrickKey key;
  while (true) {
    auto more = first->next(key, cells.data());
    if (!more) return tl::unexpected(more.error());
    if (!*more) break;
    const std::int64_t c[3] = {std::int64_t{key.x} * side, std::int64_t{key.y} * side,
                               std::int64_t{key.z} * side};
    for (int a = 0; a < 3; ++a) {
      lo[a] = any ? std::min(lo[a], c[a]) : c[a];
      hi[a] = any ? std::max(hi[a], c[a] + side) : c[a] + side;
    }
    any = true;
  }
  // The sides' product in doubles: three sides of up to 2^31 cells overflow 64 bits, and a
  // wrapped product would pass the limit with an array far smaller than its sides.
  const double box = static_cast<double>(hi[0] - lo[0]) * static_cast<double>(hi[1] - lo[1]) *
                     static_cast<double>(hi[2] - lo[2]);
  constexpr std::int64_t kMaxSide = std::numeric_limits<std::int32_t>::max();
  if (hi[0] - lo[0] > kMaxSide || hi[1] - lo[1] > kMaxSide || hi[2] - lo[2] > kMaxSide ||
      box > static_cast<double>(limits.max_cells)) {
    return tl::unexpected(fmt::format("an array over the map's box would need {:.0f} cells", box));
  }
  DenseArrayMap map(
      h.params,
      CellKey{static_cast<std::int32_t>(lo[0]), static_cast<std::int32_t>(lo[1]),
              static_cast<std::int32_t>(lo[2])},
      CellKey{static_cast<std::int32_t>(hi[0] - lo[0]), static_cast<std::int32_t>(hi[1] - lo[1]),
              static_cast<std::int32_t>(hi[2] - lo[2])});
  auto second = MapFileDecoder::open(file, limits);
  if (!second) return tl::unexpected(second.error());
  while (true) {
    auto more = second->next(key, cells.data());
    if (!more) return tl::unexpected(more.error());
    if (!*more) break;
    std::size_t i = 0;
    for (int z = 0; z < side; ++z) {
      for (int y = 0; y < side; ++y) {
        for (int x = 0; x < side; ++x, ++i) {
          map.set(CellKey{key.x * side + x, key.y * side + y, key.z * side + z}, cells[i]);
        }
      }
    }
  }
  return map;
}

}  // namespace cavemap::mapping
