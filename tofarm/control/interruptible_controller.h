#pragma once
/// A ServoController that a flag can interrupt: Ctrl-C on a real board. It forwards every call
/// to the controller it wraps, and once the flag is true it stops the channels of the last
/// move (the SSC-32's STOP) and throws Interrupted from the wait in progress (waits are cut
/// into slices of at most `slice_s`), and from every later Move, WaitUntilDone and Sleep
/// before anything is sent. Because it sits under the joint commander, every command and the
/// calibration procedure are interrupted alike; the commander's own error path then stops
/// every joint once more.
///
/// The flag is raised by a signal handler (apps/tofarm/stop_signal.h); reading a lock-free
/// atomic is all this class does with it.

#include <atomic>
#include <stdexcept>
#include <vector>

#include "tofarm/control/servo_controller.h"

namespace tofarm::control {

/// Thrown when the stop request was raised: the arm was stopped where it was, or nothing was sent.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InterruptibleController final : public ServoController {
 public:
  /// `inner` and `stop_request` must outlive this. `slice_s` > 0 (default 50 ms).
  InterruptibleController(ServoController& inner, const std::atomic<bool>& stop_request, double slice_s = 0.05);

  /// Throws Interrupted (nothing sent) once the flag is raised.
  void Move(const std::vector<ChannelPulse>& pulses, double move_time_s) override;
  void Stop(const std::vector<int>& channels) override { inner_.Stop(channels); }
  /// The inner wait in slices; when the flag rises, stops the last move's channels and throws
  /// Interrupted.
  bool WaitUntilDone(double timeout_s) override;
  /// Sleeps in slices; throws Interrupted (after stopping) when the flag rises.
  void Sleep(double duration_s) override;
  double Now() const override { return inner_.Now(); }

 private:
  [[noreturn]] void StopAndThrow(const char* during);

  ServoController& inner_;
  const std::atomic<bool>& stop_request_;
  double slice_s_;
  std::vector<int> last_channels_;
};

}  // namespace tofarm::control
