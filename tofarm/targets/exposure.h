#pragma once
/// Exposure control for target capture: the longest integration time at which no disc pixel
/// saturates, found from a few frames, so that the targets are found whatever integration
/// time the camera was left at (issue #18). A longer time gives more signal and so smaller
/// range noise (σ_d ∝ 1 / √t for shot-noise-limited pixels); a saturated pixel has no range
/// at all.
///
/// Every tap of a pixel grows in proportion to the integration time (its active and ambient
/// light; the black level is left in, which errs towards shorter times), and a pixel
/// saturates when its highest tap, at most offset B + amplitude A, reaches the camera's
/// saturation level. So one frame without saturated disc pixels predicts the longest time:
///   t* = t · headroom · saturation_level / max over disc pixels of (B + A).

#include <string>

#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/camera.h"

namespace tofarm::targets {

struct ExposureConfig {
  /// The highest tap allowed, as a share of the saturation level: room for the shot noise of
  /// single frames and for the brightest pixel's phase.
  double headroom = 0.8;
  /// The range searched, ms, within the camera's own (the SR4000's 0.3–25.8 ms).
  double min_ms = tof::kSr4000MinIntegrationTimeMs;
  double max_ms = 8.0;
  /// The most frames captured to choose (single frames, not averages).
  int max_frames = 6;
  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

struct ExposureResult {
  /// False when the camera has no integration-time setting: nothing was changed and
  /// integration_time_ms is the camera's (NaN when unknown).
  bool adjusted = false;
  double integration_time_ms = 0;  ///< the time the camera is left at, ms
  int frames = 0;                  ///< frames captured to choose it
  /// At the chosen time, the brightest disc pixel's highest tap over the saturation level
  /// (measured, or predicted from the last frame when the time was lowered); NaN when no
  /// disc was seen.
  double peak_fraction = 0;
  /// How it was chosen, for the user: e.g. "8.0 ms saturated 30 disc pixels; 0.3 ms: peak
  /// 18 % of saturation; 1.2 ms: peak 74 %".
  std::string log;
  /// Empty when a time with no saturated disc pixel was found; otherwise why not (no disc
  /// seen at any time tried, or discs saturated even at the shortest time).
  std::string problem;
};

/// Sets `camera`'s integration time for target capture and returns what was chosen. Discs
/// are the components `finder` keeps as targets (named ones when it names them; it is used
/// with its own configuration, without predictions). A frame whose targets are not named
/// while any of its pixels saturate counts as saturated discs (above the shortest time):
/// saturated discs can merge into a bright background and leave only dimmer blobs as
/// components, which would ask for a longer time. Throws what the camera throws.
ExposureResult ChooseIntegrationTime(tof::Camera& camera, TargetFinder& finder,
                                     const ExposureConfig& config = {});

}  // namespace tofarm::targets
