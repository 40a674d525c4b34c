#include "tofarm/arm/kinematics.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>
#include <system_error>

#include "tofarm/arm/fast_atan2.h"
#include "tofarm/common/units.h"

namespace tofarm::arm {
namespace {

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

// Appends `v` with `decimals` decimals (for reasons and notes).
void AppendNumber(std::string& out, double v, int decimals) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  out.append(buf, r.ptr);
}

LimitViolation Violation(Joint joint, std::string_view what, double value, double lo, double hi,
                         std::string_view unit) {
  MessageBuffer m;
  m.Append(JointName(joint));
  m.Append(what);
  m.AppendFixed1(value);
  m.Append(unit);
  m.Append(" is outside [");
  m.AppendShort(lo);
  m.Append(", ");
  m.AppendShort(hi);
  m.Append("]");
  m.Append(unit);
  return LimitViolation{joint, m.str()};
}

LimitViolation AngleViolation(Joint joint, double angle_deg, const ServoMap& s) {
  return Violation(joint, " angle ", angle_deg, s.min_angle_deg, s.max_angle_deg, "°");
}

LimitViolation PulseViolation(Joint joint, double pulse_us, const ServoMap& s) {
  return Violation(joint, " pulse ", pulse_us, s.min_us, s.max_us, " µs");
}

// A joint's limits in radians.
struct LimitsRad {
  double lo, hi, mid;
  explicit LimitsRad(const ServoMap& s)
      : lo(s.min_angle_deg * kRadPerDeg), hi(s.max_angle_deg * kRadPerDeg), mid(0.5 * (lo + hi)) {}
};

// The representative of `angle` (rad) modulo 2π nearest the middle of the joint's range, so
// an angle that fits the range at all is returned inside it. Angles already inside are
// returned unchanged. (Loops rather than std::remainder, which is slow; the angles SolveIk
// produces are finite and within a few turns.)
inline double WrapIntoLimits(double angle, const LimitsRad& l) {
  if (angle >= l.lo && angle <= l.hi) return angle;
  while (angle > l.mid + kPi) angle -= 2 * kPi;
  while (angle < l.mid - kPi) angle += 2 * kPi;
  return angle;
}

// Pulse widths of the four positioning joints for `q`, or the index of the first joint out of
// its limits (joint limits, then pulse limits) with the offending value.
struct LimitCheck {
  int joint = -1;  // -1: within every limit
  bool pulse = false;
  double value = 0;  // angle (deg) or pulse (µs)
};

inline LimitCheck CheckLimits(const ArmModel& arm, const JointAngles& q, PulseWidths& pulses) {
  const double angles[kKinematicJointCount] = {q.base, q.shoulder, q.elbow, q.wrist};
  for (int i = 0; i < kKinematicJointCount; ++i) {
    const ServoMap& s = arm.servos[i];
    const double deg = angles[i] * kDegPerRad;
    if (!(deg >= s.min_angle_deg - kAngleToleranceDeg &&
          deg <= s.max_angle_deg + kAngleToleranceDeg)) {
      return {i, false, deg};
    }
    const double us = s.PulseUs(deg);
    if (!(us >= s.min_us - kPulseToleranceUs && us <= s.max_us + kPulseToleranceUs)) {
      return {i, true, us};
    }
    pulses[i] = us;
  }
  pulses[static_cast<int>(Joint::kGripper)] = 1500;
  return {};
}

[[gnu::noinline]] LimitViolation Describe(const ArmModel& arm, const LimitCheck& c) {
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

ArmPoints ForwardKinematics(const ArmGeometry& geometry, const JointAngles& q) {
  const double c0 = std::cos(q.base), s0 = std::sin(q.base);
  const Vector3 u(c0, s0, 0);
  const Vector3 n(-s0, c0, 0);
  const Vector3 z = Vector3::UnitZ();
  const double a1 = q.shoulder, a2 = q.shoulder + q.elbow, a3 = a2 + q.wrist;
  const Vector3 d1 = std::cos(a1) * u + std::sin(a1) * z;
  const Vector3 d2 = std::cos(a2) * u + std::sin(a2) * z;
  const Vector3 d3 = std::cos(a3) * u + std::sin(a3) * z;
  const Vector3 offset = geometry.target_offset * n;

  ArmPoints p;
  p.shoulder = Vector3::Zero();
  p.elbow = geometry.shoulder_elbow * d1;
  p.wrist = p.elbow + geometry.elbow_wrist * d2;
  p.tcp = p.wrist + geometry.wrist_tool * d3;
  p.shoulder_target = p.shoulder + offset;
  p.elbow_target = p.elbow + offset;
  p.wrist_target = p.wrist + offset;
  if (geometry.tool_target) p.tool_target = p.wrist + *geometry.tool_target * d3 + offset;
  return p;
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

JointAngles AnglesFromPulses(const ArmModel& arm, const PulseWidths& pulses) {
  auto angle = [&](Joint j) {
    return arm.servo(j).AngleDeg(pulses[static_cast<int>(j)]) * kRadPerDeg;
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
  const double angle_deg = angle * kDegPerRad;
  PulseResult r;
  if (!(angle_deg >= s.min_angle_deg - kAngleToleranceDeg &&
        angle_deg <= s.max_angle_deg + kAngleToleranceDeg)) {
    r.violation = AngleViolation(joint, angle_deg, s);
    return r;
  }
  const double pulse = s.PulseUs(angle_deg);
  if (!(pulse >= s.min_us - kPulseToleranceUs && pulse <= s.max_us + kPulseToleranceUs)) {
    r.violation = PulseViolation(joint, pulse, s);
    return r;
  }
  r.pulse_us = pulse;
  return r;
}

PulsesResult PulsesFromAngles(const ArmModel& arm, const JointAngles& q) {
  PulsesResult r;
  PulseWidths pulses{};
  const LimitCheck check = CheckLimits(arm, q, pulses);
  if (check.joint >= 0) {
    r.violation = Describe(arm, check);
  } else {
    r.pulses = pulses;
  }
  return r;
}

IkResult SolveIk(const ArmModel& arm, const Vector3& p_BE, double pitch, const IkOptions& options) {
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
  double yaw;
  if (r < kOnAxisTolerance) {
    yaw = options.base_on_axis;
    r = p_BE.x() * std::cos(yaw) + p_BE.y() * std::sin(yaw);
    result.note = "target is on the base axis, where the base yaw is undefined; used base ";
    AppendNumber(result.note, yaw * kDegPerRad, 3);
    result.note += "°";
  } else {
    yaw = FastAtan2(p_BE.y(), p_BE.x());
  }

  // Wrist point: the target minus L3 along the gripper, in the arm plane.
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double w_r = r - L3 * cp;
  const double w_z = p_BE.z() - L3 * sp;
  const double d2 = w_r * w_r + w_z * w_z;
  const double d = std::sqrt(d2);

  auto describe_pitch = [&](std::string& s) {
    s += " at pitch ";
    AppendNumber(s, pitch * kDegPerRad, 1);
    s += "°: the wrist point is ";
    AppendNumber(s, d * 1e3, 1);
    s += " mm from the shoulder, ";
  };
  if (d > L1 + L2 + kTangentTolerance) {
    result.reason = "target is ";
    AppendNumber(result.reason, (d - (L1 + L2)) * 1e3, 1);
    result.reason += " mm beyond reach";
    describe_pitch(result.reason);
    result.reason += "at most ";
    AppendNumber(result.reason, (L1 + L2) * 1e3, 1);
    result.reason += " mm";
    return result;
  }
  const double d_min = std::abs(L1 - L2);
  if (d < d_min - kTangentTolerance || d < kTangentTolerance) {
    result.reason = "target is too close";
    describe_pitch(result.reason);
    result.reason += "at least ";
    AppendNumber(result.reason, d_min * 1e3, 1);
    result.reason += " mm";
    return result;
  }

  // Intersection of the circle of radius L1 about the shoulder with the circle of radius L2
  // about the wrist point: the elbow sits at a along the shoulder→wrist line and ±h across it.
  const double a = (L1 * L1 - L2 * L2 + d2) / (2 * d);
  const double h2 = L1 * L1 - a * a;
  const double h = h2 > 0 ? std::sqrt(h2) : 0.0;
  const bool tangent = h <= kTangentTolerance;
  const double psi = FastAtan2(w_z, w_r);   // direction of the shoulder→wrist line
  const double alpha = FastAtan2(h, a);     // upper arm's angle from that line
  const double beta = FastAtan2(h, d - a);  // forearm's angle from that line
  // s = +1: elbow counter-clockwise of the line (seen with u to the right, z up). That is
  // above the line when the wrist is in front of the shoulder (w_r > 0). A wrist point on
  // the base axis (to within rounding, e.g. of cos(π/2)) counts as in front, which keeps the
  // labels continuous from that side.
  const double s_up = w_r >= -kOnAxisTolerance ? 1.0 : -1.0;

  const ElbowBranch other = preferred == ElbowBranch::kUp ? ElbowBranch::kDown : ElbowBranch::kUp;
  const ElbowBranch branches[2] = {preferred, other};
  const int branch_count = tangent ? 1 : 2;

  // The yaw whose base angle is within the base's limits comes first; when both are (or
  // neither is), the normal yaw does.
  const ServoMap& base_servo = arm.servo(Joint::kBase);
  const LimitsRad base_limits(base_servo), shoulder_limits(arm.servo(Joint::kShoulder)),
      elbow_limits(arm.servo(Joint::kElbow)), wrist_limits(arm.servo(Joint::kWrist));
  const double yaws[2] = {WrapIntoLimits(yaw, base_limits), WrapIntoLimits(yaw + kPi, base_limits)};
  auto base_ok = [&](double b) {
    const double b_deg = b * kDegPerRad;
    return b_deg >= base_servo.min_angle_deg - kAngleToleranceDeg &&
           b_deg <= base_servo.max_angle_deg + kAngleToleranceDeg;
  };
  const int yaw_count = options.allow_reach_back ? 2 : 1;
  const bool back_first = yaw_count == 2 && !base_ok(yaws[0]) && base_ok(yaws[1]);

  result.candidates.reserve(yaw_count * branch_count);
  for (int k = 0; k < yaw_count; ++k) {
    const bool reach_back = (k == 0) == back_first;
    for (int b = 0; b < branch_count; ++b) {
      const double s = branches[b] == ElbowBranch::kUp ? s_up : -s_up;
      IkSolution& c = result.candidates.emplace_back();
      c.branch = branches[b];
      c.reach_back = reach_back;
      double shoulder = psi + s * alpha;
      double elbow = -s * (alpha + beta);
      double wrist = pitch - shoulder - elbow;
      if (reach_back) {
        // Mirror image in the arm plane: turn the base half a turn and reflect every
        // pitch joint about the vertical. "Above the line" is unchanged by the mirror.
        shoulder = kPi - shoulder;
        elbow = -elbow;
        wrist = -wrist;
      }
      c.angles.base = yaws[reach_back ? 1 : 0];
      c.angles.shoulder = WrapIntoLimits(shoulder, shoulder_limits);
      c.angles.elbow = WrapIntoLimits(elbow, elbow_limits);
      c.angles.wrist = WrapIntoLimits(wrist, wrist_limits);
      // Candidates after the chosen one are checked only on request.
      if (result.solution && !options.check_all_candidates) continue;
      PulseWidths pulses;
      const LimitCheck check = CheckLimits(arm, c.angles, pulses);
      if (check.joint >= 0) {
        c.violation = Describe(arm, check);
      } else {
        c.pulses = pulses;
        if (!result.solution) result.solution = c;
      }
    }
  }

  result.reachable = result.solution.has_value();
  if (!result.reachable) {
    result.reason = "no solution within the joint and pulse limits";
    for (const IkSolution& c : result.candidates) {
      result.reason += "; ";
      result.reason += Label(c.branch, c.reach_back);
      result.reason += ": ";
      result.reason += c.violation->message;
    }
  }
  return result;
}

}  // namespace tofarm::arm
