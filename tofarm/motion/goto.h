#pragma once
/// Moving the tool centre point to a point given in the camera frame, the paper's goal ("to
/// move the arm's end effector to a position defined in the range imaging camera's
/// coordinate system"), and closing the loop with the camera.
///
/// One goto: inverse kinematics through the calibrated arm (X_CB and the fitted maps), one
/// approach through the joint commander (every positioning joint from below, the side the
/// calibration measured its maps on, so backlash leaves the offset the maps contain), then
/// closed-loop correction: capture (an average of frames), find the tool target, compare it
/// with where the calibration predicts it for the pulses sent, shift the goal by the
/// difference and move again, until the correction is small or the rounds are used up. Only
/// a tool disc whose size and position match the pose's prediction is trusted (a disc the
/// arm's own links partly hide measures wrong by several mm).
///
/// Frames: C camera, B arm base. Lengths in metres, angles in radians.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_shape.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"
#include "tofarm/control/joint_commander.h"
#include "tofarm/targets/disc_visibility.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/camera.h"
#include "tofarm/tof/range_correction.h"

namespace tofarm::motion {

/// An arm with its calibration: the model (maps, geometry, limits, workspace) and X_CB.
struct CalibratedArm {
  arm::ArmModel arm;
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  /// How well the calibration's model predicts a measured target (the refinement's residual
  /// RMS distance, m): the part of a measured − predicted difference that is no pose error.
  double residual_rms = 0;
  /// The camera's range-error model the calibration estimated (its `range_error` block):
  /// every point measured by the camera is corrected by it (along its ray) before it is
  /// compared with the arm's prediction or turned into a command. kNone: no correction.
  tof::RangeCorrection range_correction;
};

struct GotoConfig {
  /// Correction moves after the first (0: open loop, one move).
  int correction_rounds = 2;
  /// Stop correcting once the measured correction is below this, m.
  double correction_stop = 0.0002;
  /// ... or below `significance` times what a difference from measurement alone would be:
  /// √(the tool target's reported 1σ² + the calibration's residual RMS²). The tool disc is
  /// measured to 0.1–0.3 mm; a smaller correction would move the arm by the measurement's
  /// own error (measured: on the default scene, correcting every difference made landing
  /// worse, 0.5 mm RMS against 0.22 mm without).
  double significance = 3.0;
  /// Frames averaged per capture (the paper's 50).
  int frames_per_capture = 50;
  /// Before each capture, choose the camera's integration time for the targets
  /// (targets::ChooseIntegrationTime), whatever time it was left at.
  bool choose_integration_time = true;
  /// Wait after a move before capturing, s.
  double settle_s = 0.5;
  /// Duration of each move (the SSC-32's T), s; nullopt: the commander's default.
  std::optional<double> move_time_s;
  /// A tool disc is trusted when its pixel count is within [min, max] × the count its
  /// predicted position and orientation give, it has at most max_nan_fraction saturated or
  /// invalid pixels, and it lies within max_prediction_distance of the prediction (m).
  double min_pixel_ratio = 0.6;
  double max_pixel_ratio = 1.8;
  double max_nan_fraction = 0.2;
  double max_prediction_distance = 0.020;
  /// A correction is applied only when the wrist target (when seen) moved with the tool
  /// target: their measured − predicted differences may differ by at most this, m. A pose
  /// error moves both (the wrist joint's own error moves the tool target alone, by its 60 mm
  /// lever); a biased tool disc moves one.
  double max_disagreement = 0.0008;
  /// The arm's solid shape (arm::MakeArmShape for the calibration's arm), to predict from
  /// the calibration whether the arm's own parts (or the table, at the arm's
  /// workspace.table_below_base unless `visibility` names one) partly hide the tool disc at the
  /// pose (targets::PredictDiscVisibility with `visibility`): a tool disc predicted less than
  /// `min_predicted_visible` visible is not used, whatever its pixels. nullopt (the default): no
  /// prediction.
  std::optional<arm::ArmShape> arm_shape;
  double min_predicted_visible = 0.99;
  targets::DiscVisibilityConfig visibility;
  /// The targets' rim background (targets::CentroidConfig::two_surface_background): a replay
  /// of a session found with one level sets false.
  bool two_surface_background = targets::CentroidConfig{}.two_surface_background;
  /// The real-hardware time model: seconds per move and camera frame rate.
  double real_move_s = 1.0;
  double real_frame_rate_hz = 30.0;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// One move of a goto and what the camera made of it.
struct GotoIteration {
  arm::PulseWidths pulses{};  ///< sent, µs
  common::Vector3 goal_C = common::Vector3::Zero();  ///< the point IK was solved for
  /// The tool centre point as measured: the prediction for `pulses` shifted by the tool
  /// target's measured − predicted difference. nullopt when no trusted tool disc was seen.
  std::optional<common::Vector3> measured_tcp_C;
  /// |measured tool centre point − target|, m: the correction the next move would make.
  std::optional<double> correction;
  /// |tool target's − wrist target's measured − predicted difference|, m, when both were seen.
  std::optional<double> disagreement;
  /// The smallest correction that counts (correction_stop or significance × the expected
  /// measurement error), m; a smaller one is measured but not applied.
  std::optional<double> significant;
  /// Why there is no measurement (no camera, tool disc not found or not trusted), or empty.
  std::string note;
};

struct GotoResult {
  /// False when the target (or a pose on the way) is out of reach or refused by the joint
  /// commander; nothing was moved when the first pose was refused.
  bool reachable = false;
  std::string reason;
  double pitch = 0;  ///< the gripper pitch used (IkPitch convention), rad
  arm::PulseWidths pulses{};  ///< the last pose sent
  common::Vector3 target_C = common::Vector3::Zero();
  /// The calibration's prediction of the tool centre point for `pulses`, C.
  common::Vector3 predicted_tcp_C = common::Vector3::Zero();
  std::vector<GotoIteration> iterations;
  int moves = 0;     ///< moves sent (each approach is two)
  int captures = 0;  ///< averaged captures taken
  /// The integration time of the last capture, ms (NaN without a camera or its setting).
  double integration_time_ms = std::numeric_limits<double>::quiet_NaN();
  /// Time the same goto takes on real hardware by the time model, s.
  double real_hardware_s = 0;
  /// Remarks (e.g. no camera: open loop), empty otherwise.
  std::string note;
};

/// The pulses that put the tool centre point at `p_BE` with gripper pitch `pitch` (or, when
/// nullopt, the first reachable pitch of 0°, −5°, +5°, −10°, … ±90°), choosing among the IK
/// candidates the first that the joint commander accepts with its approach. Pulses are
/// whole µs (what the SSC-32 executes; the limits are checked on them): of the whole µs below
/// and above each positioning joint's exact pulse, the combination whose tool centre point lies
/// nearest p_BE by the arm's maps (rounding each alone leaves about 0.2 mm RMS there).
/// The gripper keeps `gripper_us`. nullopt with `reason` set when there is none.
std::optional<arm::PulseWidths> SolvePose(const arm::ArmModel& arm, double approach_us,
                                          const common::Vector3& p_BE, std::optional<double> pitch,
                                          double gripper_us, double base_on_axis,
                                          double* pitch_used, std::string* reason);

/// Is the observation a whole tool disc where `arm`'s pose predicts it? Sets `why` when not.
bool TrustedToolDisc(const targets::TargetObservation& o, const common::Vector3& predicted_C,
                     const common::Vector3& normal_C, double diameter, const tof::CameraModel& camera,
                     const GotoConfig& config, std::string* why);

/// Moves the tool centre point to `p_CE` (C, m). `camera` may be null (no correction: the
/// result's note says so). The commander must drive `cal.arm`'s servos. Throws what the
/// commander throws on a link failure (the arm is then stopped); an unreachable or refused
/// target is a result with a reason.
GotoResult Goto(control::JointCommander& commander, tof::Camera* camera, const CalibratedArm& cal,
                const common::Vector3& p_CE, std::optional<double> pitch, const GotoConfig& config);

}  // namespace tofarm::motion
