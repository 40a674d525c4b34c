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
      cell_(std::make_unique<PhysicalCell>(*world_, *controller_, clock_)),
      camera_(std::make_unique<SimCamera>(*cell_, *world_, *controller_, clock_, scene.camera,
                                          scene.seed)) {}

SimTruth Simulation::Truth() {
  SimTruth t;
  t.time_s = clock_.now();
  t.X_WC = camera_->X_WC();
  t.X_WB = world_->X_WB();
  t.has_arm = world_->has_arm();
  cell_->Sync();
  const common::RigidTransform X_CW = t.X_WC.inverse();
  for (const ObjectState& o : cell_->Objects()) t.objects.push_back({o, X_CW * o.X_WO});
  if (!t.has_arm) return t;
  t.joints = cell_->JointAngles();
  t.gripper_angle = controller_->GripperAngleNow();
  t.gripper_opening = cell_->GripperOpening();
  for (const TargetTruth& target : world_->Targets()) {
    t.targets_C.push_back({target.target, X_CW * target.p_W});
  }
  if (const auto tcp = world_->Tcp_W()) t.tcp_C = X_CW * *tcp;
  return t;
}

}  // namespace tofarm::sim
