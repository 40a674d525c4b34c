#pragma once
/// New objects by range background subtraction (the paper's §6.1: "direct background
/// subtraction can be performed using range data to detect new objects entering the
/// scene"): a pixel is a candidate when it is nearer than the background by more than
/// max(k_grow·σ, floor), σ the difference's standard deviation from the background's and the
/// scene's single-frame σ and their frame counts; a component is kept only when it holds a
/// pixel nearer by more than max(k·σ, floor) (hysteresis: the strong pixels say there is an
/// object, the weak ones give its dim, noisy lower part near the table). Mixed ("flying") pixels, whose range lies
/// between a nearer and a farther neighbour across a depth edge, are rejected; an opening by
/// a 2×2 square removes single pixels and one-pixel lines, and one 3×3 dilation, kept within
/// the candidates, gives back the outline; 8-connected components below a minimum size are
/// dropped. The arm's own pixels are excluded by parking it where it was for the background
/// (it is then no change), and by an optional mask.
///
/// Pixel indices are v·width + u (tof::Frame's layout). Lengths in metres.

#include <cstdint>
#include <string>
#include <vector>

#include "tofarm/objects/background_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::objects {

struct ChangeConfig {
  double k_sigma = 6.0;         ///< k in max(k·σ, floor): a component needs such a pixel
  /// k_grow in max(k_grow·σ, floor): the candidates a component grows through (≤ k_sigma).
  double grow_k_sigma = 3.0;
  double floor = 0.010;         ///< m
  /// A pixel whose range differs from both neighbours along a row, column or diagonal by
  /// more than this, one nearer and one farther, is a mixed pixel, m.
  double flying_jump = 0.008;
  int min_pixels = 12;          ///< smallest component kept
  /// When more than this share of the pixels valid in both frames changed (nearer or
  /// farther by more than the threshold), the background is from another camera pose.
  double max_changed_fraction = 0.5;
  /// The camera's minimum amplitude (tof::CameraModel::min_amplitude_counts): a pixel that was
  /// above it in the background and is below it now (or invalid) is covered by something too
  /// dark to measure (ChangeResult::dark_pixels).
  double min_amplitude_counts = 5.0;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// One new object's pixels.
struct ChangeSegment {
  std::vector<int> pixels;  ///< indices, in scan order
  int min_u = 0, min_v = 0, max_u = 0, max_v = 0;  ///< bounding box, inclusive
};

struct ChangeResult {
  /// Components, largest first.
  std::vector<ChangeSegment> segments;
  /// Share of the pixels valid in both frames that are nearer or farther than the
  /// background by more than the threshold.
  double changed_fraction = 0;
  int flying_pixels = 0;  ///< foreground candidates rejected as mixed pixels
  /// The largest connected set (of at least min_pixels) of pixels valid and above the minimum
  /// amplitude in the background and invalid or below it in the scene, 0 when none: an object
  /// darker than the camera's minimum amplitude.
  int dark_pixels = 0;
  /// Set when the comparison is meaningless (another camera pose), else empty.
  std::string reason;
};

/// The standard deviation of background − scene range at pixel k: √(σ_bg²/N_bg + σ²/n), σ_bg
/// and σ the two averages' single-frame standard deviations (the background's where the
/// scene's is unknown; 0 where neither is known) and n the scene's frames at that pixel, m.
double DifferenceSigma(const BackgroundModel& background, const tof::Frame& scene, std::size_t k, double n);

/// Compares an averaged scene frame (`frames` averaged) with the background. `exclude`, when
/// not empty, marks pixels (non-zero) never to be foreground: the arm's predicted silhouette.
/// Throws std::invalid_argument when the sizes differ.
ChangeResult DetectChanges(const BackgroundModel& background, const tof::Frame& scene, int frames,
                           const ChangeConfig& config, const std::vector<std::uint8_t>& exclude = {});

}  // namespace tofarm::objects
