#pragma once
/// Forward and inverse kinematics of the arm model (arm_model.h), in frame B, and
/// the conversions between pulse widths and joint angles.
///
/// Frame B: origin where the base axis meets the shoulder axis, z along the base axis.
/// In the arm plane at base yaw θ the forward direction is u = (cos θ, sin θ, 0) and the
/// plane's normal, towards the targets, is n = (−sin θ, cos θ, 0).
/// Lengths are metres and angles radians.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"

namespace tofarm::arm {

/// Joint angles of the four positioning joints, rad (conventions in arm_model.h).
struct JointAngles {
  double base = 0;
  double shoulder = 0;
  double elbow = 0;
  double wrist = 0;
  /// The gripper's pitch above B's xy plane: shoulder + elbow + wrist.
  double pitch() const { return shoulder + elbow + wrist; }
};

/// Pulse widths of all five servos, µs, indexed by Joint.
using PulseWidths = std::array<double, kJointCount>;

/// Every point of interest of one arm pose, in one frame (B, or C after Transform).
struct ArmPoints {
  common::Vector3 shoulder, elbow, wrist, tcp;  ///< joint centres on the arm's centre plane
  common::Vector3 shoulder_target, elbow_target, wrist_target;  ///< target disc centres
  std::optional<common::Vector3> tool_target;
};

/// Joint points, target points and tool centre point in B.
ArmPoints ForwardKinematics(const ArmGeometry& geometry, const JointAngles& q);
/// Every point mapped through X_AB (e.g. X_CB for camera coordinates).
ArmPoints TransformPoints(const common::RigidTransform& X_AB, const ArmPoints& points_B);

/// Joint angles for the pulse widths by each servo's map (no limit check).
JointAngles AnglesFromPulses(const ArmModel& arm, const PulseWidths& pulses);

/// Why a target or a pulse cannot be used.
struct LimitViolation {
  Joint joint;
  std::string message;  ///< e.g. "shoulder pulse 2612 µs is outside [500, 2500] µs"
};

/// Pulse width for one joint's angle (rad); a result outside [min_us, max_us] or an angle
/// outside the joint limits is rejected with the joint's name, never clamped.
struct PulseResult {
  std::optional<double> pulse_us;
  std::optional<LimitViolation> violation;
};
PulseResult PulseFromAngle(const ArmModel& arm, Joint joint, double angle);
/// Pulse widths for all four positioning joints (the gripper's entry is left at 1500 µs).
struct PulsesResult {
  std::optional<PulseWidths> pulses;
  std::optional<LimitViolation> violation;
};
PulsesResult PulsesFromAngles(const ArmModel& arm, const JointAngles& q);

struct IkSolution {
  JointAngles angles;
  ElbowBranch branch = ElbowBranch::kUp;
  bool reach_back = false;  ///< base yaw + 180°, reaching over the top
  /// Pulse widths when every joint is within its limits.
  std::optional<PulseWidths> pulses;
  std::optional<LimitViolation> violation;
};

struct IkOptions {
  /// Preferred branch; nullopt uses the arm model's preferred_branch.
  std::optional<ElbowBranch> branch;
  bool allow_reach_back = true;
};

struct IkResult {
  bool reachable = false;
  /// The chosen solution (inside every limit), when reachable.
  std::optional<IkSolution> solution;
  /// Every geometric solution found (up to four: two branches × normal/reach-back).
  std::vector<IkSolution> candidates;
  /// Why not reachable, e.g. "target is 12.3 mm beyond reach", "target is too close to
  /// the shoulder", "elbow angle -171.2° is outside [-150, 0]°"; empty when reachable.
  std::string reason;
};

/// The paper's IK: x, y, z of the tool centre point in B plus the gripper pitch (rad) above
/// B's xy plane. Base yaw by atan2; wrist point = target − L3 along the pitch; elbow by
/// intersecting the circle of radius L1 about the shoulder with the circle of radius L2
/// about the wrist point. An unreachable target is a result with a reason, not an exception.
IkResult SolveIk(const ArmModel& arm, const common::Vector3& p_BE, double pitch,
                 const IkOptions& options = {});

}  // namespace tofarm::arm
