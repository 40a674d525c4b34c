#pragma once
/// The SSC-32 servo controller driver: implements ServoController over a ByteStream (a
/// SerialPort to the board, or a link to its emulator).
///
/// Safety: every pulse is checked against the channel's allowed range before anything is
/// sent; a pulse outside it is rejected (std::invalid_argument naming the channel), never
/// clamped. A channel's first command is sent without T, since the board ignores T when it
/// does not know where the servo stands (the servo then moves at full speed: command a safe
/// home pose first).

#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "tofarm/control/byte_stream.h"
#include "tofarm/control/servo_controller.h"

namespace tofarm::control {

struct Ssc32Options {
  /// Allowed pulse range per channel, µs; channels not listed allow 500–2500 µs.
  std::map<int, std::pair<double, double>> channel_limits_us;
  /// How long to wait for a reply byte (the guide: 50 µs–5 ms), s.
  double reply_timeout_s = 0.1;
  /// Interval between Q polls while a move runs, s.
  double poll_interval_s = 0.01;
  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

class Ssc32Controller final : public ServoController {
 public:
  /// `link` must outlive the controller.
  explicit Ssc32Controller(ByteStream& link, Ssc32Options options = {});

  void Move(const std::vector<ChannelPulse>& pulses, double move_time_s) override;
  /// Sends STOP for each channel (one line each).
  void Stop(const std::vector<int>& channels) override;
  /// Polls Q until the board answers '.', at most `timeout_s`. False on timeout or when the
  /// board does not answer; last_error() says which.
  bool WaitUntilDone(double timeout_s) override;
  void Sleep(double duration_s) override;
  double Now() const override;

  /// The board's version string (VER), nullopt when it does not answer.
  std::optional<std::string> Version();
  /// The pulse width the board outputs on `channel` (QP), to 10 µs; nullopt when no answer.
  std::optional<double> QueryPulse(int channel);
  /// Why the last WaitUntilDone / query failed; empty after a success.
  const std::string& last_error() const { return last_error_; }

 private:
  ByteStream& link_;
  Ssc32Options options_;
  std::set<int> commanded_;
  std::string last_error_;
};

}  // namespace tofarm::control
