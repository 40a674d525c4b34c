#include "tofarm/arm/pulse_check.h"

#include <cstdio>

namespace tofarm::arm {
namespace {

// Shortest readable form of a number (up to 10 significant digits).
std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

std::optional<std::string> PulseWidthsViolation(const ArmModel& arm, const PulseWidths& pulses,
                                                int joint_count) {
  const JointAngles q = AnglesFromPulses(arm, pulses);
  const double angles[kKinematicJointCount] = {q.base, q.shoulder, q.elbow, q.wrist};
  for (int i = 0; i < joint_count && i < kJointCount; ++i) {
    const auto j = static_cast<Joint>(i);
    const ServoMap& s = arm.servo(j);
    const std::string name(JointName(j));
    const std::string item = "'" + name + "=" + Num(pulses[i]) + "': ";
    if (pulses[i] < s.min_us || pulses[i] > s.max_us) {
      return item + "outside the " + name + " servo's range [" + Num(s.min_us) + ", " +
             Num(s.max_us) + "] µs";
    }
    if (i >= kKinematicJointCount) continue;  // the gripper has no kinematic angle to check
    const PulseResult check = PulseFromAngle(arm, j, angles[i]);
    if (check.violation) return item + check.violation->message();
  }
  return std::nullopt;
}

}  // namespace tofarm::arm
