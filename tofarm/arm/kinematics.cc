#include "tofarm/arm/kinematics.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>

#include "tofarm/common/fast_math.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"

namespace tofarm::arm {
namespace {

using common::FastAtan2Finite4;
using common::FastSinCos;
using common::kPi;
using common::Vector3;

constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;
// Tolerances of the limit checks: a value this close outside a limit is accepted as it is
// (not clamped), so that round trips through the maps do not fail on the last bit.
constexpr double kAngleToleranceDeg = 1e-9;
constexpr double kPulseToleranceUs = 1e-6;
// Two circles closer to tangency than this (m) are treated as tangent.
constexpr double kTangentTolerance = 1e-12;
// A target closer to the base axis than this (m) has no defined yaw.
constexpr double kOnAxisTolerance = 1e-12;

// A small text buffer for the violation messages, formatted without locale or streams so
// that a rejected IK candidate stays cheap.
class MessageBuffer {
 public:
  void Append(std::string_view s) {
    const std::size_t n = std::min(s.size(), sizeof buf_ - size_);
    std::memcpy(buf_ + size_, s.data(), n);
    size_ += n;
  }
  // `v` with one decimal.
  void AppendFixed1(double v) {
    if (!(std::abs(v) < 1e15)) return AppendChars(v);
    const bool negative = v < 0;
    const long long tenths = static_cast<long long>(std::abs(v) * 10 + 0.5);
    if (negative && tenths > 0) Append("-");
    AppendInteger(tenths / 10);
    char frac[2] = {'.', static_cast<char>('0' + tenths % 10)};
    Append(std::string_view(frac, 2));
  }
  // `v` in its shortest form: whole numbers without a decimal point.
  void AppendShort(double v) {
    if (std::abs(v) < 1e15 && v == std::floor(v)) {
      long long n = static_cast<long long>(v);
      if (n < 0) {
        Append("-");
        n = -n;
      }
      return AppendInteger(n);
    }
    AppendChars(v);
  }
  std::string str() const { return std::string(buf_, size_); }

 private:
  void AppendInteger(long long n) {
    char digits[24];
    int k = 0;
    do {
      digits[k++] = static_cast<char>('0' + n % 10);
      n /= 10;
    } while (n > 0);
    while (k > 0 && size_ < sizeof buf_) buf_[size_++] = digits[--k];
  }
  void AppendChars(double v) {
    const auto r = std::to_chars(buf_ + size_, buf_ + sizeof buf_, v);
    if (r.ec == std::errc()) size_ = static_cast<std::size_t>(r.ptr - buf_);
  }
  char buf_[160];
  std::size_t size_ = 0;
};

// Appends `v` with `decimals` decimals (for reasons and notes), never a partial number.
void AppendNumber(std::string& out, double v, int decimals) {
  out += common::FormatFixed(v, decimals);
}

LimitViolation AngleViolation(Joint joint, double angle_deg, const ServoMap& s) {
  return {joint, LimitViolation::Kind::kAngle, angle_deg, s.min_angle_deg, s.max_angle_deg};
}

LimitViolation PulseViolation(Joint joint, double pulse_us, const ServoMap& s) {
  return {joint, LimitViolation::Kind::kPulse, pulse_us, s.min_us, s.max_us};
}

// Within the joint's limits (with CheckLimits' tolerance), rad.
inline bool Contains(const IkJointLimits& l, double angle) {
  const double deg = angle * kDegPerRad;
  return deg >= l.min_deg && deg <= l.max_deg;
}

// The representative of `angle` (rad) modulo 2π nearest the middle of the joint's range, so
// an angle that fits the range at all is returned inside it. Angles already inside are
// returned unchanged. Branch-free (the whole turns are rounded by adding and subtracting
// 1.5·2^52), so random angles cost no mispredictions; the angles SolveIk produces are finite.
inline double WrapIntoLimits(double angle, const IkJointLimits& l) {
  constexpr double kRoundMagic = 6755399441055744.0;
  const double turns = ((angle - l.mid_rad) * (0.5 / kPi) + kRoundMagic) - kRoundMagic;
  const double wrapped = angle - turns * (2 * kPi);
  return angle >= l.lo_rad && angle <= l.hi_rad ? angle : wrapped;
}

// The result of CheckLimits: the first joint out of its limits, if any.
struct LimitCheck {
  int joint = -1;  // -1: within every limit
  bool pulse = false;
  double value = 0;  // angle (deg) or pulse (µs)
};

// A joint's limits prepared from its servo map (IkSolver keeps them; one-off checks make them).
IkJointLimits MakeJointLimits(const ServoMap& s) {
  IkJointLimits l;
  l.lo_rad = s.min_angle_deg * kRadPerDeg;
  l.hi_rad = s.max_angle_deg * kRadPerDeg;
  l.mid_rad = 0.5 * (l.lo_rad + l.hi_rad);
  l.min_deg = s.min_angle_deg - kAngleToleranceDeg;
  l.max_deg = s.max_angle_deg + kAngleToleranceDeg;
  l.min_us = s.min_us - kPulseToleranceUs;
  l.max_us = s.max_us + kPulseToleranceUs;
  l.offset_deg = s.offset_deg;
  l.gain_deg_per_us = s.gain_deg_per_us;
  return l;
}

// One joint's angle (rad) against its joint limits, then its pulse (ServoMap::PulseUs's
// arithmetic) against the pulse limits: false with the offending value (deg or µs) when out.
inline bool CheckJoint(const IkJointLimits& l, double angle, double& us, bool& pulse,
                       double& value) {
  const double deg = angle * kDegPerRad;
  if (!(deg >= l.min_deg && deg <= l.max_deg)) {
    pulse = false;
    value = deg;
    return false;
  }
  us = kNeutralPulseUs + (deg - l.offset_deg) / l.gain_deg_per_us;
  if (!(us >= l.min_us && us <= l.max_us)) {
    pulse = true;
    value = us;
    return false;
  }
  return true;
}

// Pulse widths of the four positioning joints for `q`, or the index of the first joint out
// of its limits (joint limits, then pulse limits) with the offending value.
inline LimitCheck CheckLimits(const IkJointLimits (&limits)[kKinematicJointCount],
                              const JointAngles& q, PulseWidths& pulses) {
  const double angles[kKinematicJointCount] = {q.base, q.shoulder, q.elbow, q.wrist};
  for (int i = 0; i < kKinematicJointCount; ++i) {
    LimitCheck c{i, false, 0};
    if (!CheckJoint(limits[i], angles[i], pulses[i], c.pulse, c.value)) return c;
  }
  pulses[static_cast<int>(Joint::kGripper)] = kNeutralPulseUs;
  return {};
}

LimitViolation Describe(const ArmModel& arm, const LimitCheck& c) {
  const Joint joint = static_cast<Joint>(c.joint);
  return c.pulse ? PulseViolation(joint, c.value, arm.servo(joint))
                 : AngleViolation(joint, c.value, arm.servo(joint));
}

double WrapToPi(double angle) {
  const double w = std::remainder(angle, 2 * kPi);
  return w == -kPi ? kPi : w;
}

std::string Label(ElbowBranch branch, bool reach_back) {
  std::string label = reach_back ? "reach-back " : "";
  label += branch == ElbowBranch::kUp ? "elbow up" : "elbow down";
  return label;
}

}  // namespace

std::string LimitViolation::message() const {
  const bool pulse = kind == Kind::kPulse;
  const std::string_view unit = pulse ? " µs" : "°";
  MessageBuffer m;
  m.Append(JointName(joint));
  m.Append(pulse ? " pulse " : " angle ");
  m.AppendFixed1(value);
  m.Append(unit);
  m.Append(" is outside [");
  m.AppendShort(lo);
  m.Append(", ");
  m.AppendShort(hi);
  m.Append("]");
  m.Append(unit);
  return m.str();
}

ArmPoints ForwardKinematics(const ArmGeometry& geometry, const JointAngles& q) {
  return ForwardKinematicsT(GeometryAs<double>(geometry), q.base, q.shoulder, q.elbow, q.wrist);
}

ArmPoints TransformPoints(const common::RigidTransform& X_AB, const ArmPoints& points_B) {
  ArmPoints p;
  p.shoulder = X_AB * points_B.shoulder;
  p.elbow = X_AB * points_B.elbow;
  p.wrist = X_AB * points_B.wrist;
  p.tcp = X_AB * points_B.tcp;
  p.shoulder_target = X_AB * points_B.shoulder_target;
  p.elbow_target = X_AB * points_B.elbow_target;
  p.wrist_target = X_AB * points_B.wrist_target;
  if (points_B.tool_target) p.tool_target = X_AB * *points_B.tool_target;
  return p;
}

std::optional<Vector3> PredictTarget(const ArmModel& arm, const common::RigidTransform& X_CB,
                                     const PulseWidths& pulses, Target target) {
  const ArmPoints p_B = ForwardKinematics(arm.geometry, AnglesFromPulses(arm, pulses));
  const Vector3* p = p_B.target(target);
  if (p == nullptr) return std::nullopt;
  return X_CB * *p;
}

JointAngles AnglesFromPulses(const ArmModel& arm, const PulseWidths& pulses) {
  auto angle = [&](Joint j) {
    const ServoMap& s = arm.servo(j);
    return JointAngleFromPulse(s.gain_deg_per_us, s.offset_deg, pulses[static_cast<int>(j)]);
  };
  return JointAngles{angle(Joint::kBase), angle(Joint::kShoulder), angle(Joint::kElbow),
                     angle(Joint::kWrist)};
}

double IkPitch(const ArmGeometry& geometry, const JointAngles& q) {
  const double a = q.shoulder + q.elbow;
  const double radial = geometry.shoulder_elbow * std::cos(q.shoulder) +
                        geometry.elbow_wrist * std::cos(a) +
                        geometry.wrist_tool * std::cos(a + q.wrist);
  return radial < 0 ? WrapToPi(kPi - q.pitch()) : WrapToPi(q.pitch());
}

PulseResult PulseFromAngle(const ArmModel& arm, Joint joint, double angle) {
  const ServoMap& s = arm.servo(joint);
  PulseResult r;
  double us = 0, value = 0;
  bool pulse = false;
  if (CheckJoint(MakeJointLimits(s), angle, us, pulse, value)) {
    r.pulse_us = us;
  } else {
    r.violation = pulse ? PulseViolation(joint, value, s) : AngleViolation(joint, value, s);
  }
  return r;
}

PulsesResult PulsesFromAngles(const ArmModel& arm, const JointAngles& q) {
  PulsesResult r;
  PulseWidths pulses{};
  IkJointLimits limits[kKinematicJointCount];
  for (int i = 0; i < kKinematicJointCount; ++i) limits[i] = MakeJointLimits(arm.servos[i]);
  const LimitCheck check = CheckLimits(limits, q, pulses);
  if (check.joint >= 0) {
    r.violation = Describe(arm, check);
  } else {
    r.pulses = pulses;
  }
  return r;
}

IkSolver::IkSolver(const ArmModel& arm) : arm_(&arm) {
  for (int i = 0; i < kKinematicJointCount; ++i) limits_[i] = MakeJointLimits(arm.servos[i]);
}

IkResult SolveIk(const ArmModel& arm, const Vector3& p_BE, double pitch, const IkOptions& options) {
  return IkSolver(arm).Solve(p_BE, pitch, options);
}

IkResult IkSolver::Solve(const Vector3& p_BE, double pitch, const IkOptions& options) const {
  const ArmModel& arm = *arm_;
  const ArmGeometry& g = arm.geometry;
  const double L1 = g.shoulder_elbow, L2 = g.elbow_wrist, L3 = g.wrist_tool;
  const ElbowBranch preferred = options.branch.value_or(arm.preferred_branch);
  IkResult result;
  if (!p_BE.allFinite() || !std::isfinite(pitch) || !std::isfinite(options.base_on_axis)) {
    result.reason = "the target, the pitch or the on-axis yaw is not a finite number";
    return result;
  }

  // Base yaw: the arm plane must contain the target (Fig. 1 of the paper reduces the problem
  // to the plane). r is the target's distance from the base axis, measured along u.
  double r = std::sqrt(p_BE.x() * p_BE.x() + p_BE.y() * p_BE.y());
  double yaw = 0;  // set below, with the other three angles, unless on the axis
  const bool on_axis = r < kOnAxisTolerance;
  if (on_axis) {
    yaw = options.base_on_axis;
    r = p_BE.x() * std::cos(yaw) + p_BE.y() * std::sin(yaw);
    result.note = "target is on the base axis, where the base yaw is undefined; used base ";
    AppendNumber(result.note, yaw * kDegPerRad, 3);
    result.note += "°";
  }

  // Wrist point: the target minus L3 along the gripper, in the arm plane.
  double cp, sp;
  FastSinCos(pitch, sp, cp);
  const double w_r = r - L3 * cp;
  const double w_z = p_BE.z() - L3 * sp;
  // d² = |shoulder→wrist point|²; d itself is only needed in the messages (it is left out of
  // the chain of dependent square roots and divisions that sets a solve's latency).
  const double d2 = w_r * w_r + w_z * w_z;

  auto describe_pitch = [&](std::string& s, double d) {
    s += " at pitch ";
    AppendNumber(s, pitch * kDegPerRad, 1);
    s += "°: the wrist point is ";
    AppendNumber(s, d * 1e3, 1);
    s += " mm from the shoulder, ";
  };
  const double d_max = L1 + L2 + kTangentTolerance;
  if (d2 > d_max * d_max) {
    const double d = std::sqrt(d2);
    result.reason = "target is ";
    AppendNumber(result.reason, (d - (L1 + L2)) * 1e3, 1);
    result.reason += " mm beyond reach";
    describe_pitch(result.reason, d);
    result.reason += "at most ";
    AppendNumber(result.reason, (L1 + L2) * 1e3, 1);
    result.reason += " mm";
    return result;
  }
  const double d_min = std::abs(L1 - L2);
  const double d_low = std::max(d_min - kTangentTolerance, kTangentTolerance);
  if (d2 < d_low * d_low) {
    result.reason = "target is too close";
    describe_pitch(result.reason, std::sqrt(d2));
    result.reason += "at least ";
    AppendNumber(result.reason, d_min * 1e3, 1);
    result.reason += " mm";
    return result;
  }

  // Intersection of the circle of radius L1 about the shoulder with the circle of radius L2
  // about the wrist point: the elbow sits at a along the shoulder→wrist line and ±h across it,
  // a = (L1² − L2² + d²)/(2d), h = √(L1² − a²). The angles need only the ratios, so they are
  // taken of A = 2d·a, H = 2d·h = √(4d²L1² − A²) and 2d·(d − a) = 2d² − A: no √d, no division.
  const double A = L1 * L1 - L2 * L2 + d2;
  const double B = 4 * d2 * L1 * L1;
  const double H2 = B - A * A;
  const double H = H2 > 0 ? std::sqrt(H2) : 0.0;
  // Tangent circles: h ≤ tolerance (H² ≤ 4d²·tolerance²), or H² zero within its own rounding
  // (a few ulps of B = A² at tangency; h below about 5 nm).
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const bool tangent = H2 <= 4 * d2 * (kTangentTolerance * kTangentTolerance) + 4 * kEps * B;
  // Four angles at once: the base yaw (unless on the axis), the direction psi of the
  // shoulder→wrist line, and the upper arm's (alpha) and the forearm's (beta) angles from
  // that line. Every pair is finite and not both zero: r > 0, d > 0, H² + A² = 4d²L1² and
  // H² + (2d² − A)² = 4d²L2².
  const double ys[4] = {p_BE.y(), w_z, H, H};
  const double xs[4] = {p_BE.x(), w_r, A, 2 * d2 - A};
  double angles[4];
  FastAtan2Finite4(ys, xs, angles);
  if (!on_axis) yaw = angles[0];
  const double psi = angles[1], alpha = angles[2], beta = angles[3];
  // s = +1: elbow counter-clockwise of the line (seen with u to the right, z up). That is
  // above the line when the wrist is in front of the shoulder (w_r > 0). A wrist point on
  // the base axis (to within rounding, e.g. of cos(π/2)) counts as in front, which keeps the
  // labels continuous from that side.
  const double s_up = w_r >= -kOnAxisTolerance ? 1.0 : -1.0;

  // The two elbow solutions in the normal yaw's plane; reach-back mirrors them.
  const double ab = alpha + beta;
  const double sh_up = psi + s_up * alpha, el_up = -s_up * ab;
  const double sh_down = psi - s_up * alpha, el_down = s_up * ab;
  const bool up_first = preferred == ElbowBranch::kUp;
  const ElbowBranch first_branch = up_first ? ElbowBranch::kUp : ElbowBranch::kDown;
  const ElbowBranch second_branch = up_first ? ElbowBranch::kDown : ElbowBranch::kUp;
  const double sh_first = up_first ? sh_up : sh_down, el_first = up_first ? el_up : el_down;
  const double sh_second = up_first ? sh_down : sh_up, el_second = up_first ? el_down : el_up;

  // The yaw whose base angle is within the base's limits comes first; when both are (or
  // neither is), the normal yaw does.
  const IkJointLimits& base_limits = limits_[static_cast<int>(Joint::kBase)];
  const IkJointLimits& shoulder_limits = limits_[static_cast<int>(Joint::kShoulder)];
  const IkJointLimits& elbow_limits = limits_[static_cast<int>(Joint::kElbow)];
  const IkJointLimits& wrist_limits = limits_[static_cast<int>(Joint::kWrist)];
  const double yaw_normal = WrapIntoLimits(yaw, base_limits);
  const bool allow_back = options.allow_reach_back;
  const double yaw_back = allow_back ? WrapIntoLimits(yaw + kPi, base_limits) : 0.0;
  const bool back_first =
      allow_back && !Contains(base_limits, yaw_normal) && Contains(base_limits, yaw_back);

  // One candidate: its angles always, its limits while no solution is chosen (or on request).
  const bool check_all = options.check_all_candidates;
  auto add = [&](double shoulder, double elbow, ElbowBranch branch,
                 bool reach_back) {
    double wrist = pitch - shoulder - elbow;
    if (reach_back) {
      // Mirror image in the arm plane: turn the base half a turn and reflect every pitch
      // joint about the vertical. "Above the line" is unchanged by the mirror.
      shoulder = kPi - shoulder;
      elbow = -elbow;
      wrist = -wrist;
    }
    IkSolution& c = result.candidates.Add();
    c.branch = branch;
    c.reach_back = reach_back;
    c.angles.base = reach_back ? yaw_back : yaw_normal;
    c.angles.shoulder = WrapIntoLimits(shoulder, shoulder_limits);
    c.angles.elbow = WrapIntoLimits(elbow, elbow_limits);
    c.angles.wrist = WrapIntoLimits(wrist, wrist_limits);
    if (result.solution && !check_all) return;  // left unchecked
    PulseWidths pulses;
    const LimitCheck check = CheckLimits(limits_, c.angles, pulses);
    if (check.joint >= 0) {
      c.violation = Describe(arm, check);
    } else {
      c.pulses = pulses;
      if (!result.solution) result.solution = c;
    }
  };
  auto add_yaw = [&](bool reach_back) {
    add(sh_first, el_first, first_branch, reach_back);
    if (!tangent) add(sh_second, el_second, second_branch, reach_back);
  };
  add_yaw(back_first);
  if (allow_back) add_yaw(!back_first);

  result.reachable = result.solution.has_value();
  if (!result.reachable) {
    result.reason = "no solution within the joint and pulse limits";
    for (const IkSolution& c : result.candidates) {
      result.reason += "; ";
      result.reason += Label(c.branch, c.reach_back);
      result.reason += ": ";
      result.reason += c.violation->message();
    }
  }
  return result;
}

}  // namespace tofarm::arm
