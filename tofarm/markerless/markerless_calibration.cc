#include "tofarm/markerless/markerless_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::markerless {

void MarkerlessConfig::Validate() const {
  fit.Validate();
  if (cloud_stride < 1) throw std::invalid_argument("MarkerlessConfig.cloud_stride must be >= 1");
  if (!(edge_step_mm >= 0)) throw std::invalid_argument("MarkerlessConfig.edge_step_mm must be >= 0");
  if (!(max_fit_rms_mm > 0) || !(max_validation_rms_mm > 0) || !(validation_gate_mm > 0)) {
    throw std::invalid_argument("MarkerlessConfig gates must be > 0");
  }
}

calib::ProcedureConfig MarkerlessProcedure(int frames_per_capture, calib::PlanKind plan) {
  calib::ProcedureConfig base;
  base.plan = plan;
  base.probe_offsets_us.clear();
  base.choose_integration_time = false;
  base.frames_per_capture = frames_per_capture;
  base.min_frames_per_capture = frames_per_capture;
  return base;
}

void FitRecordedClouds(MarkerlessRun& run, const std::vector<PoseCloud>& clouds, const arm::ArmModel& nominal,
                       const arm::ArmShape& shape, const common::RigidTransform& X_CB_prior,
                       const MarkerlessConfig& config) {
  config.Validate();
  const auto& poses = run.procedure.data.poses;
  if (poses.size() != clouds.size()) throw std::invalid_argument("FitRecordedClouds: one cloud a pose is needed");
  run.fit_clouds.clear();
  run.validation_clouds.clear();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (poses[i].role == calib::PoseRole::kProbe) continue;
    (poses[i].role == calib::PoseRole::kValidation ? run.validation_clouds : run.fit_clouds).push_back(clouds[i]);
  }
  run.refusals.clear();
  if (run.fit_clouds.empty()) {
    run.refusals.push_back("no pose was captured for the fit");
    run.accepted = false;
    return;
  }
  run.fit = FitArm(run.fit_clouds, nominal, shape, X_CB_prior, config.fit);
  run.validation = EvaluateFit(run.validation_clouds, run.fit.arm, run.fit.shape, run.fit.X_CB, config.fit,
                               config.validation_gate_mm);
  run.validation_worst_pose_mm = 0;
  for (const PoseCloud& pc : run.validation_clouds) {
    const CloudResidual r =
        EvaluateFit({pc}, run.fit.arm, run.fit.shape, run.fit.X_CB, config.fit, config.validation_gate_mm);
    run.validation_worst_pose_mm = std::max(run.validation_worst_pose_mm, r.rms_mm);
  }
  char line[200];
  if (!run.fit.converged) run.refusals.push_back("the shape fit did not converge: " + run.fit.message);
  if (run.fit.residual_rms_mm > config.max_fit_rms_mm) {
    std::snprintf(line, sizeof line, "the shape fit's residual %.2f mm RMS is over the gate of %.2f mm",
                  run.fit.residual_rms_mm, config.max_fit_rms_mm);
    run.refusals.push_back(line);
  }
  if (run.validation_clouds.empty() || run.validation.points == 0) {
    run.refusals.push_back("no held-out pose shows the arm near the fitted model");
  } else if (run.validation.rms_mm > config.max_validation_rms_mm) {
    std::snprintf(line, sizeof line, "the held-out poses' residual %.2f mm RMS is over the gate of %.2f mm",
                  run.validation.rms_mm, config.max_validation_rms_mm);
    run.refusals.push_back(line);
  }
  run.accepted = run.refusals.empty();

  calib::Calibration& c = run.calibration;
  c.arm = run.fit.arm;
  c.X_CB = run.fit.X_CB;
  c.X_CB_rotation_sigma_deg = run.fit.rotation_sigma_deg;
  c.X_CB_translation_sigma_mm = run.fit.translation_sigma_mm;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    calib::ServoCalibration& s = c.servos[static_cast<std::size_t>(j)];
    s.calibrated = true;
    s.gain_sigma_deg_per_us = run.fit.gain_sigma_deg_per_us[static_cast<std::size_t>(j)];
    s.offset_sigma_deg = run.fit.offset_sigma_deg[static_cast<std::size_t>(j)];
    s.points_used = static_cast<int>(run.fit_clouds.size());
  }
  c.refinement.converged = run.fit.converged;
  c.refinement.iterations = run.fit.iterations;
  c.refinement.observations = run.fit.points_used;
  c.refinement.residual_rms_mm = run.fit.residual_rms_mm;
  c.refinement.message = run.fit.message;
  c.validation_rms_mm = run.validation.rms_mm;
  c.validation_max_mm = run.validation_worst_pose_mm;
  c.validation_poses = static_cast<int>(run.validation_clouds.size());
  const std::vector<int>& frames = run.procedure.frames_per_pose;
  calib::FillProcedureReport(run.procedure, frames.empty() ? 0 : *std::max_element(frames.begin(), frames.end()),
                             c.procedure);
  c.source = "markerless shape fit";
}

MarkerlessRun CalibrateMarkerless(control::ServoController& controller, tof::Camera& camera,
                                  const arm::ArmModel& nominal, const arm::ArmShape& shape,
                                  const common::RigidTransform& X_CB_prior, const calib::ProcedureConfig& procedure,
                                  const MarkerlessConfig& config, const calib::FindTargetsFn& find_targets,
                                  const calib::ProgressFn& progress) {
  config.Validate();
  MarkerlessConfig used = config;
  used.fit.focal_px = camera.model().intrinsics().fx;  // the pixel's footprint of the outline test
  std::vector<PoseCloud> clouds;
  // The procedure hands every captured pose's averaged frame to the finder, in order.
  const calib::FindTargetsFn record = [&](const tof::Frame& frame,
                                          const std::optional<std::vector<common::Vector3>>& predicted) {
    PoseCloud pc;
    pc.p_C = CloudFromFrame(frame, config.cloud_stride, common::MmToM(config.edge_step_mm),
                            config.fit.ray_step_mm > 0 ? &pc.step_behind : nullptr);
    clouds.push_back(std::move(pc));
    return find_targets ? find_targets(frame, predicted) : calib::TargetPositions{};
  };
  MarkerlessRun run;
  run.procedure = calib::RunProcedure(controller, camera, nominal, record, procedure, progress);
  for (std::size_t i = 0; i < clouds.size() && i < run.procedure.data.poses.size(); ++i) {
    clouds[i].pulses = run.procedure.data.poses[i].pulses;
  }
  if (!run.procedure.refusal.empty()) {
    run.refusals = {run.procedure.refusal};
    return run;
  }
  FitRecordedClouds(run, clouds, nominal, shape, X_CB_prior, used);
  return run;
}

std::vector<calib::QualityGate> QualityGates(const MarkerlessRun& run, const MarkerlessConfig& config) {
  std::vector<calib::QualityGate> gates;
  auto add = [&](std::string name, double value, double bar, bool at_most, std::string unit) {
    gates.push_back({std::move(name), value, bar, at_most, std::move(unit), at_most ? value <= bar : value >= bar});
  };
  add("shape fit converged", run.fit.converged ? 1 : 0, 1, false, "");
  add("shape fit residual RMS", run.fit.residual_rms_mm, config.max_fit_rms_mm, true, "mm");
  add("held-out poses' residual RMS", run.validation.rms_mm, config.max_validation_rms_mm, true, "mm");
  add("held-out poses' points", run.validation.points, 1, false, "points");
  return gates;
}

calib::CalibrationRun AsCalibrationRun(const MarkerlessRun& run) {
  calib::CalibrationRun out;
  out.procedure = run.procedure;
  out.estimate.accepted = run.accepted;
  out.estimate.refusals = run.refusals;
  out.estimate.calibration = run.calibration;
  return out;
}

}  // namespace tofarm::markerless
