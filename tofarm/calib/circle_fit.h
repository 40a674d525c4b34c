#pragma once
/// Circle fits for the base calibration: a target carried round the base axis runs on a
/// circle about that axis (the paper's Section 5: "the target will move in a circle of
/// radius 44 mm"). Every target's circle shares the axis, so the circles of the shoulder,
/// elbow, wrist and tool targets are combined into one base axis and base point.
///
/// Points and results are in the camera frame C, metres.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"

namespace tofarm::calib {

/// A circle in space.
struct Circle3 {
  common::Vector3 center = common::Vector3::Zero();
  common::Vector3 normal = common::Vector3::UnitZ();  ///< unit normal of the circle's plane
  double radius = 0;
  /// RMS distance of the fitted points from the circle (0 for three points), m.
  double rms_residual = 0;
};

/// Fits a circle to three or more points: through three points exactly (the circumcircle);
/// for more, the least-squares plane (SVD) and then the circle in that plane that minimises
/// the points' radial distances (Gauss–Newton started from the algebraic fit). The normal's
/// sign is arbitrary. nullopt when there are fewer than three points or they are (nearly)
/// collinear.
std::optional<Circle3> FitCircle(const std::vector<common::Vector3>& points);

/// One axis of rotation with the circles it was fitted from.
struct AxisFit {
  common::Vector3 direction = common::Vector3::UnitZ();  ///< unit
  common::Vector3 point = common::Vector3::Zero();       ///< a point on the axis
  std::vector<Circle3> circles;  ///< per input point set, with normals along `direction`
  /// RMS distance of each circle's centre from the combined axis, m.
  double center_rms = 0;
};

/// Combines the circles traced by several targets rotating about one axis (each point set
/// holds one target's positions at several base yaws; the sets need not be the same size,
/// sets with fewer than three points are skipped): the direction is the weighted mean of
/// the circles' normals (weights: number of points × radius², sign-aligned with the first
/// usable set's normal), the point the least-squares line through the circle centres along
/// that direction. nullopt when no set yields a circle.
std::optional<AxisFit> FitCommonAxis(const std::vector<std::vector<common::Vector3>>& point_sets);

}  // namespace tofarm::calib
