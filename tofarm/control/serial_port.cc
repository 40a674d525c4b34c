#include "tofarm/control/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace tofarm::control {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    default:
      throw std::invalid_argument("baud rate " + std::to_string(baud) +
                                  " is not supported; use 9600, 19200, 38400, 57600 or 115200");
  }
}

}  // namespace

SerialPort::SerialPort(const std::string& device, int baud) : device_(device) {
  const speed_t speed = BaudConstant(baud);
  fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0) {
    throw std::runtime_error(device + ": cannot open serial port (" + std::strerror(errno) + ")");
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error(device + ": not a serial port (" + std::strerror(e) + ")");
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error(device + ": cannot configure serial port (" + std::strerror(e) + ")");
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialPort::Write(std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      throw std::runtime_error(device_ + ": write failed (" + std::strerror(errno) + ")");
    }
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, 1000) == 0) throw std::runtime_error(device_ + ": write timed out");
  }
  ::tcdrain(fd_);
}

std::optional<char> SerialPort::ReadByte(double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::ceil(std::max(0.0, timeout_s) * 1000.0));
  for (;;) {
    const int r = ::poll(&p, 1, ms);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw std::runtime_error(device_ + ": poll failed (" + std::strerror(errno) + ")");
    if (r == 0) return std::nullopt;
    if (p.revents & POLLNVAL) throw std::runtime_error(device_ + ": device error (not open)");
    char c = 0;
    const ssize_t n = ::read(fd_, &c, 1);
    if (n == 1) return c;
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    // The other end is gone (a USB adapter unplugged, a pseudo-terminal closed): every later
    // read would return at once with nothing, so this is a device failure, not a time-out.
    if (p.revents & (POLLHUP | POLLERR)) {
      throw std::runtime_error(device_ + ": the device hung up (unplugged?)");
    }
    if (n == 0) return std::nullopt;
    throw std::runtime_error(device_ + ": read failed (" + std::strerror(errno) + ")");
  }
}

void SerialPort::DiscardInput() { ::tcflush(fd_, TCIFLUSH); }

}  // namespace tofarm::control
