// Map files must load or fail with a one-line reason: never a crash, a hang or an allocation the
// bytes do not pay for. The checksums stop almost every random input at the door, so each input
// is also tried with its checksums made right, which takes the fuzzer through every field check,
// the brick order check and the inflater.
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "cavemap/mapping/map_file.hpp"

namespace {

void expect_clean(const tl::expected<void, std::string>& r) {
  if (!r && r.error().empty()) __builtin_trap();  // every error says what was wrong
}

template <class T>
tl::expected<void, std::string> outcome(const tl::expected<T, std::string>& r) {
  if (r) return {};
  return tl::unexpected(r.error());
}

void try_all(std::span<const std::uint8_t> bytes) {
  cavemap::mapping::MapLoadLimits limits;
  limits.max_cells = std::uint64_t{1} << 22;  // 4 Mi cells: the fuzzer's memory, not the file's
  expect_clean(outcome(cavemap::mapping::decode_map<3>(bytes, limits)));
  expect_clean(outcome(cavemap::mapping::decode_map<4>(bytes, limits)));
  expect_clean(outcome(cavemap::mapping::decode_dense_map(bytes, limits)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try_all({data, size});
  if (size >= cavemap::mapping::kMapFileHeaderSize + 4) {
    std::vector<std::uint8_t> f(data, data + size);
    const auto h = static_cast<std::uint32_t>(::crc32_z(0, f.data(), 100));
    std::memcpy(f.data() + 100, &h, 4);
    const auto c = static_cast<std::uint32_t>(::crc32_z(0, f.data(), f.size() - 4));
    std::memcpy(f.data() + f.size() - 4, &c, 4);
    try_all(f);
  }
  return 0;
}
