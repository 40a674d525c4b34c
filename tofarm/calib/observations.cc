#include "tofarm/calib/observations.h"

namespace tofarm::calib {

std::string_view TargetName(TargetId target) {
  switch (target) {
    case TargetId::kShoulder:
      return "shoulder";
    case TargetId::kElbow:
      return "elbow";
    case TargetId::kWrist:
      return "wrist";
    case TargetId::kTool:
      return "tool";
  }
  return "?";
}

TargetPositions TargetsOf(const arm::ArmPoints& points) {
  return {points.shoulder_target, points.elbow_target, points.wrist_target, points.tool_target};
}

}  // namespace tofarm::calib
