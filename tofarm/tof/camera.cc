#include "tofarm/tof/camera.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tofarm/tof/frame_averager.h"

namespace tofarm::tof {

int Sr4000IntegrationTimeByte(double integration_time_ms) {
  if (!(integration_time_ms >= kSr4000MinIntegrationTimeMs - 1e-9 &&
        integration_time_ms <= kSr4000MaxIntegrationTimeMs + 1e-9)) {
    throw std::invalid_argument("SR4000 integration time " + std::to_string(integration_time_ms) +
                                " ms is outside 0.3-25.8 ms");
  }
  return static_cast<int>(
      std::lround((integration_time_ms - kSr4000MinIntegrationTimeMs) / kSr4000IntegrationTimeStepMs));
}

double Camera::SetIntegrationTime(double) {
  throw std::logic_error("this camera has no integration-time setting");
}

Frame Camera::CaptureAveraged(int n) {
  if (n < 1) throw std::invalid_argument("CaptureAveraged: the frame count must be >= 1");
  // Streaming: the frames are not kept.
  Frame first = Capture();
  FrameAverager averager(static_cast<std::size_t>(first.pixel_count()));
  averager.Add(first);
  for (int k = 1; k < n; ++k) averager.Add(Capture());
  return averager.Result(first.width, first.height);
}

}  // namespace tofarm::tof
