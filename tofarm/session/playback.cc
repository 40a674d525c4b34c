#include "tofarm/session/playback.h"

#include <cstdio>
#include <stdexcept>

#include "tofarm/session/capture_file.h"
#include "tofarm/session/recording.h"

namespace tofarm::session {
namespace {

std::string Describe(const RecordedCommand& c) {
  std::string out = c.kind == RecordedCommand::Kind::kMove ? "move" : "stop";
  char buf[64];
  for (std::size_t i = 0; i < c.channels.size(); ++i) {
    if (c.kind == RecordedCommand::Kind::kMove) {
      std::snprintf(buf, sizeof buf, " #%d P%.17g", c.channels[i], c.pulse_us[i]);
    } else {
      std::snprintf(buf, sizeof buf, " #%d", c.channels[i]);
    }
    out += buf;
  }
  if (c.kind == RecordedCommand::Kind::kMove) {
    std::snprintf(buf, sizeof buf, " in %.17g s", c.move_time_s);
    out += buf;
  }
  return out;
}

// Why a run went past the end of the session in `dir`.
std::string PastTheEnd(const Manifest& m, const std::filesystem::path& dir) {
  return m.finished ? " (the run is not the one recorded)"
                    : " (its recording was interrupted: continue it with tofarm " + m.command + " --resume " +
                          dir.string() + ")";
}

}  // namespace

Playback::Playback(std::filesystem::path dir, Manifest manifest)
    : dir_(std::move(dir)), manifest_(std::move(manifest)), camera_(manifest_.camera) {}

tof::Frame Playback::NextCapture(int frames) {
  const int total = static_cast<int>(manifest_.captures.size());
  if (next_capture_ >= total) {
    throw std::runtime_error("replay " + dir_.string() + ": the run asks for capture " +
                             std::to_string(total + 1) + " and the session holds only " + std::to_string(total) +
                             PastTheEnd(manifest_, dir_));
  }
  const RecordedCapture& c = manifest_.captures[static_cast<std::size_t>(next_capture_)];
  if (c.frames != frames) {
    throw std::runtime_error("replay " + dir_.string() + ": capture " + std::to_string(c.index) + " averaged " +
                             std::to_string(c.frames) + " frames and the run asks for " + std::to_string(frames));
  }
  if (c.width != camera_.width() || c.height != camera_.height()) {
    throw std::runtime_error("replay " + dir_.string() + ": capture " + std::to_string(c.index) + " is " +
                             std::to_string(c.width) + " x " + std::to_string(c.height) + " px, the camera " +
                             std::to_string(camera_.width()) + " x " + std::to_string(camera_.height()));
  }
  tof::Frame frame = ReadCaptureImages(dir_ / c.folder, c.images, c.width, c.height);
  frame.timestamp_s = c.timestamp_s;
  ++next_capture_;
  if (c.t_s > now_) now_ = c.t_s;
  return frame;
}

void Playback::MatchCommand(const RecordedCommand& sent) {
  const int total = static_cast<int>(manifest_.commands.size());
  const std::string where = "replay " + dir_.string() + ": command " + std::to_string(next_command_ + 1);
  if (next_command_ >= total) {
    throw std::runtime_error(where + " (" + Describe(sent) + ") was not recorded: the session holds only " +
                             std::to_string(total) + " commands" + PastTheEnd(manifest_, dir_));
  }
  const RecordedCommand& recorded = manifest_.commands[static_cast<std::size_t>(next_command_)];
  const bool same = recorded.kind == sent.kind && recorded.channels == sent.channels &&
                    recorded.pulse_us == sent.pulse_us && recorded.move_time_s == sent.move_time_s &&
                    recorded.after_capture == next_capture_;
  if (!same) {
    throw std::runtime_error(where + " differs from the recording: recorded " + Describe(recorded) + " after capture " +
                             std::to_string(recorded.after_capture) + ", this run sends " + Describe(sent) +
                             " after capture " + std::to_string(next_capture_) +
                             " (another plan, arm or tofarm version?)");
  }
  ++next_command_;
  now_ = recorded.t_s;
}

tof::Frame PlaybackCamera::CaptureAveraged(int n) {
  if (then_ && playback_.captures_left() == 0) return then_->CaptureAveraged(n);
  return playback_.NextCapture(n);
}

void PlaybackController::Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) {
  if (!replaying()) return then_->Move(pulses, move_time_s);
  playback_.MatchCommand(MoveCommand(pulses, move_time_s, playback_.now()));
}

void PlaybackController::Stop(const std::vector<int>& channels) {
  if (!replaying()) return then_->Stop(channels);
  playback_.MatchCommand(StopCommand(channels, playback_.now()));
}

bool PlaybackController::WaitUntilDone(double timeout_s) {
  return replaying() ? true : then_->WaitUntilDone(timeout_s);
}

void PlaybackController::Sleep(double duration_s) {
  if (!replaying()) return then_->Sleep(duration_s);
  playback_.Advance(duration_s);
}

double PlaybackController::Now() const { return replaying() ? playback_.now() : then_->Now(); }

void CheckSameCamera(const Playback& playback, const tof::CameraModel& live) {
  const tof::CameraConfig& a = playback.camera_model().config();
  const tof::CameraConfig& b = live.config();
  const tof::CameraIntrinsics& ka = a.intrinsics;
  const tof::CameraIntrinsics& kb = b.intrinsics;
  const bool same = ka.width == kb.width && ka.height == kb.height && ka.fx == kb.fx && ka.fy == kb.fy &&
                    ka.cx == kb.cx && ka.cy == kb.cy && ka.k1 == kb.k1 && ka.k2 == kb.k2 && ka.k3 == kb.k3 &&
                    ka.p1 == kb.p1 && ka.p2 == kb.p2 && a.modulation_frequency_hz == b.modulation_frequency_hz;
  if (!same) {
    throw std::runtime_error("session " + playback.dir().string() +
                             ": the camera now open differs from the recorded one (its geometry or modulation "
                             "frequency); a session continues only with the camera and settings it was recorded with");
  }
}

}  // namespace tofarm::session
