#include "tofarm/tof/camera.h"

#include <stdexcept>

#include "tofarm/tof/frame_averager.h"

namespace tofarm::tof {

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
