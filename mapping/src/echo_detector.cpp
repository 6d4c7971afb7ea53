#include "cavemap/mapping/echo_detector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace cavemap::mapping {
namespace {

constexpr std::size_t kLevels = 256;
// 8-bit intensities span 80 dB (docs/sonar.md): one count is 80/255 dB, log2 of power per count.
constexpr double kLog2PerCount = 80.0 / 255.0 / 10.0 * 3.321928094887362;
// Thresholds follow the background without being recomputed on every ping.
constexpr std::uint32_t kRefreshPings = 16;

}  // namespace

std::string validate(const EchoDetectorParams& p) {
  if (!(p.min_threshold >= 1.0 && p.min_threshold <= 255.0)) {
    return fmt::format("detection min_threshold {} is not in 1..255 counts", p.min_threshold);
  }
  if (!(p.sigma_factor >= 0.0 && p.sigma_factor <= 20.0)) {
    return fmt::format("detection sigma_factor {} is not in 0..20", p.sigma_factor);
  }
  if (!(p.min_spread >= 0.0 && p.min_spread <= 255.0)) {
    return fmt::format("detection min_spread {} is not in 0..255 counts", p.min_spread);
  }
  if (!(p.ring_down_counts >= p.min_threshold && p.ring_down_counts <= 256.0)) {
    return fmt::format("detection ring_down_counts {} is not in min_threshold..256",
                       p.ring_down_counts);
  }
  if (!(p.min_range_m >= 0.0 && std::isfinite(p.min_range_m))) {
    return fmt::format("min range {} m is not a distance", p.min_range_m);
  }
  if (p.min_run_bins < 1 || p.min_run_bins > 16) {
    return fmt::format("detection min_run_bins {} is not in 1..16", p.min_run_bins);
  }
  if (p.max_returns < 1 || p.max_returns > 2) {
    return fmt::format("detection max_returns {} is not 1 or 2", p.max_returns);
  }
  if (p.min_gap_bins < 1 || p.min_gap_bins > 64) {
    return fmt::format("detection min_gap_bins {} is not in 1..64", p.min_gap_bins);
  }
  if (p.warmup_pings < 1 || p.memory_pings < p.warmup_pings) {
    return fmt::format(
        "detection warmup_pings {} and memory_pings {} must satisfy 1 <= warmup <= "
        "memory",
        p.warmup_pings, p.memory_pings);
  }
  return {};
}

EchoDetector::EchoDetector(EchoDetectorParams params) : params_(params) {
  if (const std::string why = validate(params_); !why.empty()) throw std::invalid_argument(why);
}

void EchoDetector::reset(std::size_t bins, double bin_length_m) {
  bins_ = bins;
  bin_length_m_ = bin_length_m;
  learnt_ = 0;
  since_refresh_ = 0;
  histogram_.assign(bins * kLevels, 0);
  totals_.assign(bins, 0);
  threshold_.assign(bins, static_cast<float>(params_.min_threshold));
  // Bins whose centre is nearer than min_range_m. A bin length that is not a length places
  // nothing: the whole ping is near field.
  const double all = static_cast<double>(bins);
  const double fixed =
      bin_length_m > 0.0 && std::isfinite(bin_length_m)
          ? std::clamp(std::ceil(params_.min_range_m / bin_length_m - 0.5), 0.0, all)
          : all;
  fixed_near_bins_ = static_cast<int>(fixed);
  near_field_bins_ = fixed_near_bins_;
}

void EchoDetector::learn(std::span<const std::uint8_t> intensities) {
  for (std::size_t i = 0; i < bins_; ++i) ++histogram_[i * kLevels + intensities[i]];
  ++learnt_;
  // Every bin gains one count per ping, so the totals are equal: halve them all together.
  if (++totals_[0] >= 2U * static_cast<std::uint32_t>(params_.memory_pings)) {
    for (auto& c : histogram_) c >>= 1;
    totals_[0] >>= 1;
  }
  if (++since_refresh_ >= kRefreshPings ||
      learnt_ == static_cast<std::uint64_t>(params_.warmup_pings)) {
    since_refresh_ = 0;
    if (learnt_ >= static_cast<std::uint64_t>(params_.warmup_pings)) refresh_thresholds();
  }
}

void EchoDetector::refresh_thresholds() {
  std::vector<double>& median = median_;
  std::vector<double>& spread = spread_;
  median.assign(bins_, 0.0);
  spread.assign(bins_, params_.min_spread);
  for (std::size_t i = 0; i < bins_; ++i) {
    const std::uint32_t* h = &histogram_[i * kLevels];
    std::uint64_t total = 0;
    for (std::size_t v = 0; v < kLevels; ++v) total += h[v];
    if (total == 0) continue;
    // The median and the 16th percentile: the lower half of the distribution is the background
    // alone even where walls fill a good part of the pings at this range.
    const std::uint64_t at_q16 = (total * 16 + 99) / 100, at_median = (total + 1) / 2;
    std::uint64_t sum = 0;
    double q16 = 0.0;
    bool have_q16 = false;
    for (std::size_t v = 0; v < kLevels; ++v) {
      sum += h[v];
      if (!have_q16 && sum >= at_q16) {
        q16 = static_cast<double>(v);
        have_q16 = true;
      }
      if (sum >= at_median) {
        median[i] = static_cast<double>(v);
        break;
      }
    }
    spread[i] = std::max(median[i] - q16, params_.min_spread);
  }
  for (std::size_t i = 0; i < bins_; ++i) {
    threshold_[i] = static_cast<float>(std::min(
        std::max(params_.min_threshold, median[i] + params_.sigma_factor * spread[i]), 256.0));
  }
  // The ring-down's tail: where its median sinks into the noise floor its bin-to-bin spread does
  // not, and the floor's lower half no longer shows it. So the ring-down is fitted where it
  // stands clear of the floor (median at least half the minimum threshold), as a straight line
  // in counts over range (an exponential decay in power), and carried on with its own spread
  // until it meets the floor's threshold.
  const auto first = static_cast<std::size_t>(fixed_near_bins_);
  std::size_t end = first;
  while (end < bins_ && median[end] >= 0.5 * params_.min_threshold) ++end;
  if (end >= first + 4) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, ss = 0;
    const double n = static_cast<double>(end - first);
    for (std::size_t i = first; i < end; ++i) {
      const double x = static_cast<double>(i);
      sx += x;
      sy += median[i];
      sxx += x * x;
      sxy += x * median[i];
      ss += spread[i];
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double intercept = (sy - slope * sx) / n;
    const double sigma = ss / n;
    if (slope < 0.0) {
      for (std::size_t i = end; i < bins_; ++i) {
        const double t = intercept + slope * static_cast<double>(i) + params_.sigma_factor * sigma;
        if (t <= params_.min_threshold) break;
        threshold_[i] = std::max(threshold_[i], static_cast<float>(std::min(t, 256.0)));
      }
    }
  }
  // The near field is the ring-down, which starts at the head: the bins from min_range_m on
  // whose threshold stays above ring_down_counts. A loud bin farther out (a wall in most of the
  // pings at that range) has a high threshold, but the bins before it are not near field.
  const auto ring_down = [&](std::size_t i) {
    return static_cast<double>(threshold_[i]) > params_.ring_down_counts;
  };
  std::size_t near_end = first;
  while (near_end < bins_ && ring_down(near_end)) ++near_end;
  near_field_bins_ = static_cast<int>(near_end);
}

double EchoDetector::threshold(std::size_t bin) const {
  return bin < threshold_.size() ? static_cast<double>(threshold_[bin]) : params_.min_threshold;
}

bool EchoDetector::above_threshold(std::span<const std::uint8_t> intensities, int bin) const {
  const auto i = static_cast<std::size_t>(bin);
  return static_cast<float>(intensities[i]) >= threshold_[i];
}

EchoReturn EchoDetector::return_from(std::span<const std::uint8_t> intensities, int first) const {
  const int bins = static_cast<int>(bins_);
  EchoReturn r;
  r.first_bin = first;
  int last = first;
  while (last + 1 < bins && above_threshold(intensities, last + 1)) ++last;
  r.last_bin = last;
  r.peak_bin = first;
  for (int k = first; k <= last; ++k) {
    if (intensities[static_cast<std::size_t>(k)] >
        intensities[static_cast<std::size_t>(r.peak_bin)])
      r.peak_bin = k;
  }
  r.peak = intensities[static_cast<std::size_t>(r.peak_bin)];
  // Counts are dB-like (255 = 80 dB): power ∝ 10^(counts / (255/8)).
  double power_sum = 0.0, moment = 0.0;
  for (int k = first; k <= last; ++k) {
    const double w = std::exp2((intensities[static_cast<std::size_t>(k)] - r.peak) * kLog2PerCount);
    power_sum += w;
    moment += w * (k + 0.5);
  }
  r.centroid_bin = moment / power_sum;
  return r;
}

PingReading EchoDetector::read(std::span<const std::uint8_t> intensities, double bin_length_m) {
  if (intensities.size() != bins_ || bin_length_m != bin_length_m_) {
    reset(intensities.size(), bin_length_m);
  }
  PingReading reading;
  reading.near_field_bins = near_field_bins_;
  if (params_.adaptive && learnt_ < static_cast<std::uint64_t>(params_.warmup_pings)) {
    reading.learning = true;
    learn(intensities);
    return reading;
  }
  const int bins = static_cast<int>(bins_);
  const int run_needed = params_.min_run_bins;
  int run = 0;
  // Nearer than min_range_m nothing is read at all (the head's own structure, the pulse).
  for (int i = fixed_near_bins_; i < bins; ++i) {
    const bool above = above_threshold(intensities, i);
    run = above ? run + 1 : 0;
    if (run < run_needed) continue;
    const int first = i - run_needed + 1;
    if (first < near_field_bins_) {
      // A wall closer than the ring-down lets nothing through: no evidence from this ping.
      reading.blocked_in_near_field = true;
      break;
    }
    reading.first = return_from(intensities, first);
    break;
  }
  // A later return, separated from the first by at least min_gap_bins below the threshold: the
  // first return can come from the edge of the fan (the floor under a head near it), and the
  // wall on the beam's axis then shows as a second run (docs/map.md, "The echo detector").
  if (reading.first && params_.max_returns > 1) {
    run = 0;
    int below = 0;  // bins below the threshold since the first return: the gap so far
    for (int i = reading.first->last_bin + 1; i < bins; ++i) {
      if (above_threshold(intensities, i)) {
        ++run;
      } else {
        run = 0;
        ++below;
      }
      if (run < run_needed || below < params_.min_gap_bins) continue;
      reading.second = return_from(intensities, i - run_needed + 1);
      break;
    }
  }
  if (params_.adaptive) learn(intensities);
  return reading;
}

}  // namespace cavemap::mapping
