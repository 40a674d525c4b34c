#pragma once
/// What a pose estimate predicts of the target discs' visibility (issue #18): the fraction of
/// each disc's face the camera sees past the arm's own parts, by casting rays from the camera's
/// centre to sample points on the face against the arm's solid shape (arm::ArmShape, posed by
/// the joint angles; the same shape the simulator builds its links from and the markerless fit
/// fits). TargetFinder flags a named disc predicted less than whole as partly hidden
/// (TargetFinderConfig::min_predicted_visible), whatever its pixels look like.
///
/// The discs themselves are not occluders: they lie in one plane (target_offset along the arm
/// plane's normal n from their joints), so the face of one never stands in front of another's.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"

namespace tofarm::targets {

struct DiscVisibilityConfig {
  /// Sample rings on the face, at (k / rings) · 0.97 r, ring k with 8k points (80 at 4, as
  /// target_views_study's truth).
  int rings = 4;
  /// The rings reach this much beyond the face's 0.97 r, m: the visibility of a disc grown by
  /// the pose estimate's uncertainty (a calibration's joint angles are known to a few tenths of
  /// a degree: a millimetre at the tool disc), so that a disc whose edge the estimate puts just
  /// clear of a part or the table is predicted partly hidden too. 0: the face itself (the
  /// truth's test). 1 mm chosen by target_views_study (docs/targets.md, "What the pose
  /// predicts"): at 0 one hidden disc of 92 was missed, at 1 mm none, at 2 mm none with more
  /// false alarms.
  double edge_margin = 0.001;
  /// A part hit less than this before a sample point hides it, m (a hit closer to the point is
  /// the disc's own backing).
  double tolerance = 1e-3;
  /// The table top's depth below B, m: a sample point below it is hidden from a camera above it
  /// when the ray meets the top `tolerance` or more before the point (nullopt: no table; the top
  /// is taken as unbounded).
  std::optional<double> table_below_base;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// The visible fraction of each target disc's face (arm::Target order: three entries, four
/// when `geometry` has a tool target) for the arm of `geometry` and `shape` at joint angles `q`,
/// B at X_CB in the camera's frame C (the camera's centre at C's origin). NaN for a disc whose
/// face looks away from the camera. `hidden_by` (when given) gets, per disc, the name of the
/// part (arm::ShapePrimitive::name, or "table") that hides most of its hidden sample points,
/// empty when none is hidden. Throws std::invalid_argument for a bad config.
std::vector<double> PredictDiscVisibility(const arm::ArmGeometry& geometry, const arm::ArmShape& shape,
                                          const arm::JointAngles& q, const common::RigidTransform& X_CB,
                                          const DiscVisibilityConfig& config = {},
                                          std::vector<std::string>* hidden_by = nullptr);

/// The same at the pulse widths `pulses`, the angles by `arm`'s servo maps, and the table at
/// `arm`'s workspace.table_below_base unless `config` names a table_below_base (no table when
/// neither has one).
std::vector<double> PredictDiscVisibility(const arm::ArmModel& arm, const arm::ArmShape& shape,
                                          const arm::PulseWidths& pulses, const common::RigidTransform& X_CB,
                                          const DiscVisibilityConfig& config = {},
                                          std::vector<std::string>* hidden_by = nullptr);

}  // namespace tofarm::targets
