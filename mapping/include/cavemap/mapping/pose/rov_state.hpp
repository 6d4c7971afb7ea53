#pragma once
// The ROV's state at one time, X = [x y z θ σ] of the thesis (§1.2; the mounting α travels with
// each ping), with where each part came from; or why it is unknown.

#include <cstdint>
#include <string_view>

#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping::pose {

enum class HeadingSource : std::uint8_t {
  none,
  true_heading,                  // boat: HDT/ATT; ROV: the driver's true heading
  magnetic,                      // a compass with declination applied (configured or from the GPS)
  magnetic_unknown_declination,  // a compass, declination taken as 0 (and sigma widened)
  course_over_ground,
  configured,
  count_,
};
inline constexpr EnumNames<HeadingSource, 6> kHeadingSourceNames{{{
    {HeadingSource::none, "none"},
    {HeadingSource::true_heading, "true"},
    {HeadingSource::magnetic, "magnetic"},
    {HeadingSource::magnetic_unknown_declination, "magnetic_unknown_declination"},
    {HeadingSource::course_over_ground, "course_over_ground"},
    {HeadingSource::configured, "configured"},
}}};
static_assert(
    kHeadingSourceNames.names_each_value_once(static_cast<std::size_t>(HeadingSource::count_)));
[[nodiscard]] std::string_view to_string(HeadingSource s);

struct RovState {
  std::int64_t t_ns = 0;           // steady clock (docs/pose.md)
  Vec3 position;                   // the ROV's reference point, local frame (x east, y north, z up)
  double heading_deg = 0.0;        // true, 0 = north, clockwise
  double pitch_deg = 0.0;          // nose up positive
  double roll_deg = 0.0;           // starboard down positive
  bool attitude_measured = false;  // false: level assumed (no pitch/roll telemetry)
  double sigma_horizontal_m = 0.0;
  double sigma_vertical_m = 0.0;
  double sigma_heading_deg = 0.0;
  HeadingSource heading_source = HeadingSource::none;
  // The boat at the same time, when known (relative mode always; absolute mode if it is).
  bool boat_known = false;
  Vec3 boat_antenna;  // z = 0
  double boat_heading_deg = 0.0;
  HeadingSource boat_heading_source = HeadingSource::none;
  double tether_distance_m = 0.0;  // horizontal, base to ROV (0 when the base is unknown)

  // One number for the position's uncertainty: the root of the squared horizontal and
  // vertical sigmas.
  [[nodiscard]] double sigma_m() const;
};

enum class UnknownReason : std::uint8_t {
  no_anchor,         // no good position fix yet (and no configured anchor)
  no_boat_position,  // relative tether mode and no boat fix near this time
  no_boat_heading,   // tether offsets in boat axes and no boat heading near this time
  no_tether,         // no tether solution near this time
  no_depth,
  no_heading,
  count_,
};
inline constexpr EnumNames<UnknownReason, 6> kUnknownReasonNames{{{
    {UnknownReason::no_anchor, "no_anchor"},
    {UnknownReason::no_boat_position, "no_boat_position"},
    {UnknownReason::no_boat_heading, "no_boat_heading"},
    {UnknownReason::no_tether, "no_tether"},
    {UnknownReason::no_depth, "no_depth"},
    {UnknownReason::no_heading, "no_heading"},
}}};
static_assert(
    kUnknownReasonNames.names_each_value_once(static_cast<std::size_t>(UnknownReason::count_)));
[[nodiscard]] std::string_view to_string(UnknownReason r);

}  // namespace cavemap::mapping::pose
