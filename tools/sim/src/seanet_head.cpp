#include "cavemap/sim/seanet_head.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/protocol/seanet/replies.hpp"
#include "cavemap/sim/seanet_ping.hpp"

namespace cavemap::sim {
namespace {

namespace seanet = protocol::seanet;
using protocol::SonarAlive;

// docs/protocols/seanet.md §2: "WillSend" as in its alive vector.
constexpr std::uint8_t kWillSend = 0x80;
// Without alives while scanning, a head counts as scanning while requests keep coming.
constexpr auto kScanningQuiet = std::chrono::seconds(2);
constexpr std::size_t kCommandLogMax = 1000;
constexpr std::size_t kFpgaPayloadBytes = 8;  // layout not public (§2): opaque bytes
// A ping sent within this of its due time is on time: the event loop's own timer latency, far
// below a serial line's jitter.
constexpr auto kOnTime = std::chrono::microseconds(500);

// The version replies of the vectors of §2: the test program's for the DST, the
// 2005 SeaNet Pro log's for the older head.
protocol::SonarVersion version_of(SeanetModel model) {
  protocol::SonarVersion v;
  v.software_version = 0x31;
  v.info_bits = 0x11;
  v.node = seanet::kSonarNode;
  if (model == SeanetModel::micron_dst) {
    v.serial_number = 0x8C0D;
    v.program_length = 0xA883;
    v.checksum = 0x883C;
  } else {
    v.serial_number = 0;
    v.program_length = 0xB012;
    v.checksum = 0x2AEB;
  }
  return v;
}

std::uint64_t next_random(std::uint64_t& s) {  // xorshift64*
  s ^= s >> 12;
  s ^= s << 25;
  s ^= s >> 27;
  return s * 0x2545F4914F6CDD1DULL;
}

}  // namespace

struct SeanetHead::InputSink final : protocol::FrameSink {
  SeanetHead& head;
  explicit InputSink(SeanetHead& h) : head(h) {}
  void on_frame(const protocol::Frame& f) override { head.on_command(f.bytes); }
};

tl::expected<std::unique_ptr<SeanetHead>, std::error_code> SeanetHead::create(
    boost::asio::io_context& io, SeanetHeadOptions options) {
  // What the head sees: a simulated world's (world/world_sonar.hpp), or a test's scene.
  if (!options.scene) return tl::unexpected(std::make_error_code(std::errc::invalid_argument));
  auto endpoint = PtyEndpoint::create(io, {options.link, options.baud, 1 << 20});
  if (!endpoint) return tl::unexpected(endpoint.error());
  auto head = std::make_unique<SeanetHead>(io, std::move(options), std::move(*endpoint));
  head->power_on();
  return head;
}

SeanetHead::SeanetHead(boost::asio::io_context& io, SeanetHeadOptions options,
                       std::unique_ptr<PtyEndpoint> endpoint)
    : options_(std::move(options)),
      endpoint_(std::move(endpoint)),
      alive_timer_(io),
      power_timer_(io),
      config_timer_(io),
      ping_timer_(io),
      motor_(options_.sector_turn.value_or(
          options_.model == SeanetModel::micron_dst ? SectorTurn::dst : SectorTurn::repeat_2005)),
      rng_(options_.seed * 0x9E3779B97F4A7C15ULL + 1) {
  if (options_.replies_per_request < 1) options_.replies_per_request = 1;
  if (options_.replies_per_request > 2) options_.replies_per_request = 2;
  std::weak_ptr<bool> alive = alive_;
  endpoint_->on_receive([this, alive](protocol::Bytes bytes, protocol::RxTime) {
    if (!alive.expired()) on_input(bytes);
  });
}

SeanetHead::~SeanetHead() {
  *alive_ = false;
  alive_timer_.cancel();
  power_timer_.cancel();
  config_timer_.cancel();
  ping_timer_.cancel();
}

// Power ---------------------------------------------------------------------------------------

void SeanetHead::power_on() {
  power_ = Power::booting;
  powered_at_ = std::chrono::steady_clock::now();
  alives_enabled_ = true;
  version_sent_ = false;
  bbuser_sent_ = false;
  params_.reset();
  spinning_up_ = false;
  busy_ = false;
  request_pending_ = false;
  replies_left_ = 0;
  pinging_ = false;
  late_by_ = {};
  motor_lost_sync_ = false;
  bearing_error_ = 0;
  input_framer_.reset();
  alive_timer_.cancel();
  config_timer_.cancel();
  ping_timer_.cancel();
  std::weak_ptr<bool> alive = alive_;
  power_timer_.expires_after(options_.boot_time);
  power_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    power_ = Power::centring;
    send_alive();
    arm_alive_timer();
    power_timer_.expires_after(options_.centring_time);
    power_timer_.async_wait([this, alive](boost::system::error_code ec2) {
      if (ec2 || alive.expired()) return;
      power_ = Power::ready;
      seanet::HeadCommand centre;  // the transducer rests ahead after centring
      centre.hd_ctrl = seanet::hd_ctrl::kCont;
      motor_.configure(centre, seanet::kBearingAhead);
    });
  });
}

void SeanetHead::reboot_now() {
  ++stats_.reboots;
  power_on();
}

std::uint32_t SeanetHead::head_time_ms() const {
  return static_cast<std::uint32_t>(
      std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - powered_at_)
          .count());
}

std::uint8_t SeanetHead::head_inf() const {
  if (power_ == Power::booting) return 0;
  if (power_ == Power::centring) {
    return SonarAlive::kInCentre | SonarAlive::kMotoring | SonarAlive::kMotorOn | SonarAlive::kDir |
           SonarAlive::kNoParams;
  }
  std::uint8_t bits = SonarAlive::kMotorOn;
  if (!params_) bits |= SonarAlive::kCentred;
  if (!params_ || spinning_up_) bits |= SonarAlive::kNoParams;
  if (spinning_up_ || pinging_) bits |= SonarAlive::kMotoring;
  if (pinging_) bits |= SonarAlive::kInScan;
  if (params_ && motor_.scan_right()) bits |= SonarAlive::kDir;
  if (bbuser_sent_) bits |= SonarAlive::kSentCfg;
  return bits;
}

// Alives --------------------------------------------------------------------------------------

void SeanetHead::arm_alive_timer() {
  std::weak_ptr<bool> alive = alive_;
  alive_timer_.expires_after(options_.alive_period);
  alive_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    const bool scanning =
        pinging_ && std::chrono::steady_clock::now() - last_request_ < kScanningQuiet;
    if (!scanning) pinging_ = false;
    if (power_ != Power::booting && (options_.alives_while_scanning || !scanning)) send_alive();
    arm_alive_timer();
  });
}

void SeanetHead::send_alive() {
  if (!alives_enabled_) return;
  SonarAlive a;
  a.will_send = kWillSend;
  a.head_time_ms = head_time_ms();
  a.motor_position = static_cast<std::uint16_t>(
      (motor_.position() + bearing_error_ + seanet::kBearingUnitsPerTurn) %
      seanet::kBearingUnitsPerTurn);
  a.head_inf = head_inf();
  ++stats_.alives;
  emit(seanet::encode_alive(a));
}

// Input ---------------------------------------------------------------------------------------

void SeanetHead::on_input(protocol::Bytes bytes) {
  // A stalled or booting head hears nothing.
  if (silent_ || power_ == Power::booting) return;
  InputSink sink(*this);
  input_framer_.feed(bytes, {}, sink);
}

void SeanetHead::on_command(protocol::Bytes packet) {
  auto parsed = seanet::parse_host_command(packet);
  if (!parsed) {
    ++stats_.bad_input;
    return;
  }
  const std::uint8_t type = packet[seanet::kOffType];
  ++stats_.commands[type];
  if (stats_.command_log.size() < kCommandLogMax) stats_.command_log.push_back(type);

  if (const auto* simple = std::get_if<seanet::SimpleCommand>(&*parsed)) {
    switch (simple->type) {
      case seanet::MessageType::reboot:
        ++stats_.reboots;
        power_on();
        return;
      case seanet::MessageType::send_version:
        version_sent_ = true;
        emit(seanet::encode_version(version_of(options_.model)));
        return;
      case seanet::MessageType::send_bbuser: {
        const auto payload = seanet::make_bbuser_payload(is_dst(), options_.full_duplex);
        emit(seanet::encode_bbuser(payload));
        if (is_dst()) {
          // §2: a DST follows BBUser with its FPGA calibration and version data.
          const protocol::ByteVector opaque(kFpgaPayloadBytes, 0);
          emit(seanet::encode_other(static_cast<std::uint8_t>(seanet::MessageType::fpga_cal_data),
                                    opaque));
          emit(seanet::encode_other(
              static_cast<std::uint8_t>(seanet::MessageType::fpga_version_data), opaque));
        }
        bbuser_sent_ = true;
        return;
      }
      case seanet::MessageType::stop_alives:
        alives_enabled_ = false;
        return;
      default:
        return;
    }
  }
  if (std::holds_alternative<seanet::SendDataCommand>(*parsed)) {
    if (power_ != Power::ready || !params_ || spinning_up_) {
      ++stats_.ignored_requests;
      return;
    }
    last_request_ = std::chrono::steady_clock::now();
    if (busy_) {
      ++stats_.overlapping_requests;
      request_pending_ = true;
      return;
    }
    start_request();
    return;
  }
  if (const auto* cmd = std::get_if<seanet::HeadCommand>(&*parsed)) {
    if (power_ != Power::ready || (options_.strict && !(version_sent_ && bbuser_sent_))) {
      ++stats_.ignored_head_commands;
      return;
    }
    take_head_command(*cmd);
    return;
  }
  if (const auto* gain = std::get_if<seanet::GainCommand>(&*parsed)) {
    if (!params_) {
      ++stats_.ignored_head_commands;
      return;
    }
    params_->ad_span = gain->ad_span[0];
    params_->ad_low = gain->ad_low[0];
    params_->igain[0] = gain->igain[0];
    params_->igain[1] = gain->igain[1];
    params_->slope[0] = gain->slope[0];
    params_->slope[1] = gain->slope[1];
    return;
  }
  if (std::holds_alternative<seanet::ScanReverseCommand>(*parsed)) {
    if (params_) motor_.reverse();
  }
}

void SeanetHead::take_head_command(const seanet::HeadCommand& c) {
  params_ = c;
  motor_lost_sync_ = false;  // the parameters re-synchronise the motor
  bearing_error_ = 0;
  motor_.configure(c, motor_.position());
  spinning_up_ = true;
  busy_ = false;
  request_pending_ = false;
  ping_timer_.cancel();
  std::weak_ptr<bool> alive = alive_;
  config_timer_.expires_after(options_.configure_time);
  config_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    spinning_up_ = false;
  });
}

// Pings ---------------------------------------------------------------------------------------

milliseconds SeanetHead::ping_duration() const {
  if (!params_) return milliseconds(1);
  // The echo from the far end of the range (NBins * ADInterval * 640 ns) and the motor step
  // (MoTime in 10 us units per step unit), plus a millisecond of processing.
  const double echo_s = params_->nbins * params_->ad_interval * seanet::kAdIntervalSeconds;
  const double motor_s = params_->step * params_->mo_time * 10e-6;
  const double scale = options_.time_scale > 0.0 ? options_.time_scale : 1.0;
  return milliseconds(1) + std::chrono::duration_cast<milliseconds>(
                               std::chrono::duration<double>((echo_s + motor_s) / scale));
}

void SeanetHead::start_request() {
  busy_ = true;
  replies_left_ = options_.replies_per_request;
  ping_after_delay();
}

void SeanetHead::render_into(Rendered& r, const MotorStep& step,
                             std::chrono::steady_clock::time_point at) {
  const seanet::HeadCommand& c = *params_;
  SceneRequest request = scene_request(
      c, step.bearing, seanet::bin_length_for(c.ad_interval, options_.speed_of_sound_mps),
      ping_index_);
  request.time_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(at.time_since_epoch()).count();
  r.intensities.resize(c.nbins);
  const auto t0 = std::chrono::steady_clock::now();
  options_.scene->render(request, r.intensities);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.render_s += took;
  stats_.render_max_s = std::max(stats_.render_max_s, took);
  r.bearing = step.bearing;
  r.ping_index = ping_index_;
  r.valid = true;
}

void SeanetHead::ping_after_delay() {
  // A real head listens for the echo and steps its motor during the ping's duration: the
  // simulated one renders the echo in that time, at the pose of the moment the ping is due, so
  // a render shorter than the duration costs no time at all.
  const auto now = std::chrono::steady_clock::now();
  due_after_ = ping_duration();
  const auto made_up = std::min(late_by_, due_after_);
  if (late_by_ > made_up && due_after_ > std::chrono::steady_clock::duration::zero()) {
    stats_.pings_lost += std::chrono::duration<double>(late_by_ - made_up) / due_after_;
  }
  late_by_ = {};
  due_ = now + due_after_ - made_up;
  next_.valid = false;
  if (params_ && power_ == Power::ready) {
    SeanetMotor ahead = motor_;  // the motor moves when the ping is sent
    render_into(next_, ahead.next(), due_);
  }
  std::weak_ptr<bool> alive = alive_;
  ping_timer_.expires_at(due_);
  ping_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    ping();
  });
}

void SeanetHead::ping() {
  if (!params_ || power_ != Power::ready) {
    busy_ = false;
    return;
  }
  const seanet::HeadCommand& c = *params_;
  const MotorStep step = motor_.next();

  protocol::SonarPing p =
      ping_for_step(c, step, is_dst() ? seanet::kHeadTypeDst : seanet::kHeadTypeImaging);
  if (motor_lost_sync_) p.head_status |= seanet::head_status::kMotErr;
  // A motor that lost sync reports a bearing off from where the transducer really points.
  p.bearing =
      static_cast<std::uint16_t>((step.bearing + bearing_error_ % seanet::kBearingUnitsPerTurn +
                                  seanet::kBearingUnitsPerTurn) %
                                 seanet::kBearingUnitsPerTurn);

  // What was rendered ahead is this ping's unless something turned the motor meanwhile (a
  // scan reversal): then it is rendered now.
  if (!next_.valid || next_.bearing != step.bearing || next_.ping_index != ping_index_ ||
      next_.intensities.size() != c.nbins) {
    render_into(next_, step, std::chrono::steady_clock::now());
  }
  p.intensities = std::move(next_.intensities);
  next_.valid = false;
  ++ping_index_;
  const auto late = std::chrono::steady_clock::now() - due_;
  if (late > std::chrono::steady_clock::duration::zero()) late_by_ += late;
  if (late > kOnTime) {
    ++stats_.pings_late;
    stats_.late_s += std::chrono::duration<double>(late).count();
  }

  pinging_ = true;
  ++stats_.pings;
  emit(seanet::encode_head_data(p, options_.nibble_order));
  if (--replies_left_ > 0) {
    ping_after_delay();
    return;
  }
  busy_ = false;
  if (request_pending_) {
    request_pending_ = false;
    start_request();
  }
}

// Output and faults -------------------------------------------------------------------------

void SeanetHead::emit(protocol::ByteVector packet) {
  if (silent_) return;
  if (corrupt_next_ && packet.size() > 4) {
    corrupt_next_ = false;
    // The last hex digit changes: hex and binary length no longer agree.
    packet[4] = packet[4] == '0' ? '1' : '0';
  }
  if (drop_next_ > 0 && packet.size() > 2) {
    const std::size_t n = std::min(drop_next_, packet.size() - 2);
    drop_next_ = 0;
    const auto from = packet.begin() + static_cast<std::ptrdiff_t>((packet.size() - n) / 2);
    packet.erase(from, from + static_cast<std::ptrdiff_t>(n));
  }
  stats_.bytes_out += packet.size();
  endpoint_->write(packet);
}

void SeanetHead::inject_garbage(std::size_t bytes) {
  protocol::ByteVector g(bytes);
  for (auto& b : g) {
    const std::uint64_t r = next_random(rng_);
    // Line noise with a bias towards what fools framers: '@' and hex digits.
    switch (r & 7) {
      case 0:
        b = seanet::kStartByte;
        break;
      case 1:
        b = static_cast<std::uint8_t>("0123456789ABCDEF"[(r >> 8) & 15]);
        break;
      default:
        b = static_cast<std::uint8_t>(r >> 16);
    }
  }
  stats_.bytes_out += g.size();
  endpoint_->write(g);
}

void SeanetHead::drop_bytes_next(std::size_t bytes) {
  drop_next_ = bytes;
}

void SeanetHead::corrupt_length_next() {
  corrupt_next_ = true;
}

void SeanetHead::set_silent(bool silent) {
  silent_ = silent;
}

void SeanetHead::inject_motor_error(int bearing_error) {
  motor_lost_sync_ = true;
  bearing_error_ = bearing_error;
}

}  // namespace cavemap::sim
