#include "cavemap/viewer/page_frames.hpp"

#include <array>
#include <bit>
#include <cstring>

namespace cavemap::viewer {
namespace {

constexpr int kCells = mapping::MapSnapshot::Geometry::kCells;
constexpr std::size_t kMaskBytes = kCells / 8;

// Little-endian appends (the page reads them with DataView(..., true)).
template <class T>
void put(std::string& out, T value) {
  static_assert(std::endian::native == std::endian::little, "the frames are little-endian");
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  out.append(raw, sizeof(T));
}

void put_brick(std::string& out, const mapping::BrickView<3>& b, std::uint16_t n) {
  put<std::int32_t>(out, b.key.x);
  put<std::int32_t>(out, b.key.y);
  put<std::int32_t>(out, b.key.z);
  put<std::uint16_t>(out, n);
  // Both carry the n values; a bitmask (64 bytes) beats n u16 indices above 32 cells.
  const bool mask = kMaskBytes < 2u * n;
  put<std::uint8_t>(out, mask ? 1 : 0);
  put<std::uint8_t>(out, 0);
  if (mask) {
    std::array<std::uint8_t, kMaskBytes> bits{};
    for (int i = 0; i < kCells; ++i) {
      if (b.cells[i] > mapping::kUnknownCell) {
        bits[static_cast<std::size_t>(i / 8)] |= static_cast<std::uint8_t>(1u << (i % 8));
      }
    }
    out.append(reinterpret_cast<const char*>(bits.data()), bits.size());
  } else {
    for (int i = 0; i < kCells; ++i) {
      if (b.cells[i] > mapping::kUnknownCell)
        put<std::uint16_t>(out, static_cast<std::uint16_t>(i));
    }
  }
  for (int i = 0; i < kCells; ++i) {
    if (b.cells[i] > mapping::kUnknownCell) out.push_back(static_cast<char>(b.cells[i]));
  }
}

}  // namespace

BrickPage encode_brick_page(const mapping::MapSnapshot& snap, const BrickPageRequest& request) {
  BrickPage page;
  std::string& out = page.bytes;
  out.reserve(kFrameHeaderBytes + 64 * 1024);
  out.resize(kFrameHeaderBytes);
  snap.for_each_brick_changed_since(request.since, [&](const mapping::BrickView<3>& b) {
    if (!page.complete) return;
    if (request.after && !mapping::brick_order_less(*request.after, b.key)) return;
    if (page.bricks == request.max_bricks ||
        out.size() + kBrickHeaderBytes + kMaskBytes + kCells > request.max_bytes) {
      page.complete = false;
      return;
    }
    int n = 0;
    for (int i = 0; i < kCells; ++i) n += b.cells[i] > mapping::kUnknownCell ? 1 : 0;
    put_brick(out, b, static_cast<std::uint16_t>(n));
    page.cells += static_cast<std::size_t>(n);
    ++page.bricks;
    page.last = b.key;
  });
  std::string header;
  put<std::uint8_t>(header, static_cast<std::uint8_t>(FrameKind::bricks));
  put<std::uint8_t>(header, static_cast<std::uint8_t>((request.reset ? kFlagReset : 0) |
                                                      (page.complete ? kFlagComplete : 0)));
  put<std::uint8_t>(header, static_cast<std::uint8_t>(request.layer));
  put<std::uint8_t>(header, 0);
  put<std::uint32_t>(header, static_cast<std::uint32_t>(page.bricks));
  put<double>(header, static_cast<double>(snap.version()));
  out.replace(0, kFrameHeaderBytes, header);
  return page;
}

std::string encode_slice_frame(const mapping::Slice& slice, const nlohmann::json& header) {
  const std::string text = header.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(8 + text.size() + slice.cells.size());
  put<std::uint8_t>(out, static_cast<std::uint8_t>(FrameKind::slice));
  out.append(3, '\0');
  put<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()));
  out += text;
  out.append(reinterpret_cast<const char*>(slice.cells.data()), slice.cells.size());
  return out;
}

}  // namespace cavemap::viewer
