#pragma once
/// The camera interface shared by real cameras, file replay and the simulator.

#include <optional>
#include <string>

#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// The SR4000's integration times: 0.3 ms + n × 0.1 ms for its byte n = 0…255 (SR_SetIntegrationTime).
inline constexpr double kSr4000MinIntegrationTimeMs = 0.3;
inline constexpr double kSr4000IntegrationTimeStepMs = 0.1;
inline constexpr double kSr4000MaxIntegrationTimeMs = 25.8;

/// The SR4000's integration-time byte n for `integration_time_ms`, rounded to the nearest
/// 0.1 ms step. Throws std::invalid_argument naming the value when it is outside 0.3–25.8 ms.
int Sr4000IntegrationTimeByte(double integration_time_ms);
/// The integration time of the SR4000's byte n, ms.
inline double Sr4000IntegrationTimeMs(int byte) {
  return kSr4000MinIntegrationTimeMs + kSr4000IntegrationTimeStepMs * byte;
}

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

  /// The integration time of the next frame, ms; nullopt when the camera has no such
  /// setting (the default, e.g. frames replayed from files).
  virtual std::optional<double> integration_time_ms() const { return std::nullopt; }
  /// Sets the integration time of the following frames to `integration_time_ms`, rounded to
  /// the camera's step (the SR4000's 0.3 ms + n × 0.1 ms), and returns the time set, ms.
  /// Throws std::invalid_argument naming the value when it is outside the camera's range,
  /// std::logic_error when the camera has no integration-time setting (the default).
  virtual double SetIntegrationTime(double integration_time_ms);
};

}  // namespace tofarm::tof
