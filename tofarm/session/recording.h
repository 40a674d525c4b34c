#pragma once
/// A camera and a servo controller that record what they do into a session (SessionWriter)
/// while passing everything through to the device they wrap.

#include <functional>

#include "tofarm/control/servo_controller.h"
#include "tofarm/session/session_writer.h"
#include "tofarm/tof/camera.h"

namespace tofarm::session {

/// Forwards to `inner` and records every Move and Stop it sent (its controller time, channels,
/// pulses and move time). A command that throws was not sent and is not recorded.
class RecordingController final : public control::ServoController {
 public:
  /// `inner` and `writer` must outlive it.
  RecordingController(control::ServoController& inner, SessionWriter& writer) : inner_(inner), writer_(writer) {}
  void Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) override;
  void Stop(const std::vector<int>& channels) override;
  bool WaitUntilDone(double timeout_s) override { return inner_.WaitUntilDone(timeout_s); }
  void Sleep(double duration_s) override { inner_.Sleep(duration_s); }
  double Now() const override { return inner_.Now(); }

 private:
  control::ServoController& inner_;
  SessionWriter& writer_;
};

/// Forwards to `inner` and writes every capture (Capture as one frame, CaptureAveraged as the
/// average of n) into the session before returning it.
class RecordingCamera final : public tof::Camera {
 public:
  /// `inner`, `writer` and `clock` (the controller whose Now() stamps the captures; nullptr:
  /// none, t_s 0) must outlive it.
  RecordingCamera(tof::Camera& inner, SessionWriter& writer, const control::ServoController* clock = nullptr)
      : inner_(inner), writer_(writer), clock_(clock) {}
  /// Called with the 1-based index of each capture just before it is taken (e.g. to seed a
  /// simulated sensor by the capture's number, so that a resumed session draws the same noise).
  void set_before_capture(std::function<void(int index)> f) { before_capture_ = std::move(f); }

  const tof::CameraModel& model() const override { return inner_.model(); }
  tof::Frame Capture() override;
  tof::Frame CaptureAveraged(int n) override;

 private:
  tof::Frame Record(tof::Frame frame, int n);
  tof::Camera& inner_;
  SessionWriter& writer_;
  const control::ServoController* clock_;
  std::function<void(int)> before_capture_;
};

/// The command `Move(pulses, move_time_s)` sends, as recorded.
RecordedCommand MoveCommand(const std::vector<control::ChannelPulse>& pulses, double move_time_s, double t_s);
/// The command `Stop(channels)` sends, as recorded.
RecordedCommand StopCommand(const std::vector<int>& channels, double t_s);

}  // namespace tofarm::session
