#pragma once
// A file mapped read-only into memory, for the log tools: the MCAP reader works on one byte
// view of the whole file, and the kernel pages it in as the scan goes.

#include <filesystem>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"

namespace cavemap::tools {

class MappedFile {
 public:
  static tl::expected<MappedFile, std::string> open(const std::filesystem::path& path);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&&) = delete;
  MappedFile(const MappedFile&) = delete;
  ~MappedFile();

  [[nodiscard]] protocol::Bytes bytes() const { return {data_, size_}; }
  void close();

 private:
  MappedFile(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

// True when the file starts with the MCAP magic (cavemap decode tells logs from raw captures).
[[nodiscard]] bool looks_like_mcap(const std::filesystem::path& path);

}  // namespace cavemap::tools
