#pragma once
/// Forward and inverse kinematics of the arm model (arm_model.h), in frame B, and
/// the conversions between pulse widths and joint angles.
///
/// Frame B: origin where the base axis meets the shoulder axis, z along the base axis.
/// In the arm plane at base yaw θ the forward direction is u = (cos θ, sin θ, 0) and the
/// plane's normal, towards the targets, is n = (−sin θ, cos θ, 0).
/// Lengths are metres and angles radians.

#include <array>
#include <new>
#include <type_traits>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/fast_math.h"
#include "tofarm/common/geometry.h"
#include "tofarm/common/units.h"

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

namespace kinematics_detail {
inline void SinCos(double a, double& s, double& c) { common::FastSinCos(a, s, c); }
template <typename T>
inline void SinCos(const T& a, T& s, T& c) {
  using std::cos;
  using std::sin;
  s = sin(a);
  c = cos(a);
}
}  // namespace kinematics_detail

/// The geometry that forward kinematics needs, as scalars of type T (double, or a Ceres Jet
/// when the calibration estimates the lengths). Metres; fields as in ArmGeometry.
template <typename T>
struct GeometryT {
  T shoulder_elbow, elbow_wrist, wrist_tool, target_offset;
  std::optional<T> tool_target;
};
/// ArmGeometry's lengths as GeometryT<T>.
template <typename T>
GeometryT<T> GeometryAs(const ArmGeometry& g) {
  GeometryT<T> out{T(g.shoulder_elbow), T(g.elbow_wrist), T(g.wrist_tool), T(g.target_offset), {}};
  if (g.tool_target) out.tool_target = T(*g.tool_target);
  return out;
}

/// Every point of interest of one arm pose, in one frame (B, or C after Transform).
template <typename T>
struct ArmPointsT {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  Vec3 shoulder, elbow, wrist, tcp;  ///< joint centres on the arm's centre plane
  Vec3 shoulder_target, elbow_target, wrist_target;  ///< target disc centres
  std::optional<Vec3> tool_target;
  /// The centre of `target`; nullptr for the tool target of an arm without one.
  const Vec3* target(Target t) const {
    switch (t) {
      case Target::kShoulder:
        return &shoulder_target;
      case Target::kElbow:
        return &elbow_target;
      case Target::kWrist:
        return &wrist_target;
      case Target::kTool:
        return tool_target ? &*tool_target : nullptr;
    }
    return nullptr;
  }
};
using ArmPoints = ArmPointsT<double>;

/// The arm's one forward kinematics, templated on the scalar: FK, IK's checks, the target
/// predictions and the calibration's residuals (Ceres Jets) all call it. Joint angles in rad
/// (conventions in arm_model.h), points in B. In the arm plane at base yaw θ, u = (cos θ,
/// sin θ, 0) points forward and n = (−sin θ, cos θ, 0) towards the targets; each link's
/// direction is cos(a)·u + sin(a)·z_B with a the link's elevation (shoulder, shoulder + elbow,
/// shoulder + elbow + wrist). The targets sit target_offset along n from their joints; the
/// tool target tool_target along the gripper from the wrist.
template <typename T>
ArmPointsT<T> ForwardKinematicsT(const GeometryT<T>& g, const T& base, const T& shoulder,
                                 const T& elbow, const T& wrist) {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  T c0, s0, c1, s1, c2, s2, c3, s3;
  const T a1 = shoulder, a2 = shoulder + elbow, a3 = a2 + wrist;
  kinematics_detail::SinCos(base, s0, c0);
  kinematics_detail::SinCos(a1, s1, c1);
  kinematics_detail::SinCos(a2, s2, c2);
  kinematics_detail::SinCos(a3, s3, c3);
  const Vec3 u(c0, s0, T(0));
  const Vec3 n(-s0, c0, T(0));
  const Vec3 z(T(0), T(0), T(1));
  const Vec3 d1 = c1 * u + s1 * z;
  const Vec3 d2 = c2 * u + s2 * z;
  const Vec3 d3 = c3 * u + s3 * z;
  const Vec3 offset = g.target_offset * n;

  ArmPointsT<T> p;
  p.shoulder = Vec3(T(0), T(0), T(0));
  p.elbow = g.shoulder_elbow * d1;
  p.wrist = p.elbow + g.elbow_wrist * d2;
  p.tcp = p.wrist + g.wrist_tool * d3;
  p.shoulder_target = p.shoulder + offset;
  p.elbow_target = p.elbow + offset;
  p.wrist_target = p.wrist + offset;
  if (g.tool_target) p.tool_target = p.wrist + *g.tool_target * d3 + offset;
  return p;
}

/// A joint's angle (rad) for a pulse width by its servo map (ServoAngleDeg), templated for the
/// calibration's residuals.
template <typename T>
T JointAngleFromPulse(const T& gain_deg_per_us, const T& offset_deg, double pulse_us) {
  return ServoAngleDeg(gain_deg_per_us, offset_deg, pulse_us) * T(common::kPi / 180.0);
}

/// Joint points, target points and tool centre point in B (ForwardKinematicsT<double>).
ArmPoints ForwardKinematics(const ArmGeometry& geometry, const JointAngles& q);
/// Every point mapped through X_AB (e.g. X_CB for camera coordinates).
ArmPoints TransformPoints(const common::RigidTransform& X_AB, const ArmPoints& points_B);
/// Where `target` is in C for the pulse widths, by `arm`'s maps and geometry and X_CB;
/// nullopt for the tool target of an arm without one. Metres.
std::optional<common::Vector3> PredictTarget(const ArmModel& arm, const common::RigidTransform& X_CB,
                                             const PulseWidths& pulses, Target target);

/// Joint angles for the pulse widths by each servo's map (no limit check).
JointAngles AnglesFromPulses(const ArmModel& arm, const PulseWidths& pulses);

/// The gripper pitch of pose `q` as SolveIk takes it (rad): the gripper's angle above B's
/// xy plane, measured from the horizontal direction that points from the base axis towards
/// the tool centre point. Equals q.pitch() when the tool centre point is in front of the base
/// axis in the arm plane and π − q.pitch() (wrapped to (−π, π]) when it is behind (reach-back).
/// For a tool centre point on the base axis the arm plane's forward direction u is used.
double IkPitch(const ArmGeometry& geometry, const JointAngles& q);

/// Why a target or a pulse cannot be used: which joint, which limit and by what value. The
/// text is formatted only when asked for (message()), so a rejected IK candidate costs no
/// allocation.
struct LimitViolation {
  enum class Kind { kAngle, kPulse };
  Joint joint = Joint::kBase;
  Kind kind = Kind::kAngle;
  double value = 0;  ///< the offending angle (deg) or pulse width (µs)
  double lo = 0;     ///< the limit range, same unit
  double hi = 0;
  /// e.g. "shoulder pulse 2612.0 µs is outside [500, 2500] µs"
  std::string message() const;
};

/// Pulse width for one joint's angle (rad); a result outside [min_us, max_us] or an angle
/// outside the joint limits is rejected with the joint's name, never clamped.
struct PulseResult {
  std::optional<double> pulse_us;
  std::optional<LimitViolation> violation;
};
PulseResult PulseFromAngle(const ArmModel& arm, Joint joint, double angle);
/// Pulse widths for all four positioning joints (the gripper's entry is left at kNeutralPulseUs).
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
  /// The first limit violated (joints in the order base, shoulder, elbow, wrist). Neither
  /// this nor `pulses` is set for a candidate left unchecked (IkOptions::check_all_candidates).
  std::optional<LimitViolation> violation;
};

struct IkOptions {
  /// Preferred branch; nullopt uses the arm model's preferred_branch.
  std::optional<ElbowBranch> branch;
  bool allow_reach_back = true;
  /// Base yaw (rad) used when the target lies on the base axis, where atan2 leaves the yaw
  /// undefined: pass the current yaw to avoid turning the base.
  double base_on_axis = 0;
  /// Check the limits of every candidate. By default candidates after the chosen one are
  /// left unchecked (neither pulses nor violation set), which keeps a solve cheap.
  bool check_all_candidates = false;
};

/// Up to four IK candidates held in place (no allocation, and slots are not initialised until
/// used, which keeps a solve cheap); reads like a const vector.
class IkCandidates {
 public:
  static constexpr int kCapacity = 4;
  IkCandidates() {}  // NOLINT: the slots stay uninitialised until Add()
  std::size_t size() const { return static_cast<std::size_t>(count_); }
  bool empty() const { return count_ == 0; }
  const IkSolution& operator[](std::size_t i) const { return slots_[i].solution; }
  const IkSolution* begin() const { return &slots_[0].solution; }
  const IkSolution* end() const { return &slots_[0].solution + count_; }
  /// Appends a default candidate and returns it (at most kCapacity).
  IkSolution& Add() {
    IkSolution* c = &slots_[count_++].solution;
    return *new (c) IkSolution;  // default- (not value-) initialised: no memset
  }

 private:
  union Slot {
    Slot() {}  // NOLINT
    IkSolution solution;
  };
  static_assert(std::is_trivially_destructible_v<IkSolution> &&
                std::is_trivially_copyable_v<IkSolution>);
  Slot slots_[kCapacity];
  int count_ = 0;
};

struct IkResult {
  bool reachable = false;
  /// The chosen solution (inside every limit), when reachable.
  std::optional<IkSolution> solution;
  /// Every geometric solution found (up to four: two branches × normal/reach-back), in the
  /// order of preference: the yaw within the base's limits first (the normal yaw when both
  /// or neither are), the preferred branch first within a yaw. One branch per yaw at full
  /// extension, where the two circles touch.
  IkCandidates candidates;
  /// Why not reachable, e.g. "target is 12.3 mm beyond reach at pitch ...", "target is too
  /// close at pitch ...", or every candidate's violation ("... elbow up: elbow angle -172.8° is
  /// outside [-165, 0]°; ..."); empty when reachable. Details in docs/arm.md.
  std::string reason;
  /// Informational remark, e.g. that the target is on the base axis and which yaw was used;
  /// empty otherwise.
  std::string note;
};

/// A joint's limits as IkSolver uses them: radians for the wrap, degrees and µs with the
/// checks' tolerances applied, and the servo map.
struct IkJointLimits {
  double lo_rad = 0, hi_rad = 0, mid_rad = 0;
  double min_deg = 0, max_deg = 0;  ///< joint limits widened by the angle tolerance
  double min_us = 0, max_us = 0;    ///< pulse limits widened by the pulse tolerance
  double offset_deg = 0, gain_deg_per_us = 0;  ///< the servo map
};

/// SolveIk for one arm with the arm's constants (limits in radians, tolerances, servo maps)
/// prepared once, as KDL's solvers are built once per chain. It refers to `arm`, which must
/// outlive it and not change while it is used (build a new solver after changing the arm).
class IkSolver {
 public:
  explicit IkSolver(const ArmModel& arm);
  /// As SolveIk(arm, p_BE, pitch, options).
  IkResult Solve(const common::Vector3& p_BE, double pitch, const IkOptions& options = {}) const;
  const ArmModel& arm() const { return *arm_; }

 private:
  const ArmModel* arm_;
  IkJointLimits limits_[kKinematicJointCount];
};

/// The paper's IK (Fig. 1): x, y, z of the tool centre point in B plus the gripper pitch
/// (rad) above B's xy plane, measured from the horizontal direction pointing away from the
/// base axis towards the target (0: gripper horizontal pointing outwards, −π/2: pointing
/// down; see IkPitch). Base yaw by atan2 (and + π, reaching back); wrist point = target − L3
/// along the pitch; elbow by intersecting the circle of radius L1 about the shoulder with the
/// circle of radius L2 about the wrist point. The chosen solution is the first candidate
/// (IkResult::candidates) inside every joint and pulse limit. Elbow up: the elbow lies above
/// the shoulder→wrist line (a wrist point on the base axis counts as in front of it). A target
/// on the base axis takes options.base_on_axis as its yaw and says so in IkResult::note.
/// An unreachable target (or a non-finite input) is a result with a reason, not an exception.
/// For many solves on one arm, an IkSolver does the same with the arm's constants prepared once.
IkResult SolveIk(const ArmModel& arm, const common::Vector3& p_BE, double pitch,
                 const IkOptions& options = {});

}  // namespace tofarm::arm
