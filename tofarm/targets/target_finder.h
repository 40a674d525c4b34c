#pragma once
/// The whole path from a processed frame to named targets: segmentation, centroids and
/// identification, with every buffer kept between frames.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/targets/centroid.h"
#include "tofarm/targets/identification.h"
#include "tofarm/targets/segmentation.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::targets {

struct TargetFinderConfig {
  SegmentationConfig segmentation;
  CentroidConfig centroid;
  IdentificationConfig identification;
  /// Only the brightest this many components are centroided (the rest are counted).
  int max_targets = 10;
  /// The discs' diameter, m (arm::ArmGeometry::target_diameter); nullopt: no area checks.
  /// When given, each disc's area on its plane (TargetObservation::area) is compared with
  /// a whole disc's, π d² / 4: a ratio below `min_area_ratio` is a disc partly hidden (by
  /// the arm's own links, the image's border), named but not trusted; above
  /// `max_area_ratio` it is not one disc (two merged, or a bright surface such as a table
  /// near the camera) and takes no part in the naming.
  std::optional<double> disc_diameter;
  double min_area_ratio = 0.93;
  double max_area_ratio = 1.3;
  /// The area's own uncertainty widens the lower limit: a disc is partly hidden by its area
  /// when its ratio is below min(`min_area_ratio`, max(`lowest_area_ratio`, 1 − `area_sigmas`
  /// × its 1σ)), the 1σ FoundTarget::area_ratio_sigma (from the fitted plane's tilt noise).
  /// On small tilted discs the tilt of a plane fitted to a few core pixels is off by degrees,
  /// and their area with it (a whole 9-pixel disc at 51°: 0.92 on one capture, 1.08 on
  /// another); on discs of many pixels the 1σ is small and `min_area_ratio` stays the limit.
  /// `lowest_area_ratio` bounds the widening: below it a disc is flagged whatever its 1σ (a
  /// tool disc 91 % visible measured 0.74 with a 1σ of 0.16); at or above `min_area_ratio` it
  /// leaves `min_area_ratio` alone, and so does `area_sigmas` 0 (the test before 2026-12-25).
  /// Both chosen with target_views_study
  /// (docs/targets.md, "Doubts").
  double area_sigmas = 3;
  double lowest_area_ratio = 0.85;
  /// The area ratio below which a disc whose area ratio has 1σ `area_ratio_sigma` is partly
  /// hidden by its area: min(min_area_ratio, max(lowest_area_ratio, 1 − area_sigmas × σ)); a NaN
  /// σ counts as 0 (min_area_ratio).
  double AreaLimit(double area_ratio_sigma) const;
  /// Also with `disc_diameter`: the disc's smaller second moment on its plane
  /// (TargetObservation::moments) over a whole disc's r²/4 (FoundTarget::moment_ratio). A
  /// disc cut by a straight edge has it lower, in proportion, than its area (91 % visible:
  /// 0.79), and a brightness error common to the disc's pixels does not move it. Below
  /// `min_moment_ratio` a disc of at least `min_moment_pixels` pixels is partly hidden, as for
  /// the area (0 turns the test off). On fewer pixels whole discs spread too far (discs of
  /// 9–12 pixels, mostly tilted: 1st percentile 0.28–0.75 on two seeds) for the test to tell
  /// them apart. Measured with
  /// target_views_study (docs/targets.md, "Doubts").
  double min_moment_ratio = 0.86;
  int min_moment_pixels = 18;
  /// When Find is given the discs' predicted visible fractions (PredictDiscVisibility from a
  /// pose estimate: X_CB, the servo maps and the pulses commanded, the arm's shape), a named
  /// disc predicted less than this much visible is partly hidden, whatever its pixels (a tool
  /// disc 94 % visible can measure a whole disc's area and moments). 0 turns the test off.
  /// Chosen with target_views_study (docs/targets.md, "What the pose predicts").
  double min_predicted_visible = 0.99;
  /// A disc with more than this share of its pixels saturated (NaN x, y, z) is not
  /// trusted: its plane rests on its rim, whose ranges mix disc and background.
  double max_saturated_fraction = 0.2;
  /// When the targets are not named on the amplitude threshold and the frame has a distance
  /// image, segment once more on the range-normalised amplitude A·d²
  /// (Segmenter::SegmentRangeNormalised) and keep that result if it names more.
  bool range_normalised_retry = true;

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

/// One target found in a frame.
struct FoundTarget {
  TargetObservation observation;
  std::optional<Target> name;  ///< nullopt when unnamed
  /// TargetObservation::area over a whole disc's (NaN without TargetFinderConfig::disc_diameter
  /// or without an area).
  double area_ratio = std::numeric_limits<double>::quiet_NaN();
  /// The 1σ of area_ratio (TargetObservation::area_sigma over a whole disc's area; 0 when the
  /// plane is not fitted, NaN as area_ratio).
  double area_ratio_sigma = std::numeric_limits<double>::quiet_NaN();
  /// The smaller of TargetObservation::moments over a whole disc's r²/4 (NaN as area_ratio).
  double moment_ratio = std::numeric_limits<double>::quiet_NaN();
  /// Why the position is not to be used (a disc partly hidden, saturated, not one disc, no
  /// plane fitted and short of a disc's area); empty when it is trusted. A target with a doubt
  /// may still be named.
  std::string doubt;
  bool trusted() const { return doubt.empty() && observation.has_position; }
};

struct FoundTargets {
  /// Brightest component first, at most max_targets.
  std::vector<FoundTarget> targets;
  Identification identification;
  double threshold = 0;      ///< threshold used (amplitude, or A·d² when range_normalised)
  bool range_normalised = false;  ///< found on the range-normalised retry
  int components = 0;        ///< components kept by the segmentation (before max_targets)
};

class TargetFinder {
 public:
  /// `camera` must outlive the finder. Throws std::invalid_argument for a bad config.
  TargetFinder(const tof::CameraModel& camera, TargetFinderConfig config = {});
  const TargetFinderConfig& config() const { return config_; }

  /// Segments, centroids and names the targets of `frame`. `predicted` (per name, in
  /// arm::Target order, frame C, m) helps identification as in IdentifyTargets. The result
  /// stays valid until the next call. Throws std::invalid_argument when the frame does not
  /// match the camera. Not named on amplitude, it tries the range-normalised amplitude
  /// (TargetFinderConfig::range_normalised_retry).
  /// `predicted_visible` (per name, in arm::Target order; NaN: not known) flags the named
  /// discs predicted partly hidden (TargetFinderConfig::min_predicted_visible).
  const FoundTargets& Find(const tof::Frame& frame,
                           const std::optional<std::vector<common::Vector3>>& predicted = std::nullopt,
                           const std::optional<std::vector<double>>& predicted_visible = std::nullopt);
  /// The segmentation of the last Find.
  const Segmentation& segmentation() const { return segmentation_; }

 private:
  // Sets t.area_ratio, t.moment_ratio and returns why t's position is not to be trusted (empty: trusted).
  std::string Doubt(FoundTarget& t) const;
  // Centroids and names the components of segmentation_ into result_.
  void NameComponents(const tof::Frame& frame,
                      const std::optional<std::vector<common::Vector3>>& predicted,
                      const std::optional<std::vector<double>>& predicted_visible);
  TargetFinderConfig config_;
  Segmenter segmenter_;
  CentroidEstimator estimator_;
  Segmentation segmentation_, retry_segmentation_;
  FoundTargets result_, retry_result_;
  std::vector<common::Vector3> positions_;
  std::vector<int> position_owner_;
};

}  // namespace tofarm::targets
