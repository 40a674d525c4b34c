#pragma once
/// The interface through which everything drives an arm's servos: the SSC-32
/// driver, its emulator and the simulator implement it.

#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace tofarm::control {

/// One channel's commanded pulse width.
struct ChannelPulse {
  int channel = 0;
  double pulse_us = 1500;
};

class ServoController {
 public:
  virtual ~ServoController() = default;
  /// Starts a group move: all channels start together and arrive after at least
  /// `move_time_s` seconds (the SSC-32's `T`). Throws std::runtime_error on a link failure.
  virtual void Move(const std::vector<ChannelPulse>& pulses, double move_time_s) = 0;
  /// Stops each of `channels` where it is now (the SSC-32's `STOP n`); the move in progress
  /// on them ends there. Throws std::runtime_error on a link failure.
  virtual void Stop(const std::vector<int>& channels) = 0;
  /// Waits until the last move has finished (the SSC-32's `Q`), at most `timeout_s`.
  /// Returns false on timeout.
  virtual bool WaitUntilDone(double timeout_s) = 0;
  /// Waits `duration_s` of the controller's clock (real or simulated) for the arm to settle.
  virtual void Sleep(double duration_s) = 0;
  /// The controller's clock, s (simulated time for the simulator).
  virtual double Now() const = 0;
};

}  // namespace tofarm::control
