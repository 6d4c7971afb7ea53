#pragma once
// The arguments of the API's `slice` request (docs/api.md, "Slices"), checked without a map:
// pure, so the daemon and the fuzzer run the same parser. What needs the map (a position
// outside it, bounds beyond its extent, the work a slice would take) is checked when the slice
// is cut (mapping/map_slice.hpp).

#include <array>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>
#include <tl/expected.hpp>

namespace cavemap::protocol::api {

enum class SliceAxisArg { x, y, z };
enum class SliceReduceArg { max, mean };

struct SliceArgs {
  SliceAxisArg axis = SliceAxisArg::z;
  double position_m = 0;
  // u_min, v_min, u_max, v_max in metres: finite, min < max. None: the map's known extent.
  std::optional<std::array<double, 4>> bounds;
  int factor = 1;  // 1..kMaxSliceFactor
  SliceReduceArg reduce = SliceReduceArg::max;
};

inline constexpr int kMaxSliceFactor = 1024;
// A position this far out is refused here; anything nearer but outside the map is refused by
// the map's own extent check.
inline constexpr double kMaxSlicePositionM = 1e12;

// `body` is the whole request object. Every failure names the argument ("\"factor\": 0 is out
// of range (1..1024)"); the caller prefixes "slice: ".
[[nodiscard]] tl::expected<SliceArgs, std::string> parse_slice_request(const nlohmann::json& body);

}  // namespace cavemap::protocol::api
