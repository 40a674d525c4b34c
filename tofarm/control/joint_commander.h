#pragma once
/// The joint commander: the one gate between joint targets and a servo controller. Every
/// command that moves the arm (calibration, evaluation, goto, move, home) goes through it;
/// nothing else calls ServoController::Move.
///
/// Before anything is sent it checks every joint of the pose: the pulse width against the
/// servo's [min_us, max_us] (inside the SSC-32's 500–2500 µs), the joint angle the arm model's
/// map gives against [min_angle_deg, max_angle_deg], and the tool centre point and the wrist
/// against the arm's workspace (above the table plane, not behind the base). A pose that
/// fails is refused with the joint (or point), the value and the limit; it is never clamped.
/// An approach (the calibration's rule: come to every pose from `approach_us` below on each
/// positioning joint, so backlash always leaves the same side) checks both poses before the
/// first move is sent. By default every move keeps to that side (CommanderConfig::
/// calibrated_side): a joint that would arrive from above goes `approach_us` below its target
/// first and returns up to it, so a pose the calibration measured is reached the way it was
/// measured.
///
/// Every move's duration on real hardware is modelled (MoveDuration): the commanded time (the
/// SSC-32's T, fixed or from the largest joint travel at CommanderConfig::speed_us_per_s) or,
/// when longer, the largest joint rotation at the servos' top speed.
///
/// Pulse widths are µs, indexed by arm::Joint; times are seconds of the controller's clock.

#include <array>
#include <optional>
#include <stdexcept>
#include <string>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/control/servo_controller.h"

namespace tofarm::control {

/// Why a pose may not be sent.
struct Refusal {
  enum class Kind { kNotFinite, kPulse, kAngle, kBelowTable, kBehindBase };
  Kind kind = Kind::kPulse;
  /// The joint whose pulse or angle is out (kNotFinite, kPulse, kAngle).
  arm::Joint joint = arm::Joint::kBase;
  /// The point out of the workspace: "tool centre point" or "wrist" (kBelowTable, kBehindBase).
  std::string point;
  double value = 0;  ///< the pulse (µs), angle (deg) or coordinate in B (mm)
  double limit_lo = 0, limit_hi = 0;  ///< the range it left, same unit (one-sided: ±inf)
  /// True when the pose refused is the approach pose (approach_us below the one asked for).
  bool approach = false;
  double approach_us = 0;
  /// e.g. "the approach from 40 µs below the pose: shoulder pulse 1070.0 µs is outside the
  /// servo's limits [1100, 2500] µs".
  std::string message() const;

 private:
  std::string Describe() const;
};

/// Thrown by JointCommander::MoveTo and Approach for a refused pose; nothing was sent.
class RefusedMove : public std::invalid_argument {
 public:
  explicit RefusedMove(const Refusal& refusal)
      : std::invalid_argument("refused: " + refusal.message()), refusal_(refusal) {}
  const Refusal& refusal() const { return refusal_; }

 private:
  Refusal refusal_;
};

/// The checks of JointCommander::Check for `arm` (no controller needed): nullopt when
/// `pulses` may be sent. Plans use it to refuse before the first move.
std::optional<Refusal> CheckPose(const arm::ArmModel& arm, const arm::PulseWidths& pulses);
/// The pose an approach to `pulses` passes through first: every positioning joint
/// `approach_us` below, the gripper as asked.
arm::PulseWidths ApproachPose(const arm::PulseWidths& pulses, double approach_us);
/// CheckPose of the approach pose (when approach_us > 0), then of `pulses`.
std::optional<Refusal> CheckApproach(const arm::ArmModel& arm, const arm::PulseWidths& pulses,
                                     double approach_us);

/// The modelled real duration of a group move from `from` (nullopt: not known, then the
/// commanded time alone) to `to` commanded with time `move_time_s`: the longer of it and the
/// largest joint rotation by `arm`'s maps at `servo_speed_deg_per_s` (the SSC-32's T is a
/// minimum; a servo cannot go faster than its top speed). s.
double MoveDuration(const arm::ArmModel& arm, const std::optional<arm::PulseWidths>& from,
                    const arm::PulseWidths& to, double move_time_s, double servo_speed_deg_per_s);

struct CommanderConfig {
  /// The approach rule: every positioning joint comes to its target from this far below
  /// (µs; 0 goes straight). The calibration measures the maps this way, so moves made the
  /// same way see the same backlash offset.
  double approach_us = 40;
  /// MoveTo keeps every positioning joint on the calibrated side: a joint whose target is
  /// below where it was sent last (or whose last motion was downward, or whose position is
  /// not known yet: the first move) is sent `approach_us` below its target first, then up to
  /// it; joints that arrive from below go straight. false: MoveTo goes straight (a user's
  /// straight moves; the backlash then shows).
  bool calibrated_side = true;
  /// Default duration of a move (the SSC-32's T), s; with speed_us_per_s > 0 the shortest.
  double move_time_s = 1.0;
  /// When > 0, a move without an explicit time lasts max(move_time_s, largest joint travel /
  /// speed_us_per_s): the travel from the last pose sent, or the servo's whole pulse range
  /// for a joint whose position is not known (the first move). µs/s; 0: always move_time_s.
  double speed_us_per_s = 0;
  /// The servos' top speed for the real-hardware duration model, deg/s (the AL5D's Hitec
  /// servos: 272–316 °/s unloaded, docs/calibration.md; the simulator's default 250).
  double servo_speed_deg_per_s = 250;
  /// Longest wait for a move to finish, s.
  double move_timeout_s = 10.0;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

class JointCommander {
 public:
  /// `controller` and `arm` must outlive the commander. `arm` gives the channels, the limits,
  /// the maps for the angle checks and the workspace (the nominal arm, or a calibration's).
  JointCommander(ServoController& controller, const arm::ArmModel& arm, CommanderConfig config = {});

  /// Why `pulses` may not be sent, or nullopt when every check passes.
  std::optional<Refusal> Check(const arm::PulseWidths& pulses) const;
  /// The pose an approach to `pulses` passes through first: the positioning joints
  /// approach_us below, the gripper where it is asked to be.
  arm::PulseWidths ApproachPose(const arm::PulseWidths& pulses) const;
  /// Check() of the approach pose, then of `pulses`.
  std::optional<Refusal> CheckApproach(const arm::PulseWidths& pulses) const;

  /// Moves all five joints to `pulses` and waits until the move has finished: with
  /// calibrated_side (and approach_us > 0) through SidePose(pulses) first when a joint needs
  /// it (both poses checked before the first is sent), else one timed group move after
  /// Check(). Throws RefusedMove (nothing sent) when refused, std::runtime_error when a move
  /// does not finish within move_timeout_s or the link fails (the arm is then stopped).
  void MoveTo(const arm::PulseWidths& pulses, std::optional<double> move_time_s = std::nullopt);
  /// One timed group move straight to `pulses` after Check(), whatever the side (pick's
  /// descent and lift, where an overshoot would dip the gripper towards the object). Throws
  /// as MoveTo.
  void MoveStraight(const arm::PulseWidths& pulses, std::optional<double> move_time_s = std::nullopt) {
    Send(pulses, move_time_s);
  }
  /// The pose MoveTo passes through to keep every joint on the calibrated side: the joints
  /// that would arrive from above (or whose side is not known) approach_us below their
  /// target, the others (and the gripper) at it; nullopt when no joint needs it, or with
  /// calibrated_side false or approach_us 0.
  std::optional<arm::PulseWidths> SidePose(const arm::PulseWidths& pulses) const;
  /// MoveTo(ApproachPose(pulses)) then MoveTo(pulses), after CheckApproach(); with approach_us
  /// 0 a single MoveTo.
  void Approach(const arm::PulseWidths& pulses, std::optional<double> move_time_s = std::nullopt);
  /// Waits `duration_s` for the arm to settle.
  void Settle(double duration_s) { controller_.Sleep(duration_s); }
  /// Stops every joint where it is (the SSC-32's STOP).
  void Stop();
  double Now() const { return controller_.Now(); }

  /// Moves sent so far.
  int moves() const { return moves_; }
  /// Their modelled real durations (MoveDuration), summed, s.
  double modelled_move_s() const { return modelled_move_s_; }
  /// The last pose sent, nullopt before the first.
  const std::optional<arm::PulseWidths>& last_sent() const { return last_sent_; }
  const arm::ArmModel& arm() const { return arm_; }
  const CommanderConfig& config() const { return config_; }

 private:
  ServoController& controller_;
  const arm::ArmModel& arm_;
  CommanderConfig config_;
  // One timed group move, after Check().
  void Send(const arm::PulseWidths& pulses, std::optional<double> move_time_s);

  int moves_ = 0;
  double modelled_move_s_ = 0;
  std::optional<arm::PulseWidths> last_sent_;
  /// Per positioning joint: +1 its last motion was upward, −1 downward, 0 not known.
  std::array<int, arm::kKinematicJointCount> last_direction_{};
};

}  // namespace tofarm::control
