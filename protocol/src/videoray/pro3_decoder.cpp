// Pro III replies into telemetry, with the plausibility check the missing checksum calls for
// (docs/protocols/videoray.md, "Pro III", "Framing without a checksum", step 4).

#include <cmath>

#include <fmt/format.h>

#include "cavemap/protocol/videoray/pro3.hpp"

namespace cavemap::protocol::videoray::pro3 {

Decoder::Decoder(Pro3Options options, CountHook hook) : options_(options), hook_(std::move(hook)) {}

void Decoder::count(std::uint64_t& counter, std::string_view name) {
  ++counter;
  if (hook_) hook_(name);
}

bool Decoder::plausible(const Sample& from, const Sample& to, std::string* why) const {
  // Receive times may be absent (a capture decoded from a file): then only the step limits
  // apply. A reply older than the reference (clock oddities) gets no rate allowance either.
  const double dt = to.steady_ns > from.steady_ns
                        ? static_cast<double>(to.steady_ns - from.steady_ns) * 1e-9
                        : 0.0;
  const double depth_limit = options_.max_depth_step_m + options_.max_depth_rate_mps * dt;
  const double heading_limit = options_.max_heading_step_deg + options_.max_turn_rate_dps * dt;
  const double depth_step = std::fabs(to.depth_m - from.depth_m);
  const double heading_step = std::fabs(angle_difference(from.heading_deg, to.heading_deg));
  if (depth_step > depth_limit) {
    if (why != nullptr) {
      *why = fmt::format("depth {:.2f} m -> {:.2f} m after {:.3f} s (limit {:.2f} m)", from.depth_m,
                         to.depth_m, dt, depth_limit);
    }
    return false;
  }
  if (heading_step > heading_limit) {
    if (why != nullptr) {
      *why = fmt::format("heading {:.0f}° -> {:.0f}° after {:.3f} s (limit {:.0f}°)",
                         from.heading_deg, to.heading_deg, dt, heading_limit);
    }
    return false;
  }
  return true;
}

DecodeResult Decoder::decode(const Frame& frame, RecordSink& out) {
  if (!frame.bytes.empty() && frame.bytes[0] == kControlLeader) {
    if (auto control = parse_control(frame.bytes); !control) return tl::unexpected(control.error());
    // The pilot's command, seen on a merged tap. Two in a row: the ROV did not answer one.
    if (last_was_control_) count(counters_.unanswered_controls, "unanswered_controls");
    last_was_control_ = true;
    count(counters_.control_packets, "control_packets");
    return {};
  }
  auto reply = parse_reply(frame.bytes);
  if (!reply) return tl::unexpected(reply.error());
  last_was_control_ = false;

  const Sample sample{depth_m_from_raw(reply->raw_depth, options_),
                      corrected_heading_deg(reply->raw_heading, options_), frame.time.steady_ns};
  if (accepted_) {
    std::string why;
    if (!plausible(*accepted_, sample, &why)) {
      if (candidate_ && plausible(*candidate_, sample, nullptr)) {
        ++candidate_agreeing_;
      } else {
        candidate_agreeing_ = 1;
      }
      candidate_ = sample;
      if (candidate_agreeing_ < kReanchorReplies) {
        count(counters_.implausible_jumps, "implausible_jumps");
        return tl::unexpected(DecodeError{fmt::format("Pro III reply rejected: {}", why)});
      }
      // Several replies agree with each other and not with the reference: the reference was
      // the outlier, or the ROV really moved that fast. Follow the data.
      count(counters_.reanchors, "reanchors");
    }
  }
  accepted_ = sample;
  candidate_.reset();
  candidate_agreeing_ = 0;

  RovTelemetry t;
  t.time = frame.time;
  t.source = "pro3";
  t.heading_mag_deg = sample.heading_deg;
  t.depth_m = sample.depth_m;
  t.raw_heading = reply->raw_heading;
  t.raw_depth = reply->raw_depth;
  if (options_.declination_deg) {
    t.declination_deg = options_.declination_deg;
    t.heading_true_deg = true_from_magnetic(sample.heading_deg, *options_.declination_deg);
  }
  ++counters_.replies;  // the session counts records already: no hook
  out.on_record(std::move(t));
  return {};
}

}  // namespace cavemap::protocol::videoray::pro3
