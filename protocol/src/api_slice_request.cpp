#include "cavemap/protocol/api/slice_request.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/api/request.hpp"

namespace cavemap::protocol::api {
namespace {

std::optional<SliceAxisArg> axis_from(std::string_view s) {
  if (s == "x") return SliceAxisArg::x;
  if (s == "y") return SliceAxisArg::y;
  if (s == "z") return SliceAxisArg::z;
  return std::nullopt;
}

// The plane's two axes, for messages: x slices are (y, z), y slices (x, z), z slices (x, y).
std::pair<char, char> plane_names(SliceAxisArg a) {
  switch (a) {
    case SliceAxisArg::x:
      return {'y', 'z'};
    case SliceAxisArg::y:
      return {'x', 'z'};
    case SliceAxisArg::z:
      break;
  }
  return {'x', 'y'};
}

tl::expected<int, std::string> factor_arg(const nlohmann::json& body) {
  const auto it = body.find("factor");
  if (it == body.end()) return 1;
  if (!it->is_number_integer() && !it->is_number_unsigned()) {
    return tl::unexpected(std::string("\"factor\" must be an integer"));
  }
  // nlohmann keeps non-negative integers as unsigned: compare each kind as it is.
  const bool in_range =
      it->is_number_unsigned()
          ? it->get<std::uint64_t>() >= 1 &&
                it->get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxSliceFactor)
          : it->get<std::int64_t>() >= 1 && it->get<std::int64_t>() <= kMaxSliceFactor;
  if (!in_range) {
    return tl::unexpected(
        fmt::format("\"factor\": {} is out of range (1..{})", it->dump(), kMaxSliceFactor));
  }
  return static_cast<int>(it->get<std::int64_t>());
}

}  // namespace

tl::expected<SliceArgs, std::string> parse_slice_request(const nlohmann::json& body) {
  if (!body.is_object()) return tl::unexpected(std::string("the request must be a JSON object"));
  SliceArgs a;
  const auto axis_name = string_arg(body, "axis", "");
  if (!axis_name) return tl::unexpected(axis_name.error());
  const auto axis = axis_from(*axis_name);
  if (!axis) {
    return tl::unexpected(
        axis_name->empty() ? std::string("\"axis\" is required: \"x\", \"y\" or \"z\"")
                           : fmt::format("axis \"{}\" is not \"x\", \"y\" or \"z\"", *axis_name));
  }
  a.axis = *axis;
  // The position: "position", or the axis's own name ({"axis":"z","z":-2.5}).
  const std::string axis_key = *axis_name;
  const bool has_pos = body.contains("position"), has_axis_key = body.contains(axis_key);
  if (has_pos && has_axis_key) {
    return tl::unexpected(fmt::format("give the position once: \"position\" or \"{}\"", axis_key));
  }
  if (!has_pos && !has_axis_key) {
    return tl::unexpected(fmt::format("\"position\" (metres along {}) is required", axis_key));
  }
  const auto pos =
      number_arg(body, has_pos ? "position" : axis_key, 0, -kMaxSlicePositionM, kMaxSlicePositionM);
  if (!pos) return tl::unexpected(pos.error());
  a.position_m = *pos;

  if (const auto b = body.find("bounds"); b != body.end()) {
    if (!b->is_array() || b->size() != 4 ||
        !std::all_of(b->begin(), b->end(), [](const auto& v) { return v.is_number(); })) {
      return tl::unexpected(
          std::string("\"bounds\" must be four numbers [u_min, v_min, u_max, v_max] in metres"));
    }
    const std::array<double, 4> v = {(*b)[0].get<double>(), (*b)[1].get<double>(),
                                     (*b)[2].get<double>(), (*b)[3].get<double>()};
    if (!std::all_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); })) {
      return tl::unexpected(std::string("\"bounds\" must be finite numbers"));
    }
    if (!(v[0] < v[2] && v[1] < v[3])) {
      const auto [u, w] = plane_names(a.axis);
      return tl::unexpected(fmt::format(
          "bounds [{}, {}, {}, {}] are not a box: want [{}_min, {}_min, {}_max, {}_max] with "
          "min < max",
          v[0], v[1], v[2], v[3], u, w, u, w));
    }
    a.bounds = v;
  }

  const auto factor = factor_arg(body);
  if (!factor) return tl::unexpected(factor.error());
  a.factor = *factor;

  const auto reduce = string_arg(body, "reduce", "max");
  if (!reduce) return tl::unexpected(reduce.error());
  if (*reduce == "max") {
    a.reduce = SliceReduceArg::max;
  } else if (*reduce == "mean") {
    a.reduce = SliceReduceArg::mean;
  } else {
    return tl::unexpected(fmt::format("reduce \"{}\" is not \"max\" or \"mean\"", *reduce));
  }
  return a;
}

}  // namespace cavemap::protocol::api
