#pragma once
/// The cell's dynamics: MuJoCo's mj_step on the World's model, the arm's joints driven by
/// position actuators whose set-points are the simulated servos' output-shaft angles
/// (SimServoController, droop included), the gripper's two fingers by force-limited position
/// actuators, and the scene's dynamic objects falling, resting, pushed and held through
/// contacts. The cell runs lazily on the shared SimClock: Sync() brings the physical state up
/// to the clock's time, and the controller calls it before every command, so each set-point
/// is stepped with the servo motion that was in force at the time.
///
/// Kinematic fast path (ScenePhysics::kinematic_at_rest, default true; docs/scene.md):
/// - every servo arrived at least kSettleS ago and nothing dynamic moves or touches the arm:
///   the arm is set to its set-point (zero velocity) and no step is taken; with gravity
///   compensation and no contact load this is where the stepped arm comes to rest (pinned
///   to <= 0.1 mm by physical_cell_test);
/// - a scene without dynamic objects (the arm touches nothing): only the last kWindowS of a
///   motion is stepped, from the set-point and its velocity at the window's start; the servo
///   loop forgets its start in a few ms, so the result is that of stepping the whole motion.
///
/// Frames: W world. Lengths m, angles rad, times s, forces N.

#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/sim/servo_model.h"
#include "tofarm/sim/world.h"

namespace tofarm::sim {

/// One scene object's physical state.
struct ObjectState {
  std::string name;
  bool dynamic = false;
  common::RigidTransform X_WO = common::RigidTransform::Identity();
  common::Vector3 v_WO{0, 0, 0};  ///< linear velocity of the body's origin in W, m/s
  bool touches_left_finger = false;
  bool touches_right_finger = false;
  bool touches_arm = false;  ///< any arm geom (the fingers included)
};

class PhysicalCell {
 public:
  /// The arm must have settled this long after the last servo's arrival for the fast path.
  static constexpr double kSettleS = 0.3;
  /// Stepped length of a motion in a scene without dynamic objects (fast path on).
  static constexpr double kWindowS = 0.15;

  /// Takes over `world`'s MuJoCo state at the clock's time and registers itself with
  /// `servos` (SimServoController::SetCommandObserver). All three must outlive the cell.
  PhysicalCell(World& world, SimServoController& servos, SimClock& clock);
  PhysicalCell(const PhysicalCell&) = delete;
  PhysicalCell& operator=(const PhysicalCell&) = delete;

  /// Advances the physical state to the clock's time (to the nearest whole step).
  void Sync();
  /// Time of the physical state, s.
  double time_s() const { return time_s_; }
  /// Incremented whenever a body has moved by more than 1 µm (or 1 µrad) since the last
  /// increment; the camera re-renders only then.
  long state_version() const { return version_; }
  /// mj_step calls so far, and fast-path jumps so far.
  long steps() const { return steps_; }
  long jumps() const { return jumps_; }
  double timestep_s() const;

  /// Joint angles of the physical arm now (rad).
  arm::JointAngles JointAngles() const;
  /// Distance between the finger pads' inner faces, m.
  double GripperOpening() const;
  /// Every scene object, in scene order, with its contacts with the fingers (as of the
  /// current state: runs MuJoCo's collision detection).
  std::vector<ObjectState> Objects();

 private:
  struct Setpoint {
    double q[4];       // base, shoulder, elbow, wrist, rad
    double half_open;  // finger slide, m
  };
  Setpoint SetpointAt(double t_s) const;
  void Step();
  void StepTo(double t_s);
  void ApplyKinematic(double t_s, bool with_velocity);
  bool Quiescent() const;
  void Publish();

  World& world_;
  SimServoController& servos_;
  SimClock& clock_;
  bool fast_path_ = true;
  bool has_arm_ = false;
  int arm_qpos_[4] = {0, 0, 0, 0};
  int arm_dof_[4] = {0, 0, 0, 0};
  int arm_act_[4] = {0, 0, 0, 0};
  double arm_damping_[4] = {0, 0, 0, 0};
  int finger_qpos_[2] = {0, 0};
  int finger_dof_[2] = {0, 0};
  int finger_act_[2] = {0, 0};
  int finger_body_[2] = {-1, -1};
  int arm_root_body_ = -1;
  struct Dynamic {
    int object;  // index into the scene's objects
    int body, qpos, dof;
  };
  std::vector<Dynamic> dynamic_;
  double time_s_ = 0;
  long version_ = 0;
  long steps_ = 0, jumps_ = 0;
  std::vector<double> published_qpos_;
};

}  // namespace tofarm::sim
