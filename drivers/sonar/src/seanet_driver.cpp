// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/drivers/sonar/seanet_driver.hpp"

#include <fmt/format.h>

#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::drivers::sonar {
namespace {

namespace seanet = protocol::seanet;
using protocol::DeviceState;
using protocol::SonarAlive;

// §10: while the reply count of a head is unknown, this many requests wait for a possible second
// reply before the head is taken to answer once.
constexpr int kProbeRequests = 3;
// §10 "send it on the second reply, or after a short gap": margin on top of two ping times.
constexpr auto kGapMargin = std::chrono::milliseconds(100);
constexpr std::int64_t kMsPerDay = 86'400'000;

std::int64_t ns_of(milliseconds ms) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(ms).count();
}

}  // namespace

std::string_view phase_name(SeanetPhase p) {
  return kSeanetPhaseNames.name(p);
}

// The session owns the decoder it makes; the driver keeps a share to read its counters.
class SeanetDriver::DecoderHandle final : public protocol::FrameDecoder {
 public:
  explicit DecoderHandle(std::shared_ptr<seanet::Decoder> d) : decoder_(std::move(d)) {}
  protocol::DecodeResult decode(const protocol::Frame& f, protocol::RecordSink& out) override {
    return decoder_->decode(f, out);
  }

 private:
  std::shared_ptr<seanet::Decoder> decoder_;
};

SeanetDriver::SeanetDriver(SeanetOptions options) : options_(std::move(options)) {
  mode_ = options_.replies_per_request;
}

SeanetDriver::~SeanetDriver() = default;

std::unique_ptr<protocol::Framer> SeanetDriver::make_framer() {
  return seanet::make_framer();
}

std::unique_ptr<protocol::FrameDecoder> SeanetDriver::make_decoder() {
  decoder_ = std::make_shared<seanet::Decoder>(options_.decoder);
  reported_ = {};
  return std::make_unique<DecoderHandle>(decoder_);
}

bool SeanetDriver::may_send(protocol::Bytes bytes) const {
  return seanet::is_host_command(bytes);
}

void SeanetDriver::send(DriverContext& ctx, protocol::ByteVector bytes) {
  // A full queue or a closed port: the timeouts resend what matters, so count and go on.
  if (!ctx.send(std::move(bytes))) ctx.count("sends_failed");
}

// Phases ------------------------------------------------------------------------------------

void SeanetDriver::on_open(DriverContext& ctx) {
  dst_ = false;
  plan_.reset();
  mode_ = options_.replies_per_request;
  probes_single_ = 0;
  enter_listening(ctx, "port open");
}

void SeanetDriver::on_close() {
  phase_ = SeanetPhase::listening;
  outstanding_ = false;
  replies_ = 0;
}

void SeanetDriver::enter_listening(DriverContext& ctx, std::string_view why) {
  phase_ = SeanetPhase::listening;
  phase_since_ns_ = ctx.now().steady_ns;
  outstanding_ = false;
  reconfiguring_ = false;
  ctx.cancel_timer(kResendTimer);
  ctx.cancel_timer(kDataTimer);
  ctx.cancel_timer(kGapTimer);
  ctx.set_state(DeviceState::handshaking, fmt::format("{}: listening for the head", why));
  ctx.start_timer(kPhaseTimer,
                  options_.reboot_on_connect ? options_.timeouts.listen : options_.timeouts.reboot);
}

void SeanetDriver::enter_rebooting(DriverContext& ctx, bool send_reboot) {
  phase_ = SeanetPhase::rebooting;
  phase_since_ns_ = ctx.now().steady_ns;
  version_seen_ = false;
  bbuser_seen_ = false;
  if (send_reboot) {
    ctx.count("reboots");
    send(ctx, seanet::encode_reboot());
  }
  ctx.set_state(DeviceState::handshaking, send_reboot
                                              ? "rebooting the head; waiting for it to centre"
                                              : "the head reset; waiting for it to centre");
  ctx.start_timer(kPhaseTimer, options_.timeouts.reboot);
}

void SeanetDriver::enter_version(DriverContext& ctx) {
  phase_ = SeanetPhase::version;
  phase_since_ns_ = ctx.now().steady_ns;
  send(ctx, seanet::encode_send_version());
  ctx.set_state(DeviceState::handshaking, "asking for the head's version");
  ctx.start_timer(kPhaseTimer, options_.timeouts.version);
  ctx.start_timer(kResendTimer, options_.timeouts.version_resend);
}

void SeanetDriver::enter_bbuser(DriverContext& ctx) {
  phase_ = SeanetPhase::bbuser;
  phase_since_ns_ = ctx.now().steady_ns;
  bbuser_seen_ = false;
  send(ctx, seanet::encode_send_bbuser());
  ctx.set_state(DeviceState::handshaking, "asking for the head's configuration (BBUser)");
  ctx.start_timer(kPhaseTimer, options_.timeouts.bbuser);
  ctx.start_timer(kResendTimer, options_.timeouts.bbuser_resend);
}

void SeanetDriver::enter_configuring(DriverContext& ctx, bool reconfigure) {
  phase_ = SeanetPhase::configuring;
  phase_since_ns_ = ctx.now().steady_ns;
  reconfiguring_ = reconfigure;
  outstanding_ = false;
  ctx.cancel_timer(kResendTimer);
  ctx.cancel_timer(kDataTimer);
  ctx.cancel_timer(kGapTimer);
  if (!plan_) {
    auto plan = seanet::plan_head_command(options_.head, dst_);
    if (!plan) {
      // Settings were validated for both head kinds at start-up, so this is a bug: say so.
      ctx.set_state(DeviceState::error, "cannot plan the head command: " + plan.error());
      ctx.log().error("cannot plan the head command: {}", plan.error());
      return;
    }
    plan_ = std::move(*plan);
    for (const std::string& note : plan_->notes) ctx.log().info("head parameters: {}", note);
    ctx.log().info("head parameters: {} bins of {:.4f} m (ADInterval {}), {:.2f} m covered",
                   plan_->nbins, plan_->bin_length_m, plan_->ad_interval, plan_->covered_range_m);
  }
  send(ctx, seanet::encode_head_command(plan_->command));
  check_hd_ctrl_ = true;
  last_reconfigure_ns_ = ctx.now().steady_ns;
  ctx.set_state(DeviceState::handshaking,
                reconfigure
                    ? "sending the head parameters again"
                    : fmt::format("configuring: {} bins of {:.1f} cm to {:.1f} m", plan_->nbins,
                                  plan_->bin_length_m * 100.0, plan_->covered_range_m));
  ctx.start_timer(kPhaseTimer,
                  reconfigure ? options_.timeouts.reconfigure : options_.timeouts.head_command);
}

void SeanetDriver::enter_scanning(DriverContext& ctx) {
  phase_ = SeanetPhase::scanning;
  phase_since_ns_ = ctx.now().steady_ns;
  ctx.cancel_timer(kPhaseTimer);
  reconfiguring_ = false;
  consecutive_timeouts_ = 0;
  mot_err_pending_ = false;
  ctx.set_state(DeviceState::streaming, mode_ == 0 ? std::string("scanning")
                                                   : fmt::format("scanning, {} repl{} per request",
                                                                 mode_, mode_ == 1 ? "y" : "ies"));
  send_request(ctx);
}

void SeanetDriver::restart_handshake(DriverContext& ctx, std::string_view counter,
                                     std::string_view why) {
  ctx.count(counter);
  ctx.log().warn("{} ({} phase); handshaking again", why, phase_name(phase_));
  plan_.reset();  // the head may have changed (a DST swapped for another head)
  enter_listening(ctx, why);
}

// Timers ------------------------------------------------------------------------------------

void SeanetDriver::on_timer(int id, DriverContext& ctx) {
  if (id == kResendTimer) {
    if (phase_ == SeanetPhase::version) {
      send(ctx, seanet::encode_send_version());
      ctx.start_timer(kResendTimer, options_.timeouts.version_resend);
    } else if (phase_ == SeanetPhase::bbuser && !bbuser_seen_) {
      send(ctx, seanet::encode_send_bbuser());
      ctx.start_timer(kResendTimer, options_.timeouts.bbuser_resend);
    }
    return;
  }
  if (id == kDataTimer) {
    if (phase_ == SeanetPhase::scanning && outstanding_) on_data_timeout(ctx);
    return;
  }
  if (id == kGapTimer) {
    if (phase_ == SeanetPhase::scanning && outstanding_ && replies_ == 1) {
      // The head answered once: a 1-reply head, or a lost second reply.
      if (mode_ == 0 && ++probes_single_ >= kProbeRequests) {
        mode_ = 1;
        ctx.log().info("the head answers each mtSendData once");
        ctx.set_state(DeviceState::streaming, "scanning, 1 reply per request");
      } else if (mode_ == 2) {
        ctx.count("second_reply_missing");
      }
      request_complete(ctx);
    }
    return;
  }
  if (id != kPhaseTimer) return;
  switch (phase_) {
    case SeanetPhase::listening:
      if (options_.reboot_on_connect) {
        ctx.count("listen_timeouts");
        ctx.log().info("no mtAlive for {} ms; rebooting the head to make it talk",
                       options_.timeouts.listen.count());
        enter_rebooting(ctx, true);
      } else {
        // Without a reboot the head never became ready: reboot after all.
        ctx.count("ready_timeouts");
        enter_rebooting(ctx, true);
      }
      break;
    case SeanetPhase::rebooting:
      restart_handshake(ctx, "reboot_timeouts", "the head did not centre after the reboot");
      break;
    case SeanetPhase::version:
      restart_handshake(ctx, "version_timeouts", "no mtVersionData");
      break;
    case SeanetPhase::bbuser:
      restart_handshake(ctx, "bbuser_timeouts",
                        bbuser_seen_ ? "the head never reported SentCfg" : "no mtBBUserData");
      break;
    case SeanetPhase::configuring:
      if (reconfiguring_) {
        // While scanning some heads stop their alives (§3): carry on, the data says the rest.
        ctx.count("reconfigure_unconfirmed");
        enter_scanning(ctx);
      } else {
        restart_handshake(ctx, "configure_timeouts", "the head kept NoParams after the command");
      }
      break;
    case SeanetPhase::scanning:
    case SeanetPhase::count_:
      break;
  }
}

void SeanetDriver::on_silent(DriverContext& ctx) {
  // Booting heads go quiet, and listening has its own timer: only a head that was talking and
  // stopped is a reason to start over.
  if (phase_ == SeanetPhase::listening || phase_ == SeanetPhase::rebooting) return;
  restart_handshake(ctx, "silences", "the head went silent");
}

// Records -----------------------------------------------------------------------------------

void SeanetDriver::on_record(protocol::Record& record, DriverContext& ctx) {
  report_decoder_counters(ctx);
  if (auto* ping = std::get_if<protocol::SonarPing>(&record)) {
    on_ping(*ping, ctx);
  } else if (const auto* alive = std::get_if<SonarAlive>(&record)) {
    on_alive(*alive, ctx);
  } else if (std::holds_alternative<protocol::SonarVersion>(record)) {
    version_seen_ = true;
    if (phase_ == SeanetPhase::version) {
      ctx.cancel_timer(kResendTimer);
      enter_bbuser(ctx);
    }
  } else if (const auto* bb = std::get_if<protocol::SonarBBUser>(&record)) {
    if (phase_ == SeanetPhase::bbuser || phase_ == SeanetPhase::version) {
      bbuser_seen_ = true;
      dst_ = bb->is_dst;
      ctx.cancel_timer(kResendTimer);
      ctx.log().info("head is {}a DST, {} duplex", dst_ ? "" : "not ",
                     bb->full_duplex ? "full" : "half");
    }
  }
}

void SeanetDriver::on_alive(const SonarAlive& a, DriverContext& ctx) {
  const bool centred = a.has(SonarAlive::kCentred);
  const bool motoring = a.has(SonarAlive::kMotoring);
  const bool sent_cfg = a.has(SonarAlive::kSentCfg);
  const bool no_params = a.has(SonarAlive::kNoParams);
  switch (phase_) {
    case SeanetPhase::listening:
      if (options_.reboot_on_connect) {
        enter_rebooting(ctx, true);
      } else if (centred && !motoring) {
        enter_version(ctx);
      }
      break;
    case SeanetPhase::rebooting: {
      // §3: alives queued before the reboot took effect say nothing about the head after it.
      const bool settled =
          ctx.now().steady_ns - phase_since_ns_ >= ns_of(options_.timeouts.reboot_settle);
      if (settled && centred && !motoring && !sent_cfg) enter_version(ctx);
      break;
    }
    case SeanetPhase::version:
      break;
    case SeanetPhase::bbuser:
      // §3 expects NoParams = 1 and SentCfg = 1; a head that kept its parameters (no reboot)
      // says NoParams = 0, and gets ours next anyway.
      if (bbuser_seen_ && sent_cfg) enter_configuring(ctx, false);
      break;
    case SeanetPhase::configuring:
      if (!no_params) enter_scanning(ctx);
      break;
    case SeanetPhase::scanning:
      if (no_params) {
        ctx.count("head_resets");
        ctx.log().warn("the head lost its parameters while scanning (it rebooted)");
        plan_.reset();
        enter_rebooting(ctx, false);
      }
      break;
    case SeanetPhase::count_:
      break;
  }
}

void SeanetDriver::on_ping(protocol::SonarPing& ping, DriverContext& ctx) {
  ping.mounting = options_.decoder.mounting;  // one source of truth: the config
  if (phase_ != SeanetPhase::scanning) {
    // Published all the same; a head that pings before we asked is replaying or left over.
    ctx.count("head_data_outside_scanning");
    return;
  }
  if (check_hd_ctrl_ && plan_) {
    check_hd_ctrl_ = false;
    const auto want =
        static_cast<std::uint16_t>(plan_->command.hd_ctrl & seanet::hd_ctrl::kComparable);
    const auto got = static_cast<std::uint16_t>(ping.hd_ctrl & seanet::hd_ctrl::kComparable);
    if (want != got) {
      ctx.count("hd_ctrl_mismatch");
      ctx.log().warn(
          "the head reports HdCtrl 0x{:04X}, commanded 0x{:04X} (cont, adc8on, invert "
          "differ)",
          ping.hd_ctrl, plan_->command.hd_ctrl);
    }
  }
  if ((ping.head_status & seanet::head_status::kHdPwrLoss) != 0) {
    ctx.count("power_loss");
    plan_.reset();
    ctx.log().warn("head status HdPwrLoss: the head is in reset");
    enter_rebooting(ctx, false);
    return;
  }
  if (ping.motor_error()) {
    ctx.count("mot_err");
    mot_err_pending_ = true;
  }
  consecutive_timeouts_ = 0;
  // While scanning a request is always in flight (the next goes out as the last completes), so
  // §10's rule 4 (data with none in flight) cannot arise here; the probe below detects 2 replies.
  ++replies_;
  if (mode_ == 1 || replies_ >= 2) {
    if (mode_ == 0) {
      mode_ = 2;
      ctx.log().info("the head answers each mtSendData twice");
      ctx.set_state(DeviceState::streaming, "scanning, 2 replies per request");
    }
    if (replies_ >= 2) ctx.count("two_reply_requests");
    request_complete(ctx);
    return;
  }
  // First of possibly two replies: wait a little for the second.
  ctx.cancel_timer(kDataTimer);
  ctx.start_timer(kGapTimer, second_reply_gap());
}

// Data loop ---------------------------------------------------------------------------------

void SeanetDriver::send_request(DriverContext& ctx) {
  const std::int64_t ms_of_day = (ctx.now().utc_ns / 1'000'000) % kMsPerDay;  // McGill's choice
  outstanding_ = true;
  replies_ = 0;
  ctx.cancel_timer(kGapTimer);
  send(ctx, seanet::encode_send_data(static_cast<std::uint32_t>(ms_of_day)));
  ctx.start_timer(kDataTimer, data_timeout());
}

void SeanetDriver::request_complete(DriverContext& ctx) {
  outstanding_ = false;
  replies_ = 0;
  ctx.cancel_timer(kGapTimer);
  ctx.cancel_timer(kDataTimer);
  if (mot_err_pending_ &&
      ctx.now().steady_ns - last_reconfigure_ns_ >= ns_of(options_.timeouts.mot_err_interval)) {
    mot_err_pending_ = false;
    ctx.log().warn("head status MotErr: the motor lost sync; sending the parameters again");
    ctx.count("reconfigures");
    enter_configuring(ctx, true);
    return;
  }
  send_request(ctx);
}

void SeanetDriver::on_data_timeout(DriverContext& ctx) {
  ++consecutive_timeouts_;
  if (consecutive_timeouts_ > options_.max_re_requests) {
    restart_handshake(ctx, "data_timeouts",
                      fmt::format("no head data after {} requests", consecutive_timeouts_));
    return;
  }
  ctx.count("re_requests");
  send_request(ctx);
}

milliseconds SeanetDriver::data_timeout() const {
  return options_.head.stare ? options_.timeouts.stare_data : options_.timeouts.data;
}

milliseconds SeanetDriver::second_reply_gap() const {
  if (options_.timeouts.second_reply_gap.count() > 0) return options_.timeouts.second_reply_gap;
  // Two ping times: the echo (2R/c) plus the serial time of one scanline at the line's baud.
  const double range = plan_ ? plan_->covered_range_m : options_.head.range_m;
  const int nbins = plan_ ? plan_->nbins : seanet::kMaxBinsDst;
  const double echo_s = 2.0 * range / options_.head.speed_of_sound_mps;
  const double line_bytes = 45.0 + (options_.head.adc8 ? nbins : nbins / 2);
  const double line_s = line_bytes * 10.0 / static_cast<double>(options_.baud);
  const auto ping = std::chrono::duration<double>(echo_s + line_s);
  return std::chrono::duration_cast<milliseconds>(2 * ping) + kGapMargin;
}

void SeanetDriver::report_decoder_counters(DriverContext& ctx) {
  if (!decoder_) return;
  const seanet::DecoderCounters& now = decoder_->counters();
  auto report = [&](std::string_view name, std::uint64_t current, std::uint64_t& reported) {
    if (current > reported) ctx.count(name, current - reported);
    reported = current;
  };
  report("count_byte_unexpected", now.count_byte_unexpected, reported_.count_byte_unexpected);
  report("sequence_unexpected", now.sequence_unexpected, reported_.sequence_unexpected);
  report("adc8_status_mismatch", now.adc8_status_mismatch, reported_.adc8_status_mismatch);
  report("bbuser_unusual_length", now.bbuser_unusual_length, reported_.bbuser_unusual_length);
  report("host_commands_received", now.host_commands, reported_.host_commands);
}

}  // namespace cavemap::drivers::sonar
