#include "cavemap/sim/uart_line.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace cavemap::sim {
namespace {

constexpr std::array<std::pair<speed_t, unsigned>, 12> kSpeeds = {{
    {B1200, 1200},
    {B2400, 2400},
    {B4800, 4800},
    {B9600, 9600},
    {B19200, 19200},
    {B38400, 38400},
    {B57600, 57600},
    {B115200, 115200},
    {B230400, 230400},
    {B460800, 460800},
    {B921600, 921600},
    {B4000000, 4000000},
}};
constexpr auto kSlice = std::chrono::milliseconds(10);
constexpr double kBitsPerByte = 10.0;  // 8N1: start, eight data bits, stop

}  // namespace

UartLine::UartLine(boost::asio::io_context& io, PtyEndpoint& endpoint, unsigned device_baud,
                   std::uint64_t seed, double buffer_s)
    : endpoint_(endpoint),
      device_baud_(device_baud),
      capacity_(static_cast<std::size_t>(buffer_s * device_baud / kBitsPerByte)),
      rng_(seed),
      timer_(io) {}

UartLine::~UartLine() {
  *alive_ = false;
}

std::optional<unsigned> UartLine::host_baud() const {
  if (!endpoint_.connected()) return std::nullopt;
  const int fd = ::open(endpoint_.slave_name().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  termios tio{};
  const bool ok = ::tcgetattr(fd, &tio) == 0;
  ::close(fd);
  if (!ok) return std::nullopt;
  const speed_t s = ::cfgetispeed(&tio);
  for (const auto& [code, rate] : kSpeeds) {
    if (code == s) return rate;
  }
  return std::nullopt;
}

bool UartLine::write(std::string_view bytes) {
  if (queue_.size() + bytes.size() > capacity_) {
    ++dropped_writes_;
    return false;
  }
  queue_.insert(queue_.end(), bytes.begin(), bytes.end());
  if (!ticking_) {
    ticking_ = true;
    origin_ = std::chrono::steady_clock::now();
    sent_since_origin_ = 0;
    tick();
  }
  return true;
}

void UartLine::tick() {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
  const auto budget = static_cast<std::uint64_t>(elapsed * device_baud_ / kBitsPerByte) + 1;
  std::size_t n = budget > sent_since_origin_ ? budget - sent_since_origin_ : 0;
  n = std::min(n, queue_.size());
  if (n > 0) {
    std::vector<std::uint8_t> slice(queue_.begin(),
                                    queue_.begin() + static_cast<std::ptrdiff_t>(n));
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(n));
    sent_since_origin_ += n;
    const auto host = host_baud();
    if (host && *host != device_baud_) {
      // The host samples at the wrong rate: about host/device bytes per byte, none of them right.
      const double ratio = std::min(4.0, static_cast<double>(*host) / device_baud_);
      std::vector<std::uint8_t> noise(
          std::max<std::size_t>(1, static_cast<std::size_t>(static_cast<double>(n) * ratio)));
      std::uniform_int_distribution<int> byte(0, 255);
      for (auto& b : noise) b = static_cast<std::uint8_t>(byte(rng_));
      garbled_bytes_ += noise.size();
      slice = std::move(noise);
    }
    if (endpoint_.connected()) endpoint_.write(slice);
  }
  if (queue_.empty()) {
    ticking_ = false;  // an idle line banks no credit
    return;
  }
  timer_.expires_after(kSlice);
  std::weak_ptr<bool> alive = alive_;
  timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    tick();
  });
}

}  // namespace cavemap::sim
