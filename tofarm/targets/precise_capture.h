#pragma once
/// Averaging as many frames as the targets need (issue #18). At 50 frames the range noise
/// along each disc's view ray sets its error (docs/targets.md, "What the noise alone
/// allows"): its 1σ runs from about 0.07 mm for a large near disc to 0.4 mm for a small far
/// one. CapturePrecise averages a few frames, reads each named target's reported 1σ along
/// its view ray, and captures one average of as many frames as the least precise of them
/// needs to reach `target_sigma_mm` (σ ∝ 1/√frames: the photon noise and the common-mode
/// jitter both average down), within [probe_frames, max_frames].

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/camera.h"

namespace tofarm::targets {

struct PreciseCaptureConfig {
  /// Every named, trusted target's reported 1σ along its view ray at most this, mm. 0.13 mm
  /// puts an unbiased target within 0.1 mm half of the time and within 0.3 mm 98 % of the time.
  double target_sigma_mm = 0.13;
  /// The first average, from whose targets the frames are predicted.
  int probe_frames = 20;
  /// The most frames the final average may hold (the SR4000 gives about 30 a second).
  int max_frames = 400;
  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

struct PreciseCaptureResult {
  tof::Frame frame;          ///< the average to use
  int frames = 0;            ///< frames in `frame`
  int frames_captured = 0;   ///< every frame captured, the probe's included
  /// The largest reported 1σ along the view ray of the named, trusted targets: in the probe,
  /// and in `frame` (the last Find of the finder is of `frame`), mm; NaN when none was named.
  double probe_sigma_mm = std::numeric_limits<double>::quiet_NaN();
  double sigma_mm = std::numeric_limits<double>::quiet_NaN();
  /// Empty when every named target reached target_sigma_mm; otherwise why not (no target
  /// named in the probe, or the frames capped at max_frames).
  std::string problem;
};

/// The largest reported 1σ along the view ray (p_C's direction) of `found`'s named, trusted
/// targets, m; NaN when there is none.
double WorstSigmaAlongRay(const FoundTargets& found);

/// Captures for `finder` as described above; after it, finder's last Find is of the returned
/// frame (with `predicted` and `predicted_visible` as given). Throws what the camera throws,
/// std::invalid_argument for a bad config.
PreciseCaptureResult CapturePrecise(tof::Camera& camera, TargetFinder& finder, const PreciseCaptureConfig& config = {},
                                    const std::optional<std::vector<common::Vector3>>& predicted = std::nullopt,
                                    const std::optional<std::vector<double>>& predicted_visible = std::nullopt);

}  // namespace tofarm::targets
