// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/protocol/seanet/head_params.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace cavemap::protocol::seanet {
namespace {

// §4 defaults (the values ENSTA, ROCK and micron_driver_ros send).
constexpr std::uint8_t kMoTime = 25;  // "typically 25" (10 us units)
constexpr std::uint16_t kMaxAdBuf = 1000;
constexpr std::uint16_t kLockoutUs = 100;
constexpr std::uint16_t kMinorAxisSingle = 1600;  // single-axis heads
constexpr std::uint8_t kMajorAxisSonar = 1;
constexpr std::uint16_t kSlopeDst = 100;
constexpr std::uint16_t kSlopeOther = 125;
constexpr double kMaxIGain = 210.0;          // IGain 0..210 = 0..+80 dB
constexpr double kDbFullScale = 80.0;        // ADSpan/ADLow: 255 * dB / 80
constexpr double kMaxRangeScaleDm = 0x3FFF;  // 14 bits of decimetres
// A value within this of an integer counts as that integer (floating noise in range/resolution).
constexpr double kIntegerSlack = 1e-9;

std::uint8_t db_byte(double db) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(255.0 * db / kDbFullScale), 0L, 255L));
}

int ceil_slack(double v) {
  return static_cast<int>(std::ceil(v - kIntegerSlack));
}

}  // namespace

double bin_length_for(std::uint16_t ad_interval, double c) {
  return ad_interval * kAdIntervalSeconds * c / 2.0;
}

std::uint16_t range_scale_for(double range_m) {
  return static_cast<std::uint16_t>(
      std::clamp(std::lround(range_m * 10.0), 0L, static_cast<long>(kMaxRangeScaleDm)));
}

double range_m_of(std::uint16_t range_scale) {
  static constexpr double kMetresPerUnit[] = {1.0, 0.3048, 1.8288, 0.9144};  // m, ft, fm, yd
  return (range_scale & 0x3FFF) / 10.0 * kMetresPerUnit[range_scale >> 14];
}

std::uint16_t bearing_from_degrees(double degrees_from_ahead) {
  long b = std::lround(kBearingAhead + degrees_from_ahead / kDegreesPerBearingUnit);
  b %= kBearingUnitsPerTurn;
  if (b < 0) b += kBearingUnitsPerTurn;
  return static_cast<std::uint16_t>(b);
}

std::uint16_t pulse_length_for(double range_m) {
  return static_cast<std::uint16_t>(
      std::clamp(std::lround((range_m + 10.0) * 25.0 / 10.0), 50L, 350L));
}

tl::expected<HeadPlan, std::string> plan_head_command(const HeadSettings& s, bool dst) {
  using tl::unexpected;
  if (!(s.range_m > 0.0) || s.range_m * 10.0 > kMaxRangeScaleDm) {
    return unexpected(
        fmt::format("range {} m is outside 0..{} m", s.range_m, kMaxRangeScaleDm / 10.0));
  }
  if (!(s.speed_of_sound_mps >= 1300.0 && s.speed_of_sound_mps <= 1700.0)) {
    return unexpected(
        fmt::format("speed of sound {} m/s is outside 1300..1700", s.speed_of_sound_mps));
  }
  if (!s.bins && !(s.resolution_m > 0.0)) {
    return unexpected(fmt::format("resolution {} m must be positive", s.resolution_m));
  }
  if (s.bins && *s.bins < 1) return unexpected(fmt::format("bins {} must be at least 1", *s.bins));
  if (!(s.gain >= 0.0 && s.gain <= 1.0)) {
    return unexpected(fmt::format("gain {} is outside 0..1", s.gain));
  }
  if (s.step < 1 || s.step > 255) {
    return unexpected(fmt::format("step {} is outside 1..255 (1/16 gradian)", s.step));
  }
  if (!s.continuous && !s.stare &&
      bearing_from_degrees(s.left_limit_deg) == bearing_from_degrees(s.right_limit_deg)) {
    return unexpected(std::string("sector limits are equal: give a sector, or scan continuously"));
  }

  HeadPlan plan;
  const double c = s.speed_of_sound_mps;
  const int max_bins = dst ? kMaxBinsDst : kMaxBinsImaging;
  int nbins = s.bins ? *s.bins : ceil_slack(s.range_m / s.resolution_m);
  if (nbins > max_bins) {
    plan.notes.push_back(fmt::format("{} bins exceed the head's limit; using {}", nbins, max_bins));
    nbins = max_bins;
  }
  if (!s.adc8 && nbins % 2 != 0) {
    // 4-bit data packs two bins per byte: the head always returns an even count.
    nbins = nbins + 1 <= max_bins ? nbins + 1 : nbins - 1;
    plan.notes.push_back(fmt::format("4-bit data needs an even bin count; using {}", nbins));
  }
  // §4: ADInterval = 2R / (NBins * c) in 640 ns units, rounded up so the range is covered.
  int ad = ceil_slack(2.0 * s.range_m / (nbins * c) / kAdIntervalSeconds);
  if (ad < kMinAdInterval) {
    ad = kMinAdInterval;
    const int fewer = std::max(ceil_slack(s.range_m / bin_length_for(kMinAdInterval, c)), 1);
    plan.notes.push_back(
        fmt::format("{} bins over {} m would need ADInterval below {}; using {} "
                    "bins",
                    nbins, s.range_m, kMinAdInterval, fewer));
    nbins = fewer;
  }
  if (ad > 0xFFFF) return unexpected(fmt::format("ADInterval {} does not fit 16 bits", ad));
  plan.nbins = nbins;
  plan.ad_interval = static_cast<std::uint16_t>(ad);
  plan.bin_length_m = bin_length_for(plan.ad_interval, c);
  plan.covered_range_m = nbins * plan.bin_length_m;

  HeadCommand& h = plan.command;
  h.v3b = s.v3b_block ? v3b::kWithGainBlock : v3b::kNormal;
  h.hd_ctrl = hd_ctrl::kRaw | hd_ctrl::kHasMot | hd_ctrl::kReplyAsl;
  if (s.adc8) h.hd_ctrl |= hd_ctrl::kAdc8On;
  if (s.continuous && !s.stare) h.hd_ctrl |= hd_ctrl::kCont;
  if (s.scan_right) h.hd_ctrl |= hd_ctrl::kScanRight;
  if (s.invert) h.hd_ctrl |= hd_ctrl::kInvert;
  if (s.chan2) h.hd_ctrl |= hd_ctrl::kChan2;
  if (s.stare) h.hd_ctrl |= hd_ctrl::kStareLLim;
  h.hd_type = dst ? kHeadTypeDst : kHeadTypeImaging;
  h.tx_n[0] = h.tx_n[1] = tx_n_for(s.frequency_hz);
  h.rx_n[0] = h.rx_n[1] = rx_n_for(s.frequency_hz);
  h.tx_pulse_length_us = pulse_length_for(s.range_m);
  h.range_scale = range_scale_for(s.range_m);
  h.left_limit = bearing_from_degrees(s.left_limit_deg);
  h.right_limit = bearing_from_degrees(s.right_limit_deg);
  h.ad_span = db_byte(s.ad_span_db);
  h.ad_low = db_byte(s.ad_low_db);
  h.igain[0] = h.igain[1] = static_cast<std::uint8_t>(std::lround(s.gain * kMaxIGain));
  h.slope[0] = h.slope[1] = s.slope.value_or(dst ? kSlopeDst : kSlopeOther);
  h.mo_time = kMoTime;
  h.step = static_cast<std::uint8_t>(s.step);
  h.ad_interval = plan.ad_interval;
  h.nbins = static_cast<std::uint16_t>(nbins);
  h.max_ad_buf = kMaxAdBuf;
  h.lockout_us = kLockoutUs;
  h.minor_axis = kMinorAxisSingle;
  h.major_axis = kMajorAxisSonar;
  if (s.v3b_block) {
    auto& b = h.v3b_block;
    b.ad_span[0] = b.ad_span[1] = h.ad_span;
    b.ad_low[0] = b.ad_low[1] = h.ad_low;
    b.igain[0] = b.igain[1] = h.igain[0];
    b.adv_slope[0] = b.adv_slope[1] = h.slope[0];
  }
  return plan;
}

}  // namespace cavemap::protocol::seanet
