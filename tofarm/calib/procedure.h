#pragma once
/// The calibration procedure: drives the arm through control::ServoController and captures
/// through tof::Camera (interfaces only: the simulator, the SSC-32 driver and a real camera
/// all fit), records the observations and hands them to the estimator.
///
/// Order (the paper's Figure 5, from the base up): the base at several yaws (its circles
/// give the base axis and point, its angles the base servo's line); then one servo at a time
/// through a sweep with the servos below it held; then validation poses. Every point is
/// approached from the same side (overshoot below it, then return up to it) and captured
/// after a settle time, so backlash and the servo's approach direction do not bend the
/// line. Every capture is the average of N frames, then target finding and identification.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tofarm/arm/arm_shape.h"
#include "tofarm/calib/estimator.h"
#include "tofarm/calib/observations.h"
#include "tofarm/control/joint_commander.h"
#include "tofarm/control/servo_controller.h"
#include "tofarm/tof/camera.h"
#include "tofarm/targets/disc_visibility.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/frame.h"

namespace tofarm::calib {

/// Which fit poses the procedure visits after the probe: the paper's sweeps (every servo on
/// its own through sweep_points points) or poses designed for the refinement's information
/// (pose_design.h).
enum class PlanKind { kPaper, kDesigned };
/// "paper", "designed".
std::string PlanName(PlanKind plan);
/// nullopt for any other name.
std::optional<PlanKind> PlanFromName(const std::string& name);

struct ProcedureConfig {
  /// The fit poses: the paper's sweeps or designed ones (`tofarm calibrate --plan`). Designed
  /// by default (issue #16: 59 s of real-hardware time by the timing model against the paper
  /// plan's 114 s, and no worse at the tool, docs/calibration.md "Designed poses").
  PlanKind plan = PlanKind::kDesigned;
  /// Designed plan (pose_design.h): poses at least per phase (base rotation and each sweep),
  /// at most in all (base rotation and sweeps), the grid of each swept joint's candidates and
  /// the other joints' excursion as a fraction of their half spans.
  int designed_min_poses = 6;
  int designed_max_fit_poses = 24;
  int designed_grid_points = 9;
  double designed_others_fraction = 0.5;
  /// The wrist's excursion in the shoulder's and elbow's sweep candidates, as a fraction of its
  /// half span (the other joints: designed_others_fraction, and so far the wrist too). The tool
  /// disc's centroid error across the gripper changes as the gripper turns beside the disc; with
  /// the wrist turned in those sweeps that error enters the wrist's gain from three phases
  /// instead of one. 0.25 (calibration_bench seeds 0–9, with the covariance weighting and the
  /// tool–wrist correlation) brings the worst gain from 0.19–0.21 % to at most 0.175 %, but the
  /// TCP error up (worst RMS 0.269–0.321 → 0.274–0.391 mm on seeds 0–4): not the default
  /// (docs/calibration.md, "The wrist in the other sweeps"). A session keeps it
  /// (invocation.designed_wrist_fraction; absent: 0.5).
  double designed_wrist_fraction = 0.5;
  /// The designed plan's base rotation candidates span the centre ± this (µs; the paper plan
  /// turns over base_offsets_us, ±300). The base rotation alone tells the base axis's tilt in
  /// the arm plane from the shoulder's offset (at one yaw both turn the arm alike) and gives
  /// the base gain, both mostly from the targets' ranges and in proportion to the yaw turned,
  /// while the discs are seen more obliquely the further it turns: with ±300 the shoulder's
  /// offset was the designed plan's worst error (up to 0.175° on calibration_bench's far
  /// scene), ±450 brought it within 0.1° on five seeds but the TCP error up by the base
  /// point's bias, ±375 keeps the TCP as it was (docs/calibration.md, "The shoulder offset and
  /// the base rotation").
  double designed_base_half_span_us = 375;
  /// The designed plan's base rotation and validation poses turn the discs at most this far
  /// from the base pulse at which the probe found them facing the camera (an arm turned away,
  /// whose plan cannot be centred there: beyond about 60° the discs are lost, and the design
  /// would choose the far end of the rotation for what it tells). Not used without a probe.
  double designed_max_facing_deg = 60;
  /// The base rotation's lowest and highest pulses relative to the centre for this plan: the
  /// paper plan's base_offsets_us; the designed plan's ±designed_base_half_span_us, narrowed
  /// where the base servo's range (with the approach's overshoot_us) leaves less room about
  /// `centre_us`, but never below the paper plan's (an arm turned away from the camera: the
  /// probe centres the plan as near the side facing the camera as the narrowest rotation
  /// allows, MinBaseRotationRange, and the wider one gives way rather than the centre).
  std::pair<double, double> BaseRotationRange(const arm::ServoMap& base, double centre_us) const;
  /// The narrowest range BaseRotationRange gives: the one the plan's centre must leave room for.
  std::pair<double, double> MinBaseRotationRange() const;
  /// Whether the designed plan leaves out a pose at `base_pulse_us` for turning the discs more
  /// than designed_max_facing_deg (by `nominal`'s base gain) from `facing_us`, the probe's
  /// facing pulse (NaN: not known, nothing left out; the paper plan: nothing).
  bool TurnsTooFarFromFacing(const arm::ArmModel& nominal, double base_pulse_us, double facing_us) const;
  /// Frames averaged at a pose (fit and validation) of the designed plan, at most
  /// frames_per_capture: its poses are fewer and tell more. With 24 every calibration_bench
  /// figure came out better than the paper plan's with 50, and a calibration takes 59.0–59.2 s
  /// by the timing model with the base rotation over ±375 µs (58.9 s with ±300;
  /// docs/calibration.md; with 20 the worst offset error was worse).
  int designed_frames_per_capture = 24;
  /// The most frames a pose (not the probe's) averages: frames_per_capture, or with the
  /// designed plan designed_frames_per_capture if fewer.
  int MostFrames() const {
    return plan == PlanKind::kDesigned ? std::min(designed_frames_per_capture, frames_per_capture)
                                       : frames_per_capture;
  }
  /// The frames a probe pose averages: probe_frames_per_capture (at most MostFrames()) with
  /// the designed plan, none set apart with the paper's (0: as its other poses).
  int ProbeFrames() const {
    return plan == PlanKind::kDesigned ? std::min(probe_frames_per_capture, MostFrames()) : 0;
  }
  /// Frames averaged at a pose: at most `frames_per_capture` (the paper's 50). With adaptive
  /// averaging (min_frames_per_capture < frames_per_capture) the first pose averages
  /// min_frames_per_capture frames and each further pose as many as the worst target of the
  /// pose before asked for to be reported within target_sigma_mm (σ ∝ 1/√frames), within
  /// [min_frames_per_capture, frames_per_capture]; one average a pose, so that a resumed
  /// session's replay never ends inside a pose's capture. Poses along a plan change little,
  /// so the pose before is a good guide.
  int frames_per_capture = 50;
  /// 50 by default: adaptive averaging off. With 10 (calibration_bench --min-frames 10) the
  /// default scene's procedure takes 55 s instead of about 100 s by the timing model, but its
  /// gains, offsets and validation come out worse than with 50 frames at every pose (the demo:
  /// validation 0.300 against 0.202 mm RMS, worst gain error 0.178 against 0.130 %), until
  /// designed poses (issue #16) make up for the frames.
  int min_frames_per_capture = 50;
  /// Frames averaged at each probe pose of the designed plan, at most MostFrames() (the probe
  /// only centres the plan and gives the predictions that make identification unambiguous;
  /// its poses are not fitted). The paper plan's probe averages as its other poses do.
  int probe_frames_per_capture = 10;
  /// The 1σ every target's position should have, mm (the norm of its per-axis 1σ).
  double target_sigma_mm = 0.25;
  /// Before each capture, choose the camera's integration time for the targets
  /// (targets::ChooseIntegrationTime: the longest at which no disc pixel saturates), so that
  /// the procedure works whatever time the camera was left at. A camera without the setting
  /// is used as it is.
  bool choose_integration_time = true;
  /// The arm's solid shape (arm::MakeArmShape for the nominal arm), to predict at each
  /// pose, once the base frame is known, which discs the arm's own parts partly hide
  /// (targets::PredictDiscVisibility by the current X_CB estimate and servo maps at the pulses
  /// commanded, with `visibility`; the table at the nominal workspace's table_below_base unless
  /// `visibility` names one): a target predicted less than `min_predicted_visible` visible is
  /// left out of the pose, as one the finder does not trust, whatever its pixels
  /// (ProcedureRun::predicted_hidden says which). nullopt: no prediction (the default).
  std::optional<arm::ArmShape> arm_shape;
  double min_predicted_visible = 0.99;
  targets::DiscVisibilityConfig visibility;
  /// Probe: base pulses relative to 1500 µs captured first; the base frame they give tells
  /// which base yaw turns the discs to face the camera, and the rest of the plan is centred
  /// there (discs seen obliquely are measured worse). Empty: no probe, centre 1500 µs.
  std::vector<double> probe_offsets_us = {-450, -225, 0, 225, 450};
  /// When those poses do not show the targets well enough for a base frame (the arm turned
  /// 90° or more from the camera), the probe goes on over the base servo's whole range, in
  /// steps of `wide_probe_step_us` outwards from the first probe's ends, alternating sides,
  /// until a base frame is found (0: no wider probe).
  double wide_probe_step_us = 150;
  /// How far the centre may move from 1500 µs (it also stays where the base rotation and
  /// its approach keep inside the base servo's limits).
  double max_centre_shift_us = 1000;
  /// The centre is rounded to a multiple of this step (µs; 0 or 1: to the microsecond). The
  /// probe's estimate of where the discs face the camera moves by a few µs with the sensor's
  /// noise, and a plan moved by 1 µs changes the centroids' bias on every pose, so repeats of
  /// one cell gave different plans and scattered by more than their noise. 25 µs (≈ 2.3° of
  /// base yaw) keeps the discs facing the camera within 1.1° of the best (docs/calibration.md,
  /// "The plan's centre").
  double centre_step_us = 25;
  /// Base pulses relative to the centre for the base rotation (at least three).
  std::vector<double> base_offsets_us = {-300, -200, -100, 0, 100, 200, 300};
  /// Points per sweep of the shoulder, elbow and wrist, and each sweep's half span about
  /// the nominal pose (µs).
  int sweep_points = 9;
  double shoulder_half_span_us = 390;
  double elbow_half_span_us = 440;
  double wrist_half_span_us = 780;
  /// The wrist's pulse relative to neutral while the shoulder is swept (µs): the raised
  /// gripper keeps the tool centre point above the table when the shoulder leans forward
  /// (with the wrist straight, the preset arm's shoulder sweep put the tool 83 mm below B,
  /// through a table 70 mm below it). The wrist moves no target the shoulder's line uses.
  double shoulder_sweep_wrist_us = 250;
  /// Every point is approached from `overshoot_us` below it (0: straight from the previous
  /// pose, which lets backlash show up in the first point of a sweep).
  double overshoot_us = 40;
  /// Each move's time (the SSC-32's T) is the largest joint travel at `move_speed_us_per_s`
  /// (≈ 90 °/s at the AL5D's 0.09 °/µs), and at least `move_time_s`; the first move, from
  /// where the arm was left, is timed for the servos' whole range.
  double move_time_s = 0.1;
  double move_speed_us_per_s = 1000;
  /// Wait after a move before capturing, s of the controller's clock. The simulated arm
  /// settles within tens of ms of its servos' arrival and is put at rest 0.3 s after it
  /// (sim::PhysicalCell::kSettleS; 0.35 s leaves a margin); a real arm's settling is to be
  /// measured (docs/calibration.md).
  double settle_s = 0.35;
  double move_timeout_s = 10.0;
  /// Held-out poses for validation, drawn with `validation_seed` from pulse ranges that
  /// keep every target visible.
  int validation_poses = 8;
  std::uint32_t validation_seed = 1;
  /// The real-hardware time model: the servos' top speed (control::MoveDuration) and the
  /// camera's frame rate (the SR4000 at 30 frames/s).
  double real_servo_speed_deg_per_s = 250;
  double real_frame_rate_hz = 30.0;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// One pose of the plan.
struct PlannedPose {
  PoseRole role = PoseRole::kBase;
  arm::Joint swept = arm::Joint::kBase;
  arm::PulseWidths pulses{};
};

/// The poses the procedure visits after the probe, in order, for an arm with the `nominal`
/// model, centred on the base pulse `base_centre_us` (the other servos at kNeutralPulseUs;
/// the gripper stays there): the base rotation and the sweeps of config.plan (the paper's,
/// or DesignFitPoses), then the validation poses. The wrist is swept only when the arm has a
/// tool target. `facing_us`, the base pulse at which the probe found the discs facing the
/// camera (NaN: not known), keeps the designed base rotation (DesignFitPoses) and validation
/// poses within designed_max_facing_deg of it.
/// Throws std::invalid_argument (CheckPlan) when a pose or its approach would be refused.
std::vector<PlannedPose> PlanCalibration(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                         double base_centre_us = arm::kNeutralPulseUs,
                                         double facing_us = std::numeric_limits<double>::quiet_NaN());

/// Every pose of `plan` and its approach from `overshoot_us` below through the joint
/// commander's checks (control::CheckApproach with `nominal`): throws std::invalid_argument
/// naming the pose, the joint, the value and the limit for the first that would be refused.
/// The plan is refused whole, before any move; an overshoot is never adapted or clamped.
void CheckPlan(const arm::ArmModel& nominal, const ProcedureConfig& config,
               const std::vector<PlannedPose>& plan);

/// The identity of the procedure `config` gives for `nominal`, as 16 hex digits (FNV-1a, 64
/// bit): the plan's kind, every probe pose and every pose of the plan centred at 1500 µs, the frames per
/// capture, the overshoot, the move and settle times and the allowed centre shift. A session
/// recorded for one plan continues or replays only under the same identity. Throws as
/// PlanCalibration.
std::string PlanId(const arm::ArmModel& nominal, const ProcedureConfig& config);

/// The plan's centre on the base servo: the multiple of `step_us` nearest `centre_us` within
/// [low_us, high_us] (step_us ≤ 1, or no multiple there: `centre_us` rounded to the
/// microsecond, kept within them).
double RoundPlanCentre(double centre_us, double low_us, double high_us, double step_us);

/// The probe poses (role kProbe).
std::vector<PlannedPose> PlanProbe(const ProcedureConfig& config);
/// The wider probe's poses, in the order they are tried (role kProbe): base pulses beyond the
/// first probe's ends in steps of wide_probe_step_us, alternating sides, within the base
/// servo's limits, each with its approach accepted by the joint commander's checks for
/// `nominal` (poses it would refuse are left out).
std::vector<PlannedPose> PlanWideProbe(const arm::ArmModel& nominal, const ProcedureConfig& config);

/// The base pulse at which the targets' discs face the camera best, from a base frame
/// estimate: the yaw whose plane normal n(θ) points at the camera's position projected on
/// B's xy plane, by `arm`'s base map, limited to 1500 ± max_shift_us.
double FacingBasePulse(const common::RigidTransform& X_CB, const arm::ArmModel& arm, double max_shift_us);

/// What a FindTargetsFn found in a frame: the named targets' centres and their covariances (an
/// entry of covariance_CT may be nullopt where p_CT has a value: a finder that does not
/// estimate it). Implicit from TargetPositions alone (no covariance known).
struct FoundPositions {
  FoundPositions() = default;
  FoundPositions(const TargetPositions& positions) : p_CT(positions) {}  // NOLINT: implicit on purpose
  TargetPositions p_CT;
  TargetCovariances covariance_CT;
  double common_mode_range_variance = 0;  ///< as PoseObservation's, m²
};

/// Finds and names the targets of an averaged frame. `predicted` (C, m, per arm::Target, three
/// or four entries) is given once the base is known, to make identification unambiguous.
using FindTargetsFn = std::function<FoundPositions(
    const tof::Frame& frame, const std::optional<std::vector<common::Vector3>>& predicted)>;

/// The usual FindTargetsFn: tofarm::targets' segmentation, centroids and identification,
/// with the separations and disc diameter of the `nominal` arm, each target's covariance its
/// TargetObservation::covariance_C, and the common-mode range variance
/// config.centroid.common_mode_range_sigma² over the frames averaged (the camera's common-mode
/// jitter: 0 unless the caller knows it). A frame whose targets cannot
/// be identified unambiguously gives no targets (every entry nullopt), never a guess; nor does
/// a named target the finder does not trust (partly hidden, saturated: FoundTarget::doubt),
/// which is left out, so the estimator never fits to it. `camera` must outlive the function.
FindTargetsFn MakeTargetFinder(const tof::CameraModel& camera, const arm::ArmModel& nominal,
                               targets::TargetFinderConfig config = {});

struct ProcedureProgress {
  int pose = 0;   ///< 1-based index of the pose just captured
  int total = 0;  ///< poses in the plan
  PoseRole role = PoseRole::kBase;
  arm::Joint swept = arm::Joint::kBase;
  int targets_found = 0;
  int targets_expected = 0;
  /// Why the pose gave no observation ("the camera failed: ...", "the frame has no valid
  /// pixel"); empty when it was captured.
  std::string skipped;
  int frames = 0;  ///< frames averaged at the pose
};
using ProgressFn = std::function<void(const ProcedureProgress&)>;

/// The real-hardware time of one phase of the procedure (probe, base rotation, each sweep,
/// validation) by the timing model: its moves' modelled durations (control::MoveDuration),
/// its settle waits, and its frames (captured and spent choosing the integration time) at
/// the camera's frame rate. s.
struct PhaseTiming {
  /// "probe", "base_rotation", "shoulder_sweep", "elbow_sweep", "wrist_sweep", "validation"
  std::string name;
  int poses = 0, moves = 0, frames = 0;
  double move_s = 0, settle_s = 0, capture_s = 0;
  double total_s() const { return move_s + settle_s + capture_s; }
};
/// The phase name of a pose (PhaseTiming::name).
std::string PhaseName(PoseRole role, arm::Joint swept);

struct ProcedureRun {
  CalibrationData data;
  int moves = 0;
  int captures = 0;
  double base_centre_us = arm::kNeutralPulseUs;  ///< where the plan was centred after the probe
  /// Why the procedure stopped after the probe without calibrating (no base pulse shows the
  /// targets), with what the user can do; empty when it ran the plan. Also when the targets
  /// face the camera best outside the base servo's range: what was done instead.
  std::string refusal;
  std::string centre_note;
  double controller_time_s = 0;  ///< elapsed on the controller's clock
  double real_hardware_s = 0;    ///< the phases' total_s summed
  /// Frames averaged at each captured pose (in the order of data.poses) and in all.
  std::vector<int> frames_per_pose;
  int frames = 0;
  /// Per phase, in the order they ran.
  std::vector<PhaseTiming> phases;
  /// The poses that gave no observation, each "pose N: reason" (the estimator's gates then
  /// judge whether what is left suffices).
  std::vector<std::string> skipped;
  /// The targets left out because the arm's model predicts them partly hidden
  /// (ProcedureConfig::arm_shape), each "pose N: tool 94 % visible (behind palm)".
  std::vector<std::string> predicted_hidden;
  /// The shortest and longest integration times the captures used, ms (NaN when the camera
  /// has no setting), and the frames spent choosing them.
  double min_integration_time_ms = 0, max_integration_time_ms = 0;
  int exposure_frames = 0;
};

/// Camera failures in a row after which RunProcedure stops the arm and gives up.
inline constexpr int kMaxCameraFailuresInARow = 3;

/// Runs the plan through a control::JointCommander on `controller` (the only path to the
/// servos): approaches every pose from below (JointCommander::Approach: every positioning
/// joint `overshoot_us` below, then up to it), settles, captures, finds targets. Every pose
/// of the probe and of the plan is checked before the first move (CheckPlan); the plan
/// re-centred after the probe is checked again before it starts. A capture the camera fails
/// (std::runtime_error: a time-out, a lost frame) is tried once more; a pose whose capture
/// fails twice, or whose frame has no valid pixel (a frame of NaN), is skipped with its
/// reason in `skipped` and in the progress. Throws std::invalid_argument when the plan would
/// leave a limit, std::runtime_error when a move does not finish within the timeout or the
/// board fails (the arm is then stopped), and when the camera fails at
/// kMaxCameraFailuresInARow poses in a row (the arm is stopped first).
ProcedureRun RunProcedure(control::ServoController& controller, tof::Camera& camera,
                          const arm::ArmModel& nominal, const FindTargetsFn& find_targets,
                          const ProcedureConfig& config, const ProgressFn& progress = {});

/// `run`'s moves, captures, frames, real-hardware time and per-phase times into `report`,
/// with `frames_per_capture` as the most frames averaged at a pose (its other fields are
/// left as they are).
void FillProcedureReport(const ProcedureRun& run, int frames_per_capture, ProcedureReport& report);

/// Runs the procedure and the estimator, and fills the calibration's procedure report.
struct CalibrationRun {
  ProcedureRun procedure;
  EstimateResult estimate;
};
CalibrationRun Calibrate(control::ServoController& controller, tof::Camera& camera,
                         const arm::ArmModel& nominal, const FindTargetsFn& find_targets,
                         const ProcedureConfig& procedure_config,
                         const EstimatorConfig& estimator_config, const ProgressFn& progress = {});

}  // namespace tofarm::calib
