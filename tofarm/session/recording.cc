#include "tofarm/session/recording.h"

namespace tofarm::session {

RecordedCommand MoveCommand(const std::vector<control::ChannelPulse>& pulses, double move_time_s, double t_s) {
  RecordedCommand c;
  c.kind = RecordedCommand::Kind::kMove;
  c.t_s = t_s;
  c.move_time_s = move_time_s;
  for (const control::ChannelPulse& p : pulses) {
    c.channels.push_back(p.channel);
    c.pulse_us.push_back(p.pulse_us);
  }
  return c;
}

RecordedCommand StopCommand(const std::vector<int>& channels, double t_s) {
  RecordedCommand c;
  c.kind = RecordedCommand::Kind::kStop;
  c.t_s = t_s;
  c.channels = channels;
  return c;
}

void RecordingController::Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) {
  const double t = inner_.Now();
  inner_.Move(pulses, move_time_s);
  writer_.AddCommand(MoveCommand(pulses, move_time_s, t));
}

void RecordingController::Stop(const std::vector<int>& channels) {
  const double t = inner_.Now();
  inner_.Stop(channels);
  writer_.AddCommand(StopCommand(channels, t));
}

tof::Frame RecordingCamera::Capture() {
  if (before_capture_) before_capture_(writer_.captures() + 1);
  return Record(inner_.Capture(), 1);
}

tof::Frame RecordingCamera::CaptureAveraged(int n) {
  if (before_capture_) before_capture_(writer_.captures() + 1);
  return Record(inner_.CaptureAveraged(n), n);
}

tof::Frame RecordingCamera::Record(tof::Frame frame, int n) {
  writer_.AddCapture(frame, n, clock_ ? clock_->Now() : 0.0);
  return frame;
}

}  // namespace tofarm::session
