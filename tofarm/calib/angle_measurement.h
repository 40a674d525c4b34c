#pragma once
/// Joint angles measured from target positions in the base frame B (conventions of
/// tofarm/arm/arm_model.h): base yaw from the arm plane (where the targets sit about the
/// base axis), shoulder from elbow − shoulder, elbow from wrist − elbow relative to the
/// upper arm, wrist from tool − wrist relative to the forearm. The target offset cancels
/// in every difference because all targets sit `target_offset` off the centre plane.

#include <optional>

#include "tofarm/calib/observations.h"

namespace tofarm::calib {

/// Measured angles, rad; nullopt where a needed target is missing.
struct MeasuredAngles {
  std::optional<double> base, shoulder, elbow, wrist;
};

/// Base yaw (rad, (−π, π]) of the arm plane: the θ that puts every target at
/// `target_offset` (m) along the plane's normal n(θ) = (−sin θ, cos θ, 0), by Gauss–Newton
/// started from the shoulder target's direction. Targets in B, metres.
std::optional<double> MeasureBaseYaw(const TargetPositions& p_BT, double target_offset);

/// All four angles from targets in B. The pitch angles use the arm plane of `base_yaw`
/// (measured, or from the map when the base is known better than this capture tells).
MeasuredAngles MeasureJointAngles(const TargetPositions& p_BT, double base_yaw);

/// Wraps an angle to (−π, π].
double WrapAngle(double angle);

}  // namespace tofarm::calib
