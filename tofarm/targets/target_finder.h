#pragma once
/// The whole path from a processed frame to named targets: segmentation, centroids and
/// identification, with every buffer kept between frames.

#include <optional>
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

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

/// One target found in a frame.
struct FoundTarget {
  TargetObservation observation;
  std::optional<Target> name;  ///< nullopt when unnamed
};

struct FoundTargets {
  /// Brightest component first, at most max_targets.
  std::vector<FoundTarget> targets;
  Identification identification;
  double threshold = 0;      ///< amplitude threshold used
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
  /// match the camera.
  const FoundTargets& Find(const tof::Frame& frame,
                           const std::optional<std::vector<common::Vector3>>& predicted =
                               std::nullopt);
  /// The segmentation of the last Find.
  const Segmentation& segmentation() const { return segmentation_; }

 private:
  TargetFinderConfig config_;
  Segmenter segmenter_;
  CentroidEstimator estimator_;
  Segmentation segmentation_;
  FoundTargets result_;
  std::vector<common::Vector3> positions_;
  std::vector<int> position_owner_;
};

}  // namespace tofarm::targets
