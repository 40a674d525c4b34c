#include "tofarm/tof/camera.h"

#include <stdexcept>
#include <vector>

namespace tofarm::tof {

Frame Camera::CaptureAveraged(int n) {
  if (n < 1) throw std::invalid_argument("CaptureAveraged: the frame count must be >= 1");
  std::vector<Frame> frames;
  frames.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) frames.push_back(Capture());
  return AverageFrames(frames);
}

}  // namespace tofarm::tof
