#pragma once
// Base64 (RFC 4648 §4, with padding) for the cells the API sends: slices and changed bricks.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cavemap::protocol::api {

[[nodiscard]] std::string base64_encode(std::span<const std::uint8_t> bytes);
// Nullopt for anything that is not canonical padded base64.
[[nodiscard]] std::optional<std::vector<std::uint8_t>> base64_decode(std::string_view text);

}  // namespace cavemap::protocol::api
