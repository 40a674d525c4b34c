#pragma once
/// `tofarm calibrate --markerless`'s library side: runs the calibration procedure
/// (calib::RunProcedure, the same poses and moves, through the same joint commander) while
/// keeping each pose's point cloud instead of (or beside) its targets, fits the arm's shape
/// to the clouds (FitArm) and fills the same calib::Calibration as the disc-based estimator,
/// so that the same `tofarm-calibration/1` file is written.
///
/// In the file: X_CB and every positioning servo's map with the fit's 1σ; `refinement` is the
/// shape fit (observations: points; residual: RMS point-to-surface distance, mm);
/// `validation_rms_mm` / `validation_max_mm` are the held-out (validation) poses' RMS
/// point-to-surface distance over all their points / of the worst pose, mm (not a target
/// error: there are no targets); the servo's r2 and residual_rms_deg (line-fit quantities)
/// are 0; `source` starts with "markerless".

#include <string>
#include <vector>

#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/calib/quality_gate.h"
#include "tofarm/markerless/arm_fit.h"

namespace tofarm::markerless {

struct MarkerlessConfig {
  ArmFitConfig fit;
  /// Every `cloud_stride`-th pixel along rows and columns is kept.
  int cloud_stride = 1;
  /// Silhouette (flying) pixels are left out: a pixel whose neighbour's distance differs by
  /// more than this, mm (CloudFromFrame). 0: every valid pixel is kept.
  double edge_step_mm = 0;
  /// Gates: the fit's residual and the held-out poses' residual, RMS, mm.
  double max_fit_rms_mm = 3.0;
  double max_validation_rms_mm = 3.5;
  /// The held-out poses' points are those within this distance of the fitted model, mm.
  double validation_gate_mm = 10.0;
  void Validate() const;
};

/// The procedure's settings for a markerless run: `plan` (the paper's sweeps by default: the
/// shape fit is measured on them, and the designed plan is chosen for what the discs tell)
/// with no probe (which looks for discs), the integration time left as the camera has it (it
/// is chosen for discs) and `frames_per_capture` frames at every pose (no adaptive averaging:
/// it asks the targets).
calib::ProcedureConfig MarkerlessProcedure(int frames_per_capture, calib::PlanKind plan = calib::PlanKind::kPaper);

struct MarkerlessRun {
  calib::ProcedureRun procedure;
  std::vector<PoseCloud> fit_clouds, validation_clouds;
  ArmFitResult fit;
  CloudResidual validation;
  double validation_worst_pose_mm = 0;
  bool accepted = false;
  std::vector<std::string> refusals;  ///< one sentence each, empty when accepted
  calib::Calibration calibration;
};

/// Runs the procedure and the fit. `find_targets` (optional) is called as the disc-based
/// procedure calls it, so both modes can run on one arm with discs; without it no target is
/// looked for. `X_CB_prior`: where the user roughly put the camera (a few cm, a few degrees;
/// the turn about the base axis is searched). Throws as calib::RunProcedure.
MarkerlessRun CalibrateMarkerless(control::ServoController& controller, tof::Camera& camera,
                                  const arm::ArmModel& nominal, const arm::ArmShape& shape,
                                  const common::RigidTransform& X_CB_prior,
                                  const calib::ProcedureConfig& procedure, const MarkerlessConfig& config,
                                  const calib::FindTargetsFn& find_targets = {},
                                  const calib::ProgressFn& progress = {});

/// Fits already recorded clouds (the poses of role kValidation held out) and fills the run's
/// fit, validation, gates and calibration; `run.procedure` must hold the poses' records in
/// the clouds' order.
void FitRecordedClouds(MarkerlessRun& run, const std::vector<PoseCloud>& clouds, const arm::ArmModel& nominal,
                       const arm::ArmShape& shape, const common::RigidTransform& X_CB_prior,
                       const MarkerlessConfig& config);

/// The run's quality gates with the values they judged (the rules FitRecordedClouds refuses
/// by): the shape fit converged, its residual RMS, the held-out poses' residual RMS and how many
/// held-out poses showed the arm.
std::vector<calib::QualityGate> QualityGates(const MarkerlessRun& run, const MarkerlessConfig& config);

/// The run as a calib::CalibrationRun: its procedure, and an estimate with its calibration,
/// verdict and refusals and nothing disc-based (no sweeps, base axis or targets), for the
/// blocks `calibrate --json` and the results file share with the disc-based run.
calib::CalibrationRun AsCalibrationRun(const MarkerlessRun& run);

}  // namespace tofarm::markerless
