#pragma once
/// Plays a recorded session back through the same interfaces as the live devices (as
/// librealsense's playback device does): PlaybackCamera returns the recorded captures in
/// order, PlaybackController checks every command against the recorded ones and sends
/// nothing. Given a live device as well (`then`), each hands over to it once the recording
/// is used up: that is how a session resumes.

#include <filesystem>
#include <optional>

#include "tofarm/control/servo_controller.h"
#include "tofarm/session/manifest.h"
#include "tofarm/tof/camera.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::session {

/// The recorded part of a session, consumed in order.
class Playback {
 public:
  /// The session in `dir` as `manifest` describes it (ReadManifest, or a SessionWriter's).
  Playback(std::filesystem::path dir, Manifest manifest);
  /// Reads `<dir>/manifest.json` (throws as ReadManifest).
  explicit Playback(const std::filesystem::path& dir) : Playback(dir, ReadManifest(dir)) {}

  const Manifest& manifest() const { return manifest_; }
  const std::filesystem::path& dir() const { return dir_; }
  const tof::CameraModel& camera_model() const { return camera_; }
  int captures_left() const { return static_cast<int>(manifest_.captures.size()) - next_capture_; }
  int commands_left() const { return static_cast<int>(manifest_.commands.size()) - next_command_; }

  /// The next recorded capture, which must be an average of `frames` frames. Throws
  /// std::runtime_error naming the session when none is left or it was averaged over another
  /// count, and as ReadCaptureImages when its files are missing or damaged.
  tof::Frame NextCapture(int frames);
  /// Checks `sent` against the next recorded command (kind, channels, pulses, move time, and
  /// the captures before it). Throws std::runtime_error naming the session and both commands
  /// when they differ or none is left: the run is not the one recorded.
  void MatchCommand(const RecordedCommand& sent);
  /// The recorded clock: the last matched command's or capture's time plus Sleep()s since, s.
  double now() const { return now_; }
  void Advance(double duration_s) { now_ += duration_s; }

 private:
  std::filesystem::path dir_;
  Manifest manifest_;
  tof::CameraModel camera_;
  int next_capture_ = 0;
  int next_command_ = 0;
  double now_ = 0;
};

/// A tof::Camera serving `playback`'s captures; then, when `then` is given, `then`'s.
class PlaybackCamera final : public tof::Camera {
 public:
  /// `playback` and `then` must outlive it.
  explicit PlaybackCamera(Playback& playback, tof::Camera* then = nullptr) : playback_(playback), then_(then) {}
  /// The recorded camera's geometry (a live `then` must have the same: ResumeCheck).
  const tof::CameraModel& model() const override { return playback_.camera_model(); }
  tof::Frame Capture() override { return CaptureAveraged(1); }
  tof::Frame CaptureAveraged(int n) override;

 private:
  Playback& playback_;
  tof::Camera* then_;
};

/// A control::ServoController that, while `playback` has captures to serve (always, without
/// `then`), matches each command against the recording and sends nothing, its clock the
/// recorded one; afterwards it forwards everything to `then`.
class PlaybackController final : public control::ServoController {
 public:
  /// `playback` and `then` must outlive it.
  explicit PlaybackController(Playback& playback, control::ServoController* then = nullptr)
      : playback_(playback), then_(then) {}
  void Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) override;
  void Stop(const std::vector<int>& channels) override;
  bool WaitUntilDone(double timeout_s) override;
  void Sleep(double duration_s) override;
  double Now() const override;

 private:
  bool replaying() const { return then_ == nullptr || playback_.captures_left() > 0; }
  Playback& playback_;
  control::ServoController* then_;
};

/// Throws std::runtime_error naming the session when `live`'s geometry or modulation
/// frequency differs from the recorded camera's (the session cannot continue with it).
void CheckSameCamera(const Playback& playback, const tof::CameraModel& live);

}  // namespace tofarm::session
