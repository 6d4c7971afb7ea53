#pragma once
// The Tritech SeaNet sonar driver (registry name "seanet"): the boot handshake, the data loop
// and recovery of docs/protocols/seanet.md §3 and §10. docs/sonar.md describes the states and every
// choice.
//
//   listening --alive--> rebooting --centred, still, no cfg--> version --mtVersionData-->
//   bbuser --mtBBUserData, then alive with SentCfg--> configuring --alive with NoParams = 0-->
//   scanning (one mtSendData in flight; 1 or 2 replies per request, or detected)
//
// Recovery: MotErr in head data -> send the head command again; HdPwrLoss, or an alive that says
// NoParams while scanning (the head rebooted) -> wait for it to finish booting and handshake
// again; repeated data timeouts or a silent head -> handshake again; a lost port -> the session
// reopens it and the handshake starts over. Head data that arrives in any phase is published
// (a replayed log streams data whatever the daemon sends); only the loop's bookkeeping ignores it.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/head_params.hpp"

namespace cavemap::drivers::sonar {

using std::chrono::milliseconds;

// Every wait of the handshake and the data loop, with the values of docs/protocols/seanet.md §3.
struct SeanetTimeouts {
  milliseconds listen{3000};            // OPEN: "a few alive periods" (alive about once a second)
  milliseconds reboot_settle{1000};     // after mtReBoot: "then wait 1 s" before trusting alives
  milliseconds reboot{30000};           // ENSTA TIMEOUT_REBOOT
  milliseconds version_resend{1000};    // micron_driver_ros and SONIA resend once a second
  milliseconds version{4000};           // ENSTA TIMEOUT_MESSAGE_SEANET
  milliseconds bbuser_resend{4000};     // the per-message timeout again
  milliseconds bbuser{10000};           // ENSTA TIMEOUT_BBUSER
  milliseconds head_command{10000};     // ENSTA TIMEOUT_HEADCOMMAND, ROCK-orogen configure_timeout
  milliseconds reconfigure{1500};       // after a MotErr re-send: resume even if no alive confirms
  milliseconds data{1000};              // ROCK-orogen acquisition_timeout
  milliseconds stare_data{10000};       // LABUST ROS 2 driver, stare mode
  milliseconds second_reply_gap{0};     // 2-reply heads; 0 = from the head parameters and baud
  milliseconds silence{3000};           // no valid frame: the session shows "silent"
  milliseconds mot_err_interval{2000};  // at most one MotErr re-send per interval
};

struct SeanetOptions {
  protocol::seanet::HeadSettings head;
  protocol::seanet::DecoderOptions decoder;
  bool reboot_on_connect = true;
  int replies_per_request = 0;  // 1, 2, or 0 = detect (§10)
  int max_re_requests = 3;      // consecutive data timeouts before handshaking again
  unsigned baud = 115200;       // for the second-reply gap (serial time of a scanline)
  SeanetTimeouts timeouts;
};

enum class SeanetPhase : std::uint8_t {
  listening,
  rebooting,
  version,
  bbuser,
  configuring,
  scanning,
  count_,
};
inline constexpr EnumNames<SeanetPhase, 6> kSeanetPhaseNames{{{
    {SeanetPhase::listening, "listening"},
    {SeanetPhase::rebooting, "rebooting"},
    {SeanetPhase::version, "version"},
    {SeanetPhase::bbuser, "bbuser"},
    {SeanetPhase::configuring, "configuring"},
    {SeanetPhase::scanning, "scanning"},
}}};
static_assert(
    kSeanetPhaseNames.names_each_value_once(static_cast<std::size_t>(SeanetPhase::count_)));
[[nodiscard]] std::string_view phase_name(SeanetPhase phase);

class SeanetDriver final : public DeviceDriver {
 public:
  explicit SeanetDriver(SeanetOptions options);
  ~SeanetDriver() override;

  [[nodiscard]] std::string_view name() const override { return "seanet"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override;
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override;
  void on_open(DriverContext& ctx) override;
  void on_record(protocol::Record& record, DriverContext& ctx) override;
  void on_timer(int id, DriverContext& ctx) override;
  void on_silent(DriverContext& ctx) override;
  void on_close() override;
  // Only well-formed SeaNet host commands (docs/protocols/seanet.md §2 host -> head), one packet
  // per send.
  [[nodiscard]] bool may_send(protocol::Bytes bytes) const override;
  [[nodiscard]] milliseconds silence_timeout() const override { return options_.timeouts.silence; }

  // For status and tests.
  [[nodiscard]] SeanetPhase phase() const { return phase_; }
  [[nodiscard]] int replies_per_request() const { return mode_; }  // 0 while detecting
  [[nodiscard]] bool head_is_dst() const { return dst_; }
  [[nodiscard]] const std::optional<protocol::seanet::HeadPlan>& plan() const { return plan_; }
  [[nodiscard]] const SeanetOptions& options() const { return options_; }

  enum Timer : int { kPhaseTimer = 1, kResendTimer = 2, kDataTimer = 3, kGapTimer = 4 };

 private:
  class DecoderHandle;

  void enter_listening(DriverContext& ctx, std::string_view why);
  void enter_rebooting(DriverContext& ctx, bool send_reboot);
  void enter_version(DriverContext& ctx);
  void enter_bbuser(DriverContext& ctx);
  void enter_configuring(DriverContext& ctx, bool reconfigure);
  void enter_scanning(DriverContext& ctx);
  void restart_handshake(DriverContext& ctx, std::string_view counter, std::string_view why);

  void on_alive(const protocol::SonarAlive& alive, DriverContext& ctx);
  void on_ping(protocol::SonarPing& ping, DriverContext& ctx);
  void send_request(DriverContext& ctx);
  void request_complete(DriverContext& ctx);
  void on_data_timeout(DriverContext& ctx);
  void report_decoder_counters(DriverContext& ctx);
  [[nodiscard]] milliseconds data_timeout() const;
  [[nodiscard]] milliseconds second_reply_gap() const;
  void send(DriverContext& ctx, protocol::ByteVector bytes);

  SeanetOptions options_;
  std::shared_ptr<protocol::seanet::Decoder> decoder_;  // shared with the session's decoder
  protocol::seanet::DecoderCounters reported_;

  SeanetPhase phase_ = SeanetPhase::listening;
  std::int64_t phase_since_ns_ = 0;  // steady clock
  bool version_seen_ = false;
  bool bbuser_seen_ = false;
  bool dst_ = false;
  std::optional<protocol::seanet::HeadPlan> plan_;
  bool reconfiguring_ = false;
  bool check_hd_ctrl_ = false;

  // Data loop.
  int mode_ = 0;              // replies per request: 1, 2, or 0 while detecting
  int probes_single_ = 0;     // detecting: requests that got exactly one reply
  bool outstanding_ = false;  // an mtSendData is in flight
  int replies_ = 0;           // replies to the request in flight
  int consecutive_timeouts_ = 0;
  bool mot_err_pending_ = false;
  std::int64_t last_reconfigure_ns_ = 0;
};

// Reads the driver's keys from devices.<name> (docs/config.md, "driver seanet").
DriverFactory configure_seanet_driver(protocol::ConfigNode& node);
// The same, without a factory (for tests and tools).
[[nodiscard]] SeanetOptions read_seanet_options(protocol::ConfigNode& node);
// Its keys and their defaults ("mounting.inverted"; docs/config.md, driver `seanet`).
[[nodiscard]] protocol::KeyDefaults seanet_driver_keys();

}  // namespace cavemap::drivers::sonar
