#include "tofarm/control/joint_commander.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace tofarm::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDegPerRad = 180.0 / common::kPi;
// Values this close outside a limit pass as they are (the IK's tolerances), so that a pulse
// computed from a limit angle is not refused on its last bit.
constexpr double kPulseToleranceUs = 1e-6;
constexpr double kAngleToleranceDeg = 1e-9;

std::string Number(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Short(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string Refusal::message() const {
  const std::string prefix =
      approach ? "the approach from " + Short(approach_us) + " µs below the pose: " : "";
  return prefix + Describe();
}

std::string Refusal::Describe() const {
  const std::string joint_name(arm::JointName(joint));
  switch (kind) {
    case Kind::kNotFinite:
      return joint_name + " pulse width is not a finite number";
    case Kind::kPulse:
      return joint_name + " pulse " + Number(value, 1) + " µs is outside the servo's limits [" +
             Short(limit_lo) + ", " + Short(limit_hi) + "] µs";
    case Kind::kAngle:
      return joint_name + " angle " + Number(value, 1) + "° is outside the joint's limits [" +
             Short(limit_lo) + ", " + Short(limit_hi) + "]°";
    case Kind::kBelowTable:
      return point + " would be at z_B = " + Number(value, 1) +
             " mm, below the table plane at z_B = " + Short(limit_lo) + " mm";
    case Kind::kBehindBase:
      return point + " would be at x_B = " + Number(value, 1) + " mm, more than " +
             Short(-limit_lo) + " mm behind the base axis";
  }
  return "refused";
}

void CommanderConfig::Validate() const {
  if (!(approach_us >= 0 && approach_us <= 500)) {
    throw std::invalid_argument("CommanderConfig.approach_us must be in [0, 500] µs");
  }
  if (!(move_time_s >= 0 && move_time_s <= 65.535)) {
    throw std::invalid_argument("CommanderConfig.move_time_s must be in [0, 65.535] s");
  }
  if (!(move_timeout_s > 0 && std::isfinite(move_timeout_s))) {
    throw std::invalid_argument("CommanderConfig.move_timeout_s must be a finite number > 0");
  }
  if (!(speed_us_per_s >= 0 && std::isfinite(speed_us_per_s))) {
    throw std::invalid_argument("CommanderConfig.speed_us_per_s must be a finite number >= 0");
  }
  if (!(servo_speed_deg_per_s > 0 && std::isfinite(servo_speed_deg_per_s))) {
    throw std::invalid_argument("CommanderConfig.servo_speed_deg_per_s must be a finite number > 0");
  }
}

double MoveDuration(const arm::ArmModel& arm, const std::optional<arm::PulseWidths>& from,
                    const arm::PulseWidths& to, double move_time_s, double servo_speed_deg_per_s) {
  if (!from) return move_time_s;
  double largest_deg = 0;
  for (int j = 0; j < arm::kJointCount; ++j) {
    largest_deg = std::max(largest_deg, std::abs(arm.servos[j].gain_deg_per_us * (to[j] - (*from)[j])));
  }
  return std::max(move_time_s, largest_deg / servo_speed_deg_per_s);
}

JointCommander::JointCommander(ServoController& controller, const arm::ArmModel& arm,
                               CommanderConfig config)
    : controller_(controller), arm_(arm), config_(config) {
  config_.Validate();
}

std::optional<Refusal> JointCommander::Check(const arm::PulseWidths& pulses) const {
  return CheckPose(arm_, pulses);
}

std::optional<Refusal> CheckPose(const arm::ArmModel& arm_, const arm::PulseWidths& pulses) {
  for (const arm::Joint j : arm::kAllJoints) {
    const arm::ServoMap& s = arm_.servo(j);
    const double us = pulses[static_cast<int>(j)];
    // The refusal when `value` is outside [lo, hi] widened by `tolerance`.
    auto outside = [j](Refusal::Kind kind, double value, double lo, double hi,
                       double tolerance) -> std::optional<Refusal> {
      if (value >= lo - tolerance && value <= hi + tolerance) return std::nullopt;
      Refusal r;
      r.kind = kind;
      r.joint = j;
      r.value = value;
      r.limit_lo = lo;
      r.limit_hi = hi;
      return r;
    };
    if (!std::isfinite(us)) return outside(Refusal::Kind::kNotFinite, us, 0, 0, 0);
    if (auto r = outside(Refusal::Kind::kPulse, us, s.min_us, s.max_us, kPulseToleranceUs)) return r;
    if (auto r = outside(Refusal::Kind::kAngle, s.AngleDeg(us), s.min_angle_deg, s.max_angle_deg,
                         kAngleToleranceDeg)) {
      return r;
    }
  }
  const arm::Workspace& w = arm_.workspace;
  if (!w.table_below_base && !w.behind_base) return std::nullopt;
  const arm::ArmPoints p_B = arm::ForwardKinematics(arm_.geometry, arm::AnglesFromPulses(arm_, pulses));
  struct Point {
    const char* name;
    const common::Vector3& p;
  };
  for (const Point& pt : {Point{"tool centre point", p_B.tcp}, Point{"wrist", p_B.wrist}}) {
    Refusal r;
    r.point = pt.name;
    if (w.table_below_base && !(pt.p.z() >= -*w.table_below_base)) {
      r.kind = Refusal::Kind::kBelowTable;
      r.value = pt.p.z() * 1e3;
      r.limit_lo = -*w.table_below_base * 1e3;
      r.limit_hi = kInf;
      return r;
    }
    if (w.behind_base && !(pt.p.x() >= -*w.behind_base)) {
      r.kind = Refusal::Kind::kBehindBase;
      r.value = pt.p.x() * 1e3;
      r.limit_lo = -*w.behind_base * 1e3;
      r.limit_hi = kInf;
      return r;
    }
  }
  return std::nullopt;
}

arm::PulseWidths ApproachPose(const arm::PulseWidths& pulses, double approach_us) {
  arm::PulseWidths below = pulses;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) below[j] -= approach_us;
  return below;
}

std::optional<Refusal> CheckApproach(const arm::ArmModel& arm, const arm::PulseWidths& pulses,
                                     double approach_us) {
  if (approach_us > 0) {
    if (auto r = CheckPose(arm, ApproachPose(pulses, approach_us))) {
      r->approach = true;
      r->approach_us = approach_us;
      return r;
    }
  }
  return CheckPose(arm, pulses);
}

arm::PulseWidths JointCommander::ApproachPose(const arm::PulseWidths& pulses) const {
  return control::ApproachPose(pulses, config_.approach_us);
}

std::optional<Refusal> JointCommander::CheckApproach(const arm::PulseWidths& pulses) const {
  return control::CheckApproach(arm_, pulses, config_.approach_us);
}

std::optional<arm::PulseWidths> JointCommander::SidePose(const arm::PulseWidths& pulses) const {
  if (!config_.calibrated_side || !(config_.approach_us > 0)) return std::nullopt;
  arm::PulseWidths via = pulses;
  bool needed = false;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    const bool from_above = !last_sent_ || pulses[j] < (*last_sent_)[j] ||
                            (pulses[j] == (*last_sent_)[j] && last_direction_[j] <= 0);
    if (!from_above) continue;
    via[j] -= config_.approach_us;
    needed = true;
  }
  if (!needed) return std::nullopt;
  return via;
}

void JointCommander::MoveTo(const arm::PulseWidths& pulses, std::optional<double> move_time_s) {
  const std::optional<arm::PulseWidths> via = SidePose(pulses);
  if (via) {
    if (auto refusal = Check(*via)) {
      refusal->approach = true;
      refusal->approach_us = config_.approach_us;
      throw RefusedMove(*refusal);
    }
  }
  if (const auto refusal = Check(pulses)) throw RefusedMove(*refusal);
  if (via) Send(*via, move_time_s);
  Send(pulses, move_time_s);
}

void JointCommander::Send(const arm::PulseWidths& pulses, std::optional<double> move_time_s) {
  if (const auto refusal = Check(pulses)) throw RefusedMove(*refusal);
  double t = move_time_s.value_or(config_.move_time_s);
  if (!move_time_s && config_.speed_us_per_s > 0) {
    double travel_us = 0;
    for (int j = 0; j < arm::kJointCount; ++j) {
      const arm::ServoMap& s = arm_.servos[j];
      travel_us = std::max(travel_us, last_sent_ ? std::abs(pulses[j] - (*last_sent_)[j]) : s.max_us - s.min_us);
    }
    // Whole ms, as the SSC-32 counts T.
    t = std::min(65.535, std::max(t, std::ceil(1e3 * travel_us / config_.speed_us_per_s) / 1e3));
  }
  if (!(t >= 0 && t <= 65.535)) {
    throw std::invalid_argument("move: the move time " + Short(t) + " s is outside [0, 65.535] s");
  }
  std::vector<ChannelPulse> channels;
  channels.reserve(arm::kJointCount);
  for (int j = 0; j < arm::kJointCount; ++j) channels.push_back({arm_.servos[j].channel, pulses[j]});
  try {
    controller_.Move(channels, t);
    modelled_move_s_ += MoveDuration(arm_, last_sent_, pulses, t, config_.servo_speed_deg_per_s);
    for (int j = 0; j < arm::kKinematicJointCount; ++j) {
      const double step = last_sent_ ? pulses[j] - (*last_sent_)[j] : 0.0;
      if (step > 0) last_direction_[j] = 1;
      if (step < 0) last_direction_[j] = -1;
    }
    last_sent_ = pulses;
    ++moves_;
    if (!controller_.WaitUntilDone(config_.move_timeout_s)) {
      throw std::runtime_error("move: the arm did not finish its move within " +
                               Short(config_.move_timeout_s) + " s");
    }
  } catch (...) {
    // Whatever failed, do not leave the arm moving.
    try {
      Stop();
    } catch (...) {
    }
    throw;
  }
}

void JointCommander::Approach(const arm::PulseWidths& pulses, std::optional<double> move_time_s) {
  if (const auto refusal = CheckApproach(pulses)) throw RefusedMove(*refusal);
  if (config_.approach_us > 0) Send(ApproachPose(pulses), move_time_s);
  Send(pulses, move_time_s);
}

void JointCommander::Stop() {
  std::vector<int> channels;
  for (const arm::ServoMap& s : arm_.servos) channels.push_back(s.channel);
  controller_.Stop(channels);
}

}  // namespace tofarm::control
