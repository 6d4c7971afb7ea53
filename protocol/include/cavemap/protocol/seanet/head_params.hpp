#pragma once
// Head parameters from physical settings (docs/protocols/seanet.md §4 "Computing parameters from
// physical settings", §7): what a survey team configures (range, resolution, gain, sector) turned
// into the mtHeadCommand the head needs, with the bin length the head will really use.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/seanet/commands.hpp"

namespace cavemap::protocol::seanet {

struct HeadSettings {
  double range_m = 20.0;
  std::optional<int> bins;     // explicit bin count; when absent, ceil(range / resolution)
  double resolution_m = 0.05;  // wanted bin length when `bins` is absent
  double speed_of_sound_mps = kDefaultSpeedOfSound;
  double gain = 0.4;         // fraction of IGain's 0..210 (0..+80 dB); ROCK and McGill x210
  double ad_span_db = 24.0;  // §4 "typical: ADSpan 77 (24 dB) with ADLow 40 (13 dB)" (ENSTA)
  double ad_low_db = 13.0;
  bool continuous = true;         // false: sweep between the sector limits
  double left_limit_deg = -90.0;  // sector limits, degrees from ahead, starboard positive
  double right_limit_deg = 90.0;
  bool stare = false;           // HdCtrl stareLLim: point at the left limit, do not scan
  int step = 16;                // 1/16 gradian per ping: 4/8/16/32/64 = 0.225/0.45/0.9/1.8/3.6 deg
  bool adc8 = true;             // 8-bit bins; false = 4-bit packed
  bool invert = false;          // HdCtrl invert (the head's own "inverted" flag; see docs/sonar.md)
  bool scan_right = true;       // initial direction (HdCtrl scanright)
  bool chan2 = true;            // HdCtrl chan2 (ROCK's Micron setting and the real 2017 DST)
  double frequency_hz = 650e3;  // TxN on both channels (the 2017 DST: 0x05333333 = 650 kHz)
  std::optional<std::uint16_t> slope;  // absent: 100 on a DST, 125 otherwise (ENSTA)
  bool v3b_block = true;  // 82-byte form (ROCK, SONIA, micron_driver_ros); false: 66 bytes
};

struct HeadPlan {
  HeadCommand command;
  int nbins = 0;
  std::uint16_t ad_interval = 0;
  double bin_length_m = 0.0;       // what the head will really do (§7)
  double covered_range_m = 0.0;    // nbins * bin_length_m (>= the range asked for, unless capped)
  std::vector<std::string> notes;  // every adjustment made, in words (logged by the driver)
};

// The command for a head. `dst` (from mtBBUserData byte 19) sets HdType, the bin limit and the
// default slope (§16). Errors name the setting that cannot be met.
[[nodiscard]] tl::expected<HeadPlan, std::string> plan_head_command(const HeadSettings& settings,
                                                                    bool dst);

// §7: bin length from ADInterval (640 ns units), two-way.
[[nodiscard]] double bin_length_for(std::uint16_t ad_interval, double speed_of_sound_mps);
// §4 RangeScale in metres (units 0), decimetres in the low 14 bits.
[[nodiscard]] std::uint16_t range_scale_for(double range_m);
// §4 RangeScale back to metres (units: 0 m, 1 ft, 2 fathoms, 3 yards in bits 14-15).
[[nodiscard]] double range_m_of(std::uint16_t range_scale);
// §6: degrees from ahead (starboard positive) to the head's 1/16 gradian, 0..6399.
[[nodiscard]] std::uint16_t bearing_from_degrees(double degrees_from_ahead);
// §4 TxPulseLength, ENSTA: (R + 10) * 25 / 10 us, clamped to 50..350.
[[nodiscard]] std::uint16_t pulse_length_for(double range_m);

}  // namespace cavemap::protocol::seanet
