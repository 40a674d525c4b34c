#pragma once
/// Checking the pulse widths of a requested pose against the servos' pulse ranges and the
/// joints' limits before the pose is used (forward kinematics, a simulated pose). Out-of-range
/// pulse widths are rejected, never clamped.

#include <optional>
#include <string>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"

namespace tofarm::arm {

/// Checks joints base, shoulder, … (the first `joint_count` of them) in that order: the pulse
/// width within the servo's [min_us, max_us], then the angle the servo map gives within the
/// joint's limits (with PulseFromAngle's tolerances; the gripper's pulse range only). Returns
/// nullopt when every one is inside; otherwise why the first offending joint is not, quoting
/// it as `name=pulse`, e.g. "'base=3000': outside the base servo's range [500, 2500] µs" or
/// "'elbow=900': elbow angle -144.0° is outside [-165, 0]°".
std::optional<std::string> PulseWidthsViolation(const ArmModel& arm, const PulseWidths& pulses,
                                                int joint_count = kKinematicJointCount);

}  // namespace tofarm::arm
