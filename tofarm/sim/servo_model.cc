#include "tofarm/sim/servo_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofarm/common/units.h"
#include "tofarm/sim/arm_masses.h"

namespace tofarm::sim {
namespace {

constexpr double kGravity = 9.81;  // m/s²
constexpr int kMaxChannel = 31;

}  // namespace

ServoModel::ServoModel(const arm::ServoMap& map, const ServoDynamics& dynamics,
                       double initial_pulse_us)
    : map_(map), dynamics_(dynamics) {
  pulse_us_ = std::clamp(initial_pulse_us, map_.min_us, map_.max_us);
  start_deg_ = end_deg_ = TargetAngleDeg(initial_pulse_us);
  start_output_deg_ = start_deg_;
}

double ServoModel::TargetAngleDeg(double pulse_us) const {
  const double clamped = std::clamp(pulse_us, map_.min_us, map_.max_us);
  return std::clamp(map_.AngleDeg(clamped), map_.min_angle_deg, map_.max_angle_deg);
}

double ServoModel::MotorAngleDeg(double t_s) const {
  if (t_s >= end_s_ || end_s_ <= start_s_) return end_deg_;
  if (t_s <= start_s_) return start_deg_;
  const double f = (t_s - start_s_) / (end_s_ - start_s_);
  return start_deg_ + f * (end_deg_ - start_deg_);
}

double ServoModel::OutputAngleDeg(double t_s) const {
  const double m = MotorAngleDeg(t_s);
  const double half = dynamics_.backlash_deg / 2;
  return std::clamp(start_output_deg_, m - half, m + half);
}

void ServoModel::Command(double pulse_us, double move_time_s, double t_s) {
  const double motor = MotorAngleDeg(t_s);
  const double output = OutputAngleDeg(t_s);
  pulse_us_ = std::clamp(pulse_us, map_.min_us, map_.max_us);
  const double target = TargetAngleDeg(pulse_us);
  const double half_deadband_deg = std::abs(map_.gain_deg_per_us) * dynamics_.deadband_us / 2;
  start_s_ = t_s;
  start_deg_ = motor;
  start_output_deg_ = output;
  if (std::abs(target - motor) <= half_deadband_deg) {
    // Inside the deadband: the servo stops (or stays) where it is.
    end_deg_ = motor;
    end_s_ = t_s;
    return;
  }
  end_deg_ = target;
  end_s_ = t_s + std::max(move_time_s, std::abs(target - motor) / dynamics_.speed_deg_per_s);
}

void ServoModel::Stop(double t_s) {
  const double motor = MotorAngleDeg(t_s);
  start_output_deg_ = OutputAngleDeg(t_s);
  start_s_ = end_s_ = t_s;
  start_deg_ = end_deg_ = motor;
}

std::array<double, 3> GravityDroop(const arm::ArmGeometry& g, const arm::JointAngles& q,
                                   const std::array<std::optional<double>, 3>& compliance) {
  // Horizontal distance (along the arm plane's forward direction) of each mass from B's z
  // axis, and of each pitch joint.
  const double a1 = q.shoulder, a2 = q.shoulder + q.elbow, a3 = q.pitch();
  const double x_elbow = g.shoulder_elbow * std::cos(a1);
  const double x_wrist = x_elbow + g.elbow_wrist * std::cos(a2);
  struct Mass {
    double m, x;
    int first_joint;  // 0 shoulder, 1 elbow, 2 wrist: the innermost joint the mass is beyond
  };
  const Mass masses[] = {
      {kUpperArmMass, x_elbow / 2, 0},
      {kElbowServoMass, x_elbow, 0},
      {kForearmMass, x_elbow + g.elbow_wrist * std::cos(a2) / 2, 1},
      {kWristServoMass, x_wrist, 1},
      {kGripperMass, x_wrist + g.wrist_tool * std::cos(a3) / 2, 2},
  };
  const double joint_x[3] = {0, x_elbow, x_wrist};
  std::array<double, 3> droop{0, 0, 0};
  for (int j = 0; j < 3; ++j) {
    if (!compliance[static_cast<std::size_t>(j)]) continue;
    double torque = 0;  // N·m, positive when gravity lowers the joint's elevation
    for (const Mass& m : masses) {
      if (m.first_joint >= j) torque += m.m * kGravity * (m.x - joint_x[j]);
    }
    droop[static_cast<std::size_t>(j)] =
        common::DegToRad(*compliance[static_cast<std::size_t>(j)] * torque);
  }
  return droop;
}

SimServoController::SimServoController(const SceneArm& arm, SimClock& clock)
    : geometry_(arm.model.geometry), clock_(clock) {
  for (const arm::Joint j : arm::kAllJoints) {
    const int i = static_cast<int>(j);
    channels_[i] = arm.model.servos[i].channel;
    servos_.emplace_back(arm.model.servos[i], arm.dynamics[i], arm.initial_pulses_us[i]);
  }
  for (int k = 0; k < 3; ++k) {
    compliance_[static_cast<std::size_t>(k)] = arm.dynamics[k + 1].compliance_deg_per_n_m;
  }
}

void SimServoController::Move(const std::vector<control::ChannelPulse>& pulses,
                              double move_time_s) {
  if (!(move_time_s >= 0) || !std::isfinite(move_time_s)) {
    throw std::invalid_argument("servo move: move time " + std::to_string(move_time_s) +
                                " s must be a finite number >= 0");
  }
  for (const auto& p : pulses) {
    if (p.channel < 0 || p.channel > kMaxChannel) {
      throw std::invalid_argument("servo move: channel " + std::to_string(p.channel) +
                                  " is outside 0–31");
    }
    if (!std::isfinite(p.pulse_us)) {
      throw std::invalid_argument("servo move: channel " + std::to_string(p.channel) +
                                  ": the pulse width must be a finite number of µs");
    }
  }
  if (observer_) observer_();
  const double now = clock_.now();
  for (const auto& p : pulses) {
    for (int i = 0; i < arm::kJointCount; ++i) {
      if (channels_[i] == p.channel)
        servos_[static_cast<std::size_t>(i)].Command(p.pulse_us, move_time_s, now);
    }
  }
}

void SimServoController::Stop(const std::vector<int>& channels) {
  if (observer_) observer_();
  const double now = clock_.now();
  for (const int c : channels) {
    for (int i = 0; i < arm::kJointCount; ++i) {
      if (channels_[i] == c) servos_[static_cast<std::size_t>(i)].Stop(now);
    }
  }
}

bool SimServoController::WaitUntilDone(double timeout_s) {
  double arrival = clock_.now();
  for (const ServoModel& s : servos_) arrival = std::max(arrival, s.arrival_s());
  if (arrival - clock_.now() <= timeout_s) {
    clock_.AdvanceTo(arrival);
    return true;
  }
  clock_.Advance(timeout_s);
  return false;
}

bool SimServoController::Moving() const {
  return std::any_of(servos_.begin(), servos_.end(),
                     [this](const ServoModel& s) { return s.MovingAt(clock_.now()); });
}

double SimServoController::ArrivalS() const {
  double arrival = 0;
  for (const ServoModel& s : servos_) arrival = std::max(arrival, s.arrival_s());
  return arrival;
}

arm::JointAngles SimServoController::JointAnglesNow() const { return JointAnglesAt(clock_.now()); }

double SimServoController::GripperAngleNow() const { return GripperAngleAt(clock_.now()); }

arm::JointAngles SimServoController::JointAnglesAt(double t) const {
  auto angle = [&](arm::Joint j) {
    return common::DegToRad(servos_[static_cast<std::size_t>(j)].OutputAngleDeg(t));
  };
  arm::JointAngles q;
  q.base = angle(arm::Joint::kBase);
  q.shoulder = angle(arm::Joint::kShoulder);
  q.elbow = angle(arm::Joint::kElbow);
  q.wrist = angle(arm::Joint::kWrist);
  const std::array<double, 3> droop = GravityDroop(geometry_, q, compliance_);
  q.shoulder -= droop[0];
  q.elbow -= droop[1];
  q.wrist -= droop[2];
  return q;
}

double SimServoController::GripperAngleAt(double t_s) const {
  return common::DegToRad(
      servos_[static_cast<std::size_t>(arm::Joint::kGripper)].OutputAngleDeg(t_s));
}

}  // namespace tofarm::sim
