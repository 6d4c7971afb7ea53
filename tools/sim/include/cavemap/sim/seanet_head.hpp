#pragma once
// A simulated Tritech SeaNet head on a pseudo-terminal (docs/protocols/seanet.md §3, §9, §10, §11),
// for the tests and `cavemap sim`. It reads host commands with the production framer and parser,
// and writes only what the production encoders produce; PtyEndpoint paces its output at the baud.
//
// Life of the head:
//   power on / mtReBoot -> silent for boot_time -> alives with InCentre|Motoring|MotorOn|NoParams
//   for centring_time -> alives Centred|MotorOn|NoParams (ready) -> mtSendVersion: version;
//   mtSendBBUser: BBUser (+ FPGA calibration and version on a DST), SentCfg from then on ->
//   mtHeadCommand: parameters taken (strict mode: only after version and BBUser); the motor
//   spins up for configure_time (Motoring) and NoParams clears -> mtSendData: 1 or 2 pings,
//   each after the echo time plus the motor step, stepping the motor (SeanetMotor).
// Alives about once a second throughout (unless mtStopAlives, or alives_while_scanning off).
//
// Faults, each reproducing something real heads or cables do: garbage bytes, dropped bytes and a
// corrupted length in the next packet, a silent head (stalled firmware, §15.14), a motor that
// loses sync (MotErr until parameters are sent again, with the image rotated), a reboot in
// mid-scan (power glitch), and the cable pulled and put back (hangup / reappear).

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/seanet_motor.hpp"
#include "cavemap/sim/sonar_scene.hpp"

namespace cavemap::sim {

using std::chrono::milliseconds;

enum class SeanetModel : std::uint8_t {
  micron_dst,    // HdType 0x11, BBUser byte 19 = 0x0F, FPGA messages, DST sector turns
  seaking_2005,  // HdType 0x02, not a DST, the 2005 head's sector turns
};

struct SeanetHeadOptions {
  std::filesystem::path link;  // symlink the host opens (empty: use path())
  unsigned baud = 115200;      // output pacing; 0 = as fast as the pty takes it
  SeanetModel model = SeanetModel::micron_dst;
  bool strict = true;           // head commands only after mtSendVersion and mtSendBBUser (ENSTA)
  int replies_per_request = 1;  // 1 or 2 pings per mtSendData (§10)
  std::optional<SectorTurn> sector_turn;  // default: the model's
  protocol::seanet::NibbleOrder nibble_order = protocol::seanet::NibbleOrder::high_first;
  bool full_duplex = false;            // reported in BBUser
  bool alives_while_scanning = true;   // the real 2017 DST sent none while scanning (§3)
  milliseconds alive_period{1000};     // "It should come every 1 second" (ENSTA)
  milliseconds boot_time{800};         // silent after power-on or mtReBoot
  milliseconds centring_time{1500};    // InCentre before Centred
  milliseconds configure_time{600};    // mtHeadCommand -> NoParams clears (motor spin-up)
  double speed_of_sound_mps = 1500.0;  // the water's, for the echo time of each ping
  // The head's clock against real time: a survey played at N x real time (`cavemap sim
  // --speed N`) needs a head that pings N times as often, or each scan would see 1/N of a turn.
  // The echo and motor times of every ping are divided by it (boot and handshake times are not).
  double time_scale = 1.0;
  std::shared_ptr<SonarScene> scene;  // required (create() refuses none)
  std::uint64_t seed = 1;             // noise, garbage and dropped bytes
};

struct SeanetHeadStats {
  std::map<std::uint8_t, std::uint64_t> commands;  // host commands received, by type
  std::vector<std::uint8_t> command_log;           // their types, in order (first 1000)
  std::uint64_t bad_input = 0;                     // frames that are not well-formed host commands
  std::uint64_t ignored_head_commands = 0;         // strict mode before version/BBUser, or booting
  std::uint64_t ignored_requests = 0;      // mtSendData with no parameters, or while booting
  std::uint64_t overlapping_requests = 0;  // mtSendData while the last was still being served
  std::uint64_t pings = 0;
  // Keeping time. Each ping is due ping_duration (echo and motor time, over the time scale)
  // after its request; the head renders it while that time runs. A ping sent after it was due
  // is late (the machine woke the head late, or the render was slow). A real head is never
  // late, so the simulated one makes the time up: the next ping is due that much sooner, up to
  // its whole duration, and the host sees the real head's ping rate however the machine
  // schedules the simulator. Lateness beyond a whole ping cannot be made up: it is time in which
  // a head that kept up would have sent more, so pings_lost adds it up over the ping duration
  // and pings + pings_lost is what the host's requests commanded.
  std::uint64_t pings_late = 0;
  double late_s = 0.0;
  double pings_lost = 0.0;
  double render_s = 0.0;      // time spent rendering (the scene's render calls)
  double render_max_s = 0.0;  // the slowest single render
  std::uint64_t alives = 0;
  std::uint64_t reboots = 0;
  std::uint64_t bytes_out = 0;
};

class SeanetHead {
 public:
  static tl::expected<std::unique_ptr<SeanetHead>, std::error_code> create(
      boost::asio::io_context& io, SeanetHeadOptions options);
  ~SeanetHead();
  SeanetHead(const SeanetHead&) = delete;
  SeanetHead& operator=(const SeanetHead&) = delete;

  [[nodiscard]] std::string path() const { return endpoint_->path(); }
  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }

  // Faults.
  void inject_garbage(std::size_t bytes);      // random bytes now, between packets
  void drop_bytes_next(std::size_t bytes);     // the next packet loses bytes from its middle
  void corrupt_length_next();                  // the next packet's hex length disagrees
  void set_silent(bool silent);                // no output, input ignored
  void inject_motor_error(int bearing_error);  // MotErr until a head command; image rotated
  void reboot_now();                           // power glitch: as an mtReBoot, mid-whatever
  void hangup() { endpoint_->hangup(); }
  std::error_code reappear() { return endpoint_->reappear(); }

  // Observation.
  [[nodiscard]] const SeanetHeadStats& stats() const { return stats_; }
  [[nodiscard]] bool configured() const { return params_.has_value() && !spinning_up_; }
  [[nodiscard]] const std::optional<protocol::seanet::HeadCommand>& params() const {
    return params_;
  }
  [[nodiscard]] std::uint8_t head_inf() const;
  [[nodiscard]] const SeanetMotor& motor() const { return motor_; }
  [[nodiscard]] const SeanetHeadOptions& options() const { return options_; }

  SeanetHead(boost::asio::io_context& io, SeanetHeadOptions options,
             std::unique_ptr<PtyEndpoint> endpoint);

 private:
  enum class Power { booting, centring, ready };

  void power_on();
  void on_input(protocol::Bytes bytes);
  void on_command(protocol::Bytes packet);
  void take_head_command(const protocol::seanet::HeadCommand& command);
  void start_request();
  void ping_after_delay();
  void ping();
  // The next ping's intensities, rendered ahead of its due time at that time's pose.
  struct Rendered {
    bool valid = false;
    std::uint16_t bearing = 0;
    std::uint64_t ping_index = 0;
    std::vector<std::uint8_t> intensities;
  };
  void render_into(Rendered& r, const MotorStep& step, std::chrono::steady_clock::time_point at);
  void send_alive();
  void arm_alive_timer();
  void emit(protocol::ByteVector packet);
  [[nodiscard]] milliseconds ping_duration() const;
  [[nodiscard]] std::uint32_t head_time_ms() const;
  [[nodiscard]] bool is_dst() const { return options_.model == SeanetModel::micron_dst; }

  struct InputSink;

  SeanetHeadOptions options_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  protocol::seanet::Framer input_framer_;
  boost::asio::steady_timer alive_timer_;
  boost::asio::steady_timer power_timer_;
  boost::asio::steady_timer config_timer_;
  boost::asio::steady_timer ping_timer_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);

  Power power_ = Power::booting;
  std::chrono::steady_clock::time_point powered_at_;
  bool alives_enabled_ = true;
  bool version_sent_ = false;
  bool bbuser_sent_ = false;
  std::optional<protocol::seanet::HeadCommand> params_;
  bool spinning_up_ = false;
  SeanetMotor motor_;
  bool busy_ = false;             // serving a request
  bool request_pending_ = false;  // one more request arrived while busy
  int replies_left_ = 0;
  std::uint64_t ping_index_ = 0;
  Rendered next_;                                    // rendered for the ping now due
  std::chrono::steady_clock::time_point due_{};      // when it is due
  std::chrono::steady_clock::duration due_after_{};  // its ping duration
  std::chrono::steady_clock::duration late_by_{};    // lateness not yet made up
  bool pinging_ = false;                             // InScan
  std::chrono::steady_clock::time_point last_request_{};

  // Faults.
  bool silent_ = false;
  std::size_t drop_next_ = 0;
  bool corrupt_next_ = false;
  bool motor_lost_sync_ = false;
  int bearing_error_ = 0;
  std::uint64_t rng_;

  SeanetHeadStats stats_;
};

}  // namespace cavemap::sim
