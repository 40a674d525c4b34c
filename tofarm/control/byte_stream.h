#pragma once
/// A bidirectional byte stream: a serial port, or an in-memory link to an emulator.

#include <optional>
#include <string>
#include <string_view>

namespace tofarm::control {

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  /// Writes all bytes. Throws std::runtime_error naming the device on failure.
  virtual void Write(std::string_view bytes) = 0;
  /// Reads one byte, waiting at most `timeout_s`; nullopt on timeout (an expected non-answer).
  /// Throws std::runtime_error on a device failure.
  virtual std::optional<char> ReadByte(double timeout_s) = 0;
  /// Discards bytes already received and not yet read.
  virtual void DiscardInput() = 0;
  /// A name for messages, e.g. "/dev/ttyUSB0".
  virtual std::string name() const = 0;
};

}  // namespace tofarm::control
