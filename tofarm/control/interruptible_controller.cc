#include "tofarm/control/interruptible_controller.h"

#include <algorithm>

namespace tofarm::control {

InterruptibleController::InterruptibleController(ServoController& inner, const std::atomic<bool>& stop_request,
                                                 double slice_s)
    : inner_(inner), stop_request_(stop_request), slice_s_(slice_s) {
  if (!(slice_s > 0)) throw std::invalid_argument("InterruptibleController: slice_s must be > 0");
}

void InterruptibleController::StopAndThrow(const char* during) {
  try {
    if (!last_channels_.empty()) inner_.Stop(last_channels_);
  } catch (const std::exception&) {
    // The link may be what failed; the interruption is still what the caller must hear.
  }
  throw Interrupted(std::string("interrupted ") + during + ": the arm was stopped where it was");
}

void InterruptibleController::Move(const std::vector<ChannelPulse>& pulses, double move_time_s) {
  if (stop_request_.load()) throw Interrupted("interrupted: no move was sent");
  inner_.Move(pulses, move_time_s);
  last_channels_.clear();
  for (const ChannelPulse& p : pulses) last_channels_.push_back(p.channel);
}

bool InterruptibleController::WaitUntilDone(double timeout_s) {
  const double start = inner_.Now();
  for (;;) {
    if (stop_request_.load()) StopAndThrow("during a move");
    const double left = timeout_s - (inner_.Now() - start);
    if (left <= 0) return false;
    if (inner_.WaitUntilDone(std::min(slice_s_, left))) return true;
  }
}

void InterruptibleController::Sleep(double duration_s) {
  const double start = inner_.Now();
  for (;;) {
    if (stop_request_.load()) StopAndThrow("while the arm settled");
    const double left = duration_s - (inner_.Now() - start);
    if (left <= 0) return;
    inner_.Sleep(std::min(slice_s_, left));
  }
}

}  // namespace tofarm::control
