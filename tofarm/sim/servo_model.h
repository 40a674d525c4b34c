#pragma once
/// Hobby position servos without feedback, as the AL5D's: the commanded pulse width is clamped
/// to the servo's [min_us, max_us] and mapped to a target angle by the TRUE map
///   angle_deg = offset_deg + gain_deg_per_us · (pulse_us − 1500),
/// limited to the joint's mechanical range; a target within ±deadband/2 of where the motor
/// stands does not move it; the output shaft follows the motor through a backlash (play) of
/// backlash_deg, so at rest it lags by backlash/2 on the side of the last motion; motion is
/// linear in time, lasting the longer of the commanded move time and |Δ| / speed; with a
/// compliance the joint droops under the gravity torque of the links it carries.
///
/// Everything runs on a simulated clock (SimClock) that the camera and the controller share.

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/control/servo_controller.h"
#include "tofarm/sim/scene.h"

namespace tofarm::sim {

/// Simulated time, s. Starts at 0 and only moves forward.
class SimClock {
 public:
  double now() const { return now_s_; }
  /// Moves the clock forward by `duration_s` (negative durations are ignored).
  void Advance(double duration_s) {
    if (duration_s > 0) now_s_ += duration_s;
  }
  /// Moves the clock to `time_s` if that is later than now.
  void AdvanceTo(double time_s) {
    if (time_s > now_s_) now_s_ = time_s;
  }

 private:
  double now_s_ = 0;
};

/// One servo and the joint it drives. Angles in degrees, times in seconds.
class ServoModel {
 public:
  /// Starts at rest at the angle of `initial_pulse_us`, with no backlash offset.
  ServoModel(const arm::ServoMap& map, const ServoDynamics& dynamics, double initial_pulse_us);

  /// The target angle (deg) for a pulse width: clamped to [min_us, max_us], mapped by the
  /// true map and limited to [min_angle_deg, max_angle_deg].
  double TargetAngleDeg(double pulse_us) const;
  /// Commands `pulse_us` at time `t_s`, to be reached no sooner than `move_time_s` later.
  /// A motion in progress is replaced, starting from where the motor is at t_s. Ignored
  /// when the target is within the deadband of the motor's position at t_s.
  void Command(double pulse_us, double move_time_s, double t_s);
  /// Ends the motion at t_s where the motor is then (the SSC-32's STOP).
  void Stop(double t_s);
  /// The motor's angle (before backlash and compliance) at time t_s ≥ the last command's.
  double MotorAngleDeg(double t_s) const;
  /// The output shaft's angle at t_s (motor through the backlash), before compliance.
  double OutputAngleDeg(double t_s) const;
  /// When the current motion ends, s (the time of the last command if it did not move).
  double arrival_s() const { return end_s_; }
  bool MovingAt(double t_s) const { return t_s < end_s_; }
  /// The pulse width last commanded (after clamping), µs.
  double commanded_pulse_us() const { return pulse_us_; }
  const arm::ServoMap& map() const { return map_; }
  const ServoDynamics& dynamics() const { return dynamics_; }

 private:
  arm::ServoMap map_;
  ServoDynamics dynamics_;
  double pulse_us_;
  // Motion: the motor moves linearly from start_deg_ at start_s_ to end_deg_ at end_s_.
  double start_deg_, end_deg_;
  double start_s_ = 0, end_s_ = 0;
  // Output angle at start_s_; during a monotone motion the output is this value clamped
  // into [motor − b/2, motor + b/2] (the play operator).
  double start_output_deg_;
};

/// Droop (rad) of the shoulder, elbow and wrist under gravity for joint compliances
/// (deg/(N·m); nullopt = stiff), with the arm at `q` and B's z axis vertical. Uses nominal
/// AL5D link masses (docs/scene.md); the result lowers each joint's elevation.
std::array<double, 3> GravityDroop(const arm::ArmGeometry& geometry, const arm::JointAngles& q,
                                   const std::array<std::optional<double>, 3>& compliance);

/// The arm's five servos behind the control::ServoController interface, on a simulated clock.
/// Channels map to joints through the scene's arm model; channels 0–31 that drive no joint
/// are accepted and ignored, as an SSC-32 with nothing plugged in would.
class SimServoController final : public control::ServoController {
 public:
  /// Servos at the scene's initial pulse widths. `clock` must outlive the controller.
  SimServoController(const SceneArm& arm, SimClock& clock);

  /// Throws std::invalid_argument for a channel outside 0–31, a non-finite pulse or a
  /// negative move time.
  void Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) override;
  /// Each servo on one of `channels` stops where it is now.
  void Stop(const std::vector<int>& channels) override;
  /// Advances the simulated clock until every servo has arrived, or by `timeout_s`.
  bool WaitUntilDone(double timeout_s) override;
  void Sleep(double duration_s) override { clock_.Advance(duration_s); }
  double Now() const override { return clock_.now(); }

  /// The true joint angles (rad) at the current simulated time, droop included.
  arm::JointAngles JointAnglesNow() const;
  /// The gripper servo's output angle, rad.
  double GripperAngleNow() const;
  /// The same at time t_s (rad), for t_s at or after the last command (the set-points of
  /// the physical cell's steps).
  arm::JointAngles JointAnglesAt(double t_s) const;
  double GripperAngleAt(double t_s) const;
  /// When the last servo's current motion ends, s.
  double ArrivalS() const;
  /// Called at the start of every Move and Stop, before any servo changes (the physical
  /// cell steps up to the command's time). Empty: none.
  void SetCommandObserver(std::function<void()> observer) { observer_ = std::move(observer); }
  /// True when any servo is moving now.
  bool Moving() const;
  const ServoModel& servo(arm::Joint j) const { return servos_[static_cast<int>(j)]; }

 private:
  arm::ArmGeometry geometry_;
  std::array<int, arm::kJointCount> channels_;
  std::vector<ServoModel> servos_;  // indexed by Joint
  std::array<std::optional<double>, 3> compliance_;
  SimClock& clock_;
  std::function<void()> observer_;
};

}  // namespace tofarm::sim
