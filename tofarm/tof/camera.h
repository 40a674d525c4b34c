#pragma once
/// The camera interface shared by real cameras, file replay and the simulator.

#include <optional>
#include <string>

#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// A source of processed range frames. Implementations: the simulator's SR4000
/// (tofarm::sim), file replay, and a real camera driver.
class Camera {
 public:
  virtual ~Camera() = default;
  /// The geometry and sensor settings of the frames this camera returns.
  virtual const CameraModel& model() const = 0;
  /// Captures and processes one frame. Throws std::runtime_error on a device failure.
  virtual Frame Capture() = 0;
  /// Captures `n` frames of a static scene and averages them (AverageFrames' definitions).
  /// The default calls Capture n times and streams them through a FrameAverager (no frame
  /// is kept); implementations may do it faster.
  virtual Frame CaptureAveraged(int n);
};

}  // namespace tofarm::tof
