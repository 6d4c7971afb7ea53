#pragma once
// The per-ping front end of the fan sensor model (docs/map.md, "The fan model"): where in a ping
// the first wall is, told apart from the head's ring-down and noise floor.
//
// A scanning sonar's bins hold three things: the transducer's ring-down (strong, wild from bin
// to bin, fading over the first metres), a noise floor (rising with range as the head's gain
// does), and echoes. Only the first echo from a wall says something reliable: what comes after
// it is a mixture of the same wall seen off axis (the range tails of the wide vertical beam),
// multipath ghosts behind the wall, and the acoustic shadow. So a ping is read as:
//
//   - the near field: bins where the background is so strong that no wall could be told from it
//     (the detection threshold is above `ring_down_counts`), and bins nearer than `min_range_m`.
//     They say nothing, except that a run of bins above the threshold there is a wall closer
//     than the ring-down, and then the ping says nothing at all beyond it;
//   - the first confirmed return: the first run of at least `min_run_bins` bins at or above the
//     threshold, with its peak and its extent (the run's last bin);
//   - everything before the return is water (free space), nothing after it is evidence, except
//   - a second return (max_returns 2): the next run after at least min_gap_bins bins below the
//     threshold. The first return is the nearest reflector anywhere in the wide vertical fan,
//     which need not be the one on the beam's axis.
//
// The threshold is range dependent, from the head's own background: per bin, a running
// histogram of the pings' intensities (an exponential memory of about `memory_pings` pings),
// whose median and 16th percentile describe the background; the threshold is
//   max(min_threshold, median + sigma_factor · max(median − q16, min_spread)),
// the lower half's spread standing for the background's: for a Gaussian spread in dB (the
// ring-down) median − q16 is one σ. Counts are decibels, and speckle's spread in dB does not
// depend on its level, so sigma_factor fixes how far above the floor's median the threshold
// stands wherever that exceeds min_threshold: at long range, where a head's gain raises its floor.
// The shipped 2 finds walls met obliquely 20–30 m out that 3.5 lost (docs/map.md, "The echo
// detector"). Only the lower half is used because walls occupy a good part of the pings at some
// ranges (a landed station scans the same walls at the same ranges for minutes), and they lie in
// the upper half. Until `warmup_pings` pings of one geometry (bin count and length) have been
// seen, or with `adaptive` off, the configured floor and near field are used alone.
//
// Deterministic: the same pings in the same order give the same readings.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cavemap::mapping {

struct EchoDetectorParams {
  bool adaptive = true;
  double min_threshold = 62.0;      // counts: no return is weaker than this
  double sigma_factor = 2.0;        // how many spreads above the background's median
  double min_spread = 6.0;          // counts: the spread is never taken as less than this
  double ring_down_counts = 160.0;  // a threshold above this marks the bin as near field
  double min_range_m = 0.75;        // bins nearer than this are near field whatever the background
  int min_run_bins = 3;             // bins in a row at or above the threshold to confirm a return
  int warmup_pings = 64;
  int memory_pings = 512;
  // Returns read per ping: 1, or 2 for a second run after at least min_gap_bins below the
  // threshold: the first return can come from the edge of the fan, the wall on the beam's axis
  // later (docs/map.md, "The echo detector").
  int max_returns = 2;
  int min_gap_bins = 2;
  friend bool operator==(const EchoDetectorParams&, const EchoDetectorParams&) = default;
};

// Empty when usable, otherwise what is wrong.
[[nodiscard]] std::string validate(const EchoDetectorParams& params);

struct EchoReturn {
  int first_bin = 0;  // the leading edge: the first bin at or above the threshold
  int peak_bin = 0;   // the strongest bin of the run
  // The run's centre of power (bins, fractional; 0.5 is the middle of bin 0): where the beam's
  // axis met the surface, less disturbed by speckle than the strongest bin.
  double centroid_bin = 0.0;
  int last_bin = 0;  // the end of the run (inclusive)
  std::uint8_t peak = 0;
  friend bool operator==(const EchoReturn&, const EchoReturn&) = default;
};

struct PingReading {
  int near_field_bins = 0;  // bins [0, near_field_bins) are unknown
  std::optional<EchoReturn> first;
  std::optional<EchoReturn> second;  // only with max_returns 2, and only after a first
  // A wall inside the near field: the ping carries no evidence at all.
  bool blocked_in_near_field = false;
  // The adaptive threshold has not seen enough pings of this geometry yet: no evidence.
  bool learning = false;
  // The slope across the beam of the wall the first return came from, in metres of range per
  // radian of in-plane angle (towards the scan plane's normal × the beam's axis), measured
  // against the previous ping of the same scan by the ping reader (ping_reader.hpp); 0: none.
  double wall_slope = 0.0;
  friend bool operator==(const PingReading&, const PingReading&) = default;
};

class EchoDetector {
 public:
  // Throws std::invalid_argument if validate(params) is not empty.
  explicit EchoDetector(EchoDetectorParams params = {});

  // Reads one ping (its intensities and bin length) and learns its background from it.
  PingReading read(std::span<const std::uint8_t> intensities, double bin_length_m);

  [[nodiscard]] const EchoDetectorParams& params() const { return params_; }
  // The threshold now applied at bin i of the current geometry (min_threshold before warm-up).
  [[nodiscard]] double threshold(std::size_t bin) const;
  [[nodiscard]] std::uint64_t pings_learnt() const { return learnt_; }
  // Bins [0, near_field_bins()) are the near field now, of bin_length_m() each.
  [[nodiscard]] int near_field_bins() const { return near_field_bins_; }
  [[nodiscard]] double bin_length_m() const { return bin_length_m_; }

 private:
  void reset(std::size_t bins, double bin_length_m);
  void learn(std::span<const std::uint8_t> intensities);
  void refresh_thresholds();
  [[nodiscard]] bool above_threshold(std::span<const std::uint8_t> intensities, int bin) const;
  [[nodiscard]] EchoReturn return_from(std::span<const std::uint8_t> intensities, int first) const;

  EchoDetectorParams params_;
  std::size_t bins_ = 0;
  double bin_length_m_ = 0.0;
  std::uint64_t learnt_ = 0;
  std::uint32_t since_refresh_ = 0;
  // histogram_[bin * 256 + value]: counts, halved whenever a bin's total reaches the memory.
  std::vector<std::uint32_t> histogram_;
  std::vector<std::uint32_t> totals_;
  std::vector<float> threshold_;
  std::vector<double> median_, spread_;  // scratch of refresh_thresholds()
  int fixed_near_bins_ = 0;              // nearer than min_range_m
  int near_field_bins_ = 0;              // and the ring-down beyond it
};

}  // namespace cavemap::mapping
