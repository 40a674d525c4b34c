#include "tofarm/calib/observations.h"

namespace tofarm::calib {

TargetPositions TargetsOf(const arm::ArmPoints& points) {
  return {points.shoulder_target, points.elbow_target, points.wrist_target, points.tool_target};
}

}  // namespace tofarm::calib
