#include "nmea_line_output.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "cavemap/drivers/usb/usb_discovery.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

constexpr auto kReopenAfter = std::chrono::seconds(2);

}  // namespace

NmeaLineOutput::NmeaLineOutput(boost::asio::io_context& io, const NmeaOutputConfig& config,
                               Kind kind)
    : io_(io), config_(config), kind_(kind), log_(log::get("nmea")) {}

NmeaLineOutput::~NmeaLineOutput() {
  stop();
}

std::string NmeaLineOutput::device_at(const std::string& path) const {
  if (auto d = same_device_path(path, config_.device_paths)) return *d;
  for (const drivers::usb::UsbMatch& m : config_.device_usb) {
    std::error_code ec;
    const auto tty = drivers::usb::find(m, ec);
    if (!tty) continue;
    const std::string dev = (m.dev_root / tty->tty).string();
    if (same_device_path(path, {dev})) return dev + " (" + m.describe() + ")";
  }
  return {};
}

void NmeaLineOutput::start() {
  running_ = true;
  if (kind_ == Kind::serial) {
    open_serial();
  } else {
    open_pty();
  }
}

void NmeaLineOutput::open_serial() {
  next_open_ = std::chrono::steady_clock::now() + kReopenAfter;
  if (const std::string dev = device_at(config_.serial_path); !dev.empty()) {
    ++refused_;
    state_ = "refused";
    message_ = fmt::format("{} is the device {}: not writing NMEA to it", config_.serial_path, dev);
    log_->error("{}", message_);
    return;
  }
  drivers::SerialSettings s;
  s.path = config_.serial_path;
  s.baud = config_.serial_baud;
  s.max_queued_bytes = 4096;  // seconds of sentences at 4800 baud; more is stale
  auto t = drivers::SerialTransport::open(io_, s);
  if (!t) {
    const std::string msg = fmt::format("cannot open {}: {}", s.describe(), t.error().message());
    if (msg != message_) log_->warn("{}; retrying", msg);
    state_ = "absent";
    message_ = msg;
    return;
  }
  serial_ = *t;
  ++opens_;
  state_ = "open";
  message_ = s.describe();
  log_->info("writing NMEA 0183 to {}", s.describe());
  serial_->start({nullptr, [](protocol::Bytes, protocol::RxTime) {},
                  [this](std::error_code ec, const std::string& what) {
                    state_ = "absent";
                    message_ = fmt::format("{}: {}", what, ec.message());
                    log_->warn("serial output {}: {}; reopening", config_.serial_path, message_);
                    serial_.reset();
                  }});
}

void NmeaLineOutput::open_pty() {
  std::error_code ec;
  if (const std::string dev = device_at(config_.pty_link); !dev.empty()) {
    ++refused_;
    state_ = "refused";
    message_ =
        fmt::format("{} is the device {}: not replacing it with a pty", config_.pty_link, dev);
    log_->error("{}", message_);
    return;
  }
  const int fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0 || ::grantpt(fd) != 0 || ::unlockpt(fd) != 0) {
    message_ = fmt::format("cannot create a pty: {}", std::strerror(errno));
    state_ = "error";
    log_->error("{}", message_);
    if (fd >= 0) ::close(fd);
    return;
  }
  char name[128] = {};
  if (::ptsname_r(fd, name, sizeof name) != 0) {
    message_ = fmt::format("cannot name the pty: {}", std::strerror(errno));
    state_ = "error";
    ::close(fd);
    return;
  }
  // Open and close the slave once: from then on the master reports a hang-up (POLLHUP) while
  // no reader has it open, which is how write() knows to flush instead of queueing.
  if (const int slave = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC); slave >= 0) ::close(slave);
  // Raw: the sentences' CR LF go through as they are (the slave shares these settings).
  termios tio{};
  if (::tcgetattr(fd, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(fd, TCSANOW, &tio);
  }
  const std::filesystem::path link = config_.pty_link;
  // Only a symlink is replaced (a stale one from a previous run): a file or a device at that
  // path is someone else's.
  const auto existing = std::filesystem::symlink_status(link, ec);
  if (std::filesystem::exists(existing) && !std::filesystem::is_symlink(existing)) {
    message_ = fmt::format("{} exists and is not a symlink: not replacing it", link.string());
    state_ = "refused";
    ++refused_;
    log_->error("{}", message_);
    ::close(fd);
    return;
  }
  std::filesystem::remove(link, ec);
  std::filesystem::create_symlink(name, link, ec);
  if (ec) {
    message_ = fmt::format("cannot link {} to {}: {}", link.string(), name, ec.message());
    state_ = "error";
    log_->error("{}", message_);
    ::close(fd);
    return;
  }
  pty_master_ = fd;
  pty_slave_ = name;
  ++opens_;
  state_ = "open";
  message_ = fmt::format("{} -> {}", link.string(), name);
  log_->info("writing NMEA 0183 to the pty {}", message_);
}

void NmeaLineOutput::close_pty() {
  if (pty_master_ < 0) return;
  ::close(pty_master_);
  pty_master_ = -1;
  std::error_code ec;
  // Only our own link: the path may have been replaced since.
  if (std::filesystem::read_symlink(config_.pty_link, ec) == pty_slave_ && !ec) {
    std::filesystem::remove(config_.pty_link, ec);
  }
}

void NmeaLineOutput::write(const std::string& text) {
  if (!running_) return;
  if (kind_ == Kind::serial) {
    if (!serial_ && state_ != "refused" && std::chrono::steady_clock::now() >= next_open_) {
      open_serial();
    }
    if (!serial_) return;
    if (serial_->send(protocol::ByteVector(text.begin(), text.end()))) {
      bytes_out_ += text.size();
    } else {
      ++writes_dropped_;
    }
    return;
  }
  if (pty_master_ < 0) return;
  pollfd p{pty_master_, POLLOUT, 0};
  if (::poll(&p, 1, 0) < 0 || (p.revents & POLLHUP) != 0) {
    // Nobody has the slave open: what is buffered now would greet the next reader as news.
    ::tcflush(pty_master_, TCIOFLUSH);
    ++writes_no_reader_;
    return;
  }
  const ssize_t n = ::write(pty_master_, text.data(), text.size());
  if (n == static_cast<ssize_t>(text.size())) {
    bytes_out_ += text.size();
  } else {
    // A reader that stopped reading: the tty buffer is full. A torn sentence fails its
    // checksum at the reader, which is what NMEA readers expect of a noisy line.
    ++writes_dropped_;
    if (n > 0) bytes_out_ += static_cast<std::uint64_t>(n);
  }
}

void NmeaLineOutput::stop() {
  if (!running_) return;
  running_ = false;
  if (serial_) serial_->close();
  serial_.reset();
  close_pty();
  state_ = "closed";
}

nlohmann::json NmeaLineOutput::status() const {
  nlohmann::json j = {{"path", kind_ == Kind::serial ? config_.serial_path : config_.pty_link},
                      {"state", state_},
                      {"message", message_},
                      {"opens", opens_},
                      {"bytes_out", bytes_out_},
                      {"writes_dropped", writes_dropped_},
                      {"refused", refused_}};
  if (kind_ == Kind::pty) j["writes_no_reader"] = writes_no_reader_;
  return j;
}

}  // namespace cavemap::daemon
