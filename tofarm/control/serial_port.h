#pragma once
/// A POSIX serial port in raw 8N1 mode (termios), as the SSC-32 needs.

#include <string>

#include "tofarm/control/byte_stream.h"

namespace tofarm::control {

class SerialPort final : public ByteStream {
 public:
  /// Opens `device` (e.g. /dev/ttyUSB0, or a pseudo-terminal) at `baud` (9600, 19200, 38400,
  /// 57600 or 115200). Throws std::invalid_argument for an unsupported baud rate and
  /// std::runtime_error naming the device when it cannot be opened or configured.
  SerialPort(const std::string& device, int baud);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  void Write(std::string_view bytes) override;
  std::optional<char> ReadByte(double timeout_s) override;
  void DiscardInput() override;
  std::string name() const override { return device_; }

 private:
  std::string device_;
  int fd_ = -1;
};

}  // namespace tofarm::control
