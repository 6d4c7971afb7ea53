// Fill parameters from outside (the API's fill "params", map.fill in the config) must become
// parameters that validate, or a one-line error: never a crash, and never parameters that
// fill_walls would refuse. A valid set round-trips through to_json.
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "cavemap/mapping/fill_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace cavemap::mapping;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto p = parse_fill_params_json(text);
  if (!p) {
    if (p.error().empty()) __builtin_trap();  // every error says what was wrong
    return 0;
  }
  if (!validate(*p).empty()) __builtin_trap();
  auto again = parse_fill_params_value(to_json(*p));
  if (!again || !(*again == *p)) __builtin_trap();
  return 0;
}
