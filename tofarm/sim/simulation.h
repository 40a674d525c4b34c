#pragma once
/// A whole simulated rig in one object: the scene, its MuJoCo world, the simulated clock,
/// the arm's servos behind control::ServoController and the SR4000 behind tof::Camera, plus
/// the ground truth the simulator knows and a real rig would not:
///
///   sim::Simulation s(sim::DefaultScene());
///   control::JointCommander arm(s.controller(), s.scene().arm.model);  // the one gate
///   arm::PulseWidths p = arm::NeutralPulses();
///   p[1] = 1400;
///   arm.MoveTo(p);  // checked, sent, waited for
///   tof::Frame f = s.camera().CaptureAveraged(50);
///   sim::SimTruth truth = s.Truth();

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/sim/physical_cell.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/servo_model.h"
#include "tofarm/sim/sim_camera.h"
#include "tofarm/sim/world.h"

namespace tofarm::sim {

/// One target's true position.
struct TargetPoint {
  arm::Target target = arm::Target::kShoulder;
  common::Vector3 p_C;
};

/// The true state of the rig at one simulated time.
struct SimTruth {
  double time_s = 0;
  common::RigidTransform X_WC = common::RigidTransform::Identity();
  common::RigidTransform X_WB = common::RigidTransform::Identity();
  bool has_arm = false;
  arm::JointAngles joints;   ///< rad, droop included
  double gripper_angle = 0;  ///< rad
  /// Each target disc's face centre in C: shoulder, elbow, wrist (and tool when mounted).
  std::vector<TargetPoint> targets_C;
  std::optional<common::Vector3> tcp_C;
  /// Distance between the finger pads, m (0 without an arm).
  double gripper_opening = 0;
  /// Every scene object in scene order (fixed ones where the scene put them): its pose in W
  /// and C and its contacts with the fingers (ObjectState::Held: touching both).
  struct Object {
    ObjectState state;
    common::RigidTransform X_CO = common::RigidTransform::Identity();
    /// True when the object touches both fingers (between them).
    bool held() const { return state.touches_left_finger && state.touches_right_finger; }
  };
  std::vector<Object> objects;

  common::RigidTransform X_CB() const { return X_WC.inverse() * X_WB; }
  /// The target's true position in C, nullopt if the arm has no such target.
  std::optional<common::Vector3> Target(arm::Target target) const;
};

class Simulation {
 public:
  /// Builds the world and starts the servos at the scene's initial pulse widths, the clock
  /// at 0 and the sensor's random numbers from scene.seed. Throws std::invalid_argument
  /// (bad settings) or std::runtime_error (MuJoCo failed to load the model).
  explicit Simulation(const Scene& scene);

  const Scene& scene() const { return world_->scene(); }
  World& world() { return *world_; }
  SimClock& clock() { return clock_; }
  SimServoController& controller() { return *controller_; }
  SimCamera& camera() { return *camera_; }

  /// The truth at the current simulated time: the physical cell's state (PhysicalCell::Sync).
  SimTruth Truth();
  PhysicalCell& cell() { return *cell_; }

 private:
  SimClock clock_;
  std::unique_ptr<World> world_;
  std::unique_ptr<SimServoController> controller_;
  std::unique_ptr<PhysicalCell> cell_;
  std::unique_ptr<SimCamera> camera_;
};

}  // namespace tofarm::sim
