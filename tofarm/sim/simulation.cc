#include "tofarm/sim/simulation.h"

namespace tofarm::sim {

std::optional<common::Vector3> SimTruth::Target(arm::Target target) const {
  for (const TargetPoint& t : targets_C) {
    if (t.target == target) return t.p_C;
  }
  return std::nullopt;
}

Simulation::Simulation(const Scene& scene)
    : world_(std::make_unique<World>(scene)),
      controller_(std::make_unique<SimServoController>(scene.arm, clock_)),
      camera_(
          std::make_unique<SimCamera>(*world_, *controller_, clock_, scene.camera, scene.seed)) {}

SimTruth Simulation::Truth() {
  SimTruth t;
  t.time_s = clock_.now();
  t.X_WC = camera_->X_WC();
  t.X_WB = world_->X_WB();
  t.has_arm = world_->has_arm();
  if (!t.has_arm) return t;
  t.joints = controller_->JointAnglesNow();
  t.gripper_angle = controller_->GripperAngleNow();
  world_->SetJoints(t.joints, t.gripper_angle);
  const common::RigidTransform X_CW = t.X_WC.inverse();
  for (const TargetTruth& target : world_->Targets()) {
    t.targets_C.push_back({target.target, X_CW * target.p_W});
  }
  if (const auto tcp = world_->Tcp_W()) t.tcp_C = X_CW * *tcp;
  return t;
}

}  // namespace tofarm::sim
