#include "cavemap/drivers/serial_transport.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <optional>

#include <boost/asio/post.hpp>

#include <fmt/format.h>

namespace cavemap::drivers {
namespace {

struct BaudEntry {
  unsigned rate;
  speed_t code;
};
constexpr BaudEntry kBauds[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {3000000, B3000000}, {4000000, B4000000}};

std::optional<speed_t> baud_code(unsigned baud) {
  for (const auto& e : kBauds) {
    if (e.rate == baud) return e.code;
  }
  return std::nullopt;
}

std::error_code errno_code() {
  return {errno, std::generic_category()};
}

// Unix98 pty slaves (/dev/pts/N): majors 136-143 (Linux devices.txt).
bool is_pty_slave(dev_t rdev) {
  return ::major(rdev) >= 136 && ::major(rdev) <= 143;
}

// Raw 8-bit mode with the configured framing.
//
// VMIN = 1, VTIME = 0: with VMIN = 0 Linux returns 0 from read() on an empty tty even with
// O_NONBLOCK, which Asio (rightly) reports as end of file. With VMIN = 1 a non-blocking read of
// an empty tty fails with EAGAIN, and Asio waits for readability instead.
std::error_code configure_tty(int fd, const SerialSettings& s) {
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return errno_code();
  ::cfmakeraw(&tio);
  const auto code = baud_code(s.baud);
  if (!code) return std::make_error_code(std::errc::invalid_argument);
  ::cfsetispeed(&tio, *code);
  ::cfsetospeed(&tio, *code);
  tio.c_cflag &= ~tcflag_t{CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS};
  switch (s.data_bits) {
    case 5:
      tio.c_cflag |= CS5;
      break;
    case 6:
      tio.c_cflag |= CS6;
      break;
    case 7:
      tio.c_cflag |= CS7;
      break;
    default:
      tio.c_cflag |= CS8;
      break;
  }
  if (s.parity != SerialSettings::Parity::none) tio.c_cflag |= PARENB;
  if (s.parity == SerialSettings::Parity::odd) tio.c_cflag |= PARODD;
  if (s.stop_bits == SerialSettings::StopBits::two) tio.c_cflag |= CSTOPB;
  if (s.flow_control == SerialSettings::FlowControl::hardware) tio.c_cflag |= CRTSCTS;
  tio.c_iflag &= ~tcflag_t{IXON | IXOFF | IXANY};
  if (s.flow_control == SerialSettings::FlowControl::software) tio.c_iflag |= IXON | IXOFF;
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) return errno_code();
  // Bytes queued before we opened were never "received" by us; a fresh start is what every
  // serial driver does (mavlink-router resets the UART on open).
  ::tcflush(fd, TCIFLUSH);
  return {};
}

}  // namespace

bool is_supported_baud(unsigned baud) {
  return baud_code(baud).has_value();
}

std::string SerialSettings::describe() const {
  const char parity_letter = parity == Parity::none ? 'N' : parity == Parity::odd ? 'O' : 'E';
  return fmt::format("{}@{} {}{}{}{}", path, baud, data_bits, parity_letter,
                     stop_bits == StopBits::one ? 1 : 2,
                     flow_control == FlowControl::hardware   ? " rtscts"
                     : flow_control == FlowControl::software ? " xonxoff"
                                                             : "");
}

tl::expected<std::shared_ptr<SerialTransport>, std::error_code> SerialTransport::open(
    boost::asio::io_context& io, const SerialSettings& settings) {
  const int fd = ::open(settings.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return tl::unexpected(errno_code());
  // One reader per port: a second cavemapd (or anything else that locks it) finds it busy
  // instead of taking half its bytes. The lock goes with the descriptor, and with a crash.
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno == EWOULDBLOCK ? EBUSY : errno;
    ::close(fd);
    return tl::unexpected(std::error_code(e, std::generic_category()));
  }
  if (::isatty(fd) != 0) {
    // Programs that do not lock (a terminal program) are kept out too, on a real port. Not on a
    // pseudo-terminal: its other end stays open, and the flag with it, after a crash of ours.
    struct stat st {};
    if (::fstat(fd, &st) == 0 && !is_pty_slave(st.st_rdev) && ::ioctl(fd, TIOCEXCL) != 0) {
      const std::error_code ec = errno_code();
      ::close(fd);
      return tl::unexpected(ec);
    }
    if (auto ec = configure_tty(fd, settings)) {
      ::close(fd);
      return tl::unexpected(ec);
    }
  }
  // Not a tty (a FIFO, a plain file in a test): no line settings to make, bytes flow as they are.
  return std::make_shared<SerialTransport>(io, settings, fd);
}

SerialTransport::SerialTransport(boost::asio::io_context& io, const SerialSettings& settings,
                                 int fd)
    : StreamTransport(boost::asio::serial_port(io), settings.max_queued_bytes, true),
      settings_(settings) {
  stream_.assign(fd);
}

void SerialTransport::start(TransportCallbacks callbacks) {
  callbacks_ = std::move(callbacks);
  // on_open runs from the loop, never inside start(), so callers see one order for every link.
  boost::asio::post(stream_.get_executor(), [self = shared_from_this()] {
    if (self->closed_) return;
    if (self->callbacks_.on_open) self->callbacks_.on_open();
    if (!self->closed_) self->read_more();
  });
}

std::error_code SerialTransport::set_baud(unsigned baud) {
  if (!is_supported_baud(baud)) return std::make_error_code(std::errc::invalid_argument);
  SerialSettings s = settings_;
  s.baud = baud;
  const int fd = stream_.native_handle();
  if (::isatty(fd) != 0) {
    if (auto ec = configure_tty(fd, s)) return ec;
  }
  settings_ = s;
  return {};
}

void SerialTransport::close_stream() {
  // Let the next opener in (the exclusive flag can outlive this descriptor on a shared tty).
  if (stream_.is_open() && ::isatty(stream_.native_handle()) != 0) {
    ::ioctl(stream_.native_handle(), TIOCNXCL);
  }
  boost::system::error_code ignored;
  stream_.cancel(ignored);
  stream_.close(ignored);
}

std::string SerialTransport::describe() const {
  return "serial:" + settings_.describe();
}

}  // namespace cavemap::drivers
