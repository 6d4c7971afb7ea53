#include "cavemap/sim/pty_endpoint.hpp"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "cavemap/drivers/clock.hpp"

namespace cavemap::sim {
namespace {

std::error_code errno_code() {
  return {errno, std::generic_category()};
}
constexpr auto kPumpTick = std::chrono::milliseconds(2);

}  // namespace

tl::expected<std::unique_ptr<PtyEndpoint>, std::error_code> PtyEndpoint::create(
    boost::asio::io_context& io, Options options) {
  auto p = std::make_unique<PtyEndpoint>(io, std::move(options));
  if (auto ec = p->open_pty()) return tl::unexpected(ec);
  return p;
}

PtyEndpoint::PtyEndpoint(boost::asio::io_context& io, Options options)
    : io_(io), options_(std::move(options)), pump_timer_(io) {}

PtyEndpoint::~PtyEndpoint() {
  *alive_ = false;
  // The link goes with the device, unless another endpoint has taken its name since.
  if (!options_.link.empty() && !slave_name_.empty()) {
    std::error_code ec;
    if (std::filesystem::read_symlink(options_.link, ec) == slave_name_ && !ec) {
      std::filesystem::remove(options_.link, ec);
    }
  }
  close_pty();
}

std::string PtyEndpoint::path() const {
  return options_.link.empty() ? slave_name_ : options_.link.string();
}

std::error_code PtyEndpoint::open_pty() {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return errno_code();
  // Raw on the slave side: no echo, no line editing, no CR/LF translation. The host sets its
  // own modes when it opens, but bytes must not be mangled before that either.
  termios tio{};
  if (::tcgetattr(slave, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(slave, TCSANOW, &tio);
  }
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  ::fcntl(master, F_SETFD, FD_CLOEXEC);
  ::fcntl(slave, F_SETFD, FD_CLOEXEC);
  slave_fd_ = slave;
  slave_name_ = name;
  master_ = std::make_unique<boost::asio::posix::stream_descriptor>(io_, master);
  if (!options_.link.empty()) {
    std::error_code ec;
    std::filesystem::remove(options_.link, ec);
    std::filesystem::create_symlink(slave_name_, options_.link, ec);
    if (ec) {
      close_pty();
      return ec;
    }
  }
  pace_origin_ = std::chrono::steady_clock::now();
  paced_bytes_ = 0;
  read_more();
  if (!backlog_.empty()) schedule_pump(std::chrono::microseconds(0));
  return {};
}

void PtyEndpoint::close_pty() {
  read_pending_ = false;
  if (master_) {
    boost::system::error_code ignored;
    master_->cancel(ignored);
    master_->close(ignored);
    master_.reset();
  }
  if (slave_fd_ >= 0) {
    ::close(slave_fd_);
    slave_fd_ = -1;
  }
  waiting_writable_ = false;
}

void PtyEndpoint::hangup() {
  close_pty();
  if (!options_.link.empty()) {
    std::error_code ec;
    std::filesystem::remove(options_.link, ec);
  }
}

std::error_code PtyEndpoint::reappear() {
  if (master_) return {};
  return open_pty();
}

void PtyEndpoint::set_reading(bool reading) {
  reading_ = reading;
  if (reading_) read_more();
}

void PtyEndpoint::read_more() {
  if (!master_ || !reading_ || read_pending_) return;
  std::weak_ptr<bool> alive = alive_;
  auto* master = master_.get();
  read_pending_ = true;
  master->async_read_some(boost::asio::buffer(read_buffer_),
                          [this, alive, master](boost::system::error_code ec, std::size_t n) {
                            if (alive.expired()) return;
                            if (master != master_.get()) return;
                            read_pending_ = false;
                            if (ec) return;
                            bytes_received_ += n;
                            if (on_receive_) {
                              on_receive_(protocol::Bytes(read_buffer_.data(), n), drivers::now());
                            }
                            if (master == master_.get()) read_more();
                          });
}

void PtyEndpoint::write(protocol::Bytes bytes) {
  backlog_.insert(backlog_.end(), bytes.begin(), bytes.end());
  if (backlog_.size() > options_.max_backlog) {
    // A UART does not buffer forever: the oldest bytes are lost, and counted.
    const std::size_t excess = backlog_.size() - options_.max_backlog;
    backlog_.erase(backlog_.begin(), backlog_.begin() + static_cast<std::ptrdiff_t>(excess));
    bytes_dropped_ += excess;
  }
  if (master_ && !pump_scheduled_ && !waiting_writable_)
    schedule_pump(std::chrono::microseconds(0));
}

void PtyEndpoint::schedule_pump(std::chrono::microseconds after) {
  pump_scheduled_ = true;
  pump_timer_.expires_after(after);
  std::weak_ptr<bool> alive = alive_;
  pump_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    pump_scheduled_ = false;
    pump();
  });
}

void PtyEndpoint::pump() {
  if (!master_ || backlog_.empty()) return;
  std::size_t allowed = backlog_.size();
  if (options_.baud > 0) {
    const auto now = std::chrono::steady_clock::now();
    // An idle line does not bank credit: pacing restarts when a burst begins after a pause.
    if (paced_bytes_ == 0 ||
        now - pace_origin_ >
            std::chrono::milliseconds(50) +
                std::chrono::microseconds(paced_bytes_ * 10'000'000ULL / options_.baud)) {
      pace_origin_ = now;
      paced_bytes_ = 0;
    }
    const double elapsed = std::chrono::duration<double>(now - pace_origin_).count();
    const auto budget = static_cast<std::uint64_t>(elapsed * options_.baud / 10.0) + 1;
    allowed = budget > paced_bytes_ ? static_cast<std::size_t>(budget - paced_bytes_) : 0;
    allowed = std::min(allowed, backlog_.size());
  }
  if (allowed > 0) {
    std::array<std::uint8_t, 4096> chunk{};
    const std::size_t n = std::min(allowed, chunk.size());
    std::copy_n(backlog_.begin(), n, chunk.begin());
    const ssize_t w = ::write(master_->native_handle(), chunk.data(), n);
    if (w > 0) {
      backlog_.erase(backlog_.begin(), backlog_.begin() + w);
      paced_bytes_ += static_cast<std::uint64_t>(w);
      bytes_written_ += static_cast<std::uint64_t>(w);
    } else if (w < 0 && errno == EAGAIN) {  // (EWOULDBLOCK is the same value on Linux)
      // The host is not reading: wait until the pty can take more.
      waiting_writable_ = true;
      std::weak_ptr<bool> alive = alive_;
      master_->async_wait(boost::asio::posix::descriptor_base::wait_write,
                          [this, alive](boost::system::error_code ec) {
                            if (ec || alive.expired()) return;
                            waiting_writable_ = false;
                            pump();
                          });
      return;
    }
  }
  if (!backlog_.empty()) schedule_pump(kPumpTick);
}

}  // namespace cavemap::sim
