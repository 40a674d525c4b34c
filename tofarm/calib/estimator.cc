#include "tofarm/calib/estimator.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "tofarm/calib/angle_measurement.h"
#include "tofarm/common/units.h"

namespace tofarm::calib {
namespace {

using arm::Joint;
using common::RigidTransform;
using common::Vector3;

std::string Format(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

TargetPositions ToFrame(const RigidTransform& X_BC, const TargetPositions& p_CT) {
  TargetPositions p_BT;
  for (int k = 0; k < arm::kTargetCount; ++k) {
    if (p_CT[k]) p_BT[k] = X_BC * *p_CT[k];
  }
  return p_BT;
}

double NominalAngle(const arm::ArmModel& arm, Joint j, const arm::PulseWidths& pulses) {
  return common::DegToRad(arm.servo(j).AngleDeg(pulses[static_cast<int>(j)]));
}

// The measured angle of `joint` at pose `pulses`, unwrapped next to the angle `arm` predicts.
std::optional<double> MeasureJoint(Joint joint, const TargetPositions& p_BT,
                                   const arm::PulseWidths& pulses, const arm::ArmModel& arm) {
  std::optional<double> value;
  if (joint == Joint::kBase) {
    value = MeasureBaseYaw(p_BT, arm.geometry.target_offset);
  } else {
    const MeasuredAngles m = MeasureJointAngles(p_BT, NominalAngle(arm, Joint::kBase, pulses));
    value = joint == Joint::kShoulder ? m.shoulder : joint == Joint::kElbow ? m.elbow : m.wrist;
  }
  if (!value) return std::nullopt;
  const double predicted = NominalAngle(arm, joint, pulses);
  return predicted + WrapAngle(*value - predicted);
}

// The sweep of one joint measured in the frame X_CB with the model `arm`.
SweepResult MeasureSweep(const CalibrationData& data, Joint joint, const RigidTransform& X_CB,
                         const arm::ArmModel& arm, const LineFitConfig& line_config,
                         std::vector<int>* pose_index) {
  SweepResult s;
  s.joint = joint;
  const RigidTransform X_BC = X_CB.inverse();
  for (int i = 0; i < static_cast<int>(data.poses.size()); ++i) {
    const PoseObservation& pose = data.poses[i];
    const bool in_sweep = joint == Joint::kBase
                              ? pose.role == PoseRole::kBase ||
                                    (pose.role == PoseRole::kSweep && pose.swept == Joint::kBase)
                              : pose.role == PoseRole::kSweep && pose.swept == joint;
    if (!in_sweep) continue;
    const auto angle = MeasureJoint(joint, ToFrame(X_BC, pose.p_CT), pose.pulses, arm);
    if (!angle) continue;
    s.pulse_us.push_back(pose.pulses[static_cast<int>(joint)]);
    s.angle_deg.push_back(common::RadToDeg(*angle));
    if (pose_index) pose_index->push_back(i);
  }
  if (s.pulse_us.size() >= 2) s.fit = FitLineRobust(s.pulse_us, s.angle_deg, line_config);
  return s;
}

}  // namespace

CalibrationData CorrectRanges(const CalibrationData& data, const tof::RangeCorrection& correction) {
  CalibrationData out = data;
  if (!correction.active()) return out;
  for (PoseObservation& pose : out.poses) {
    for (auto& p : pose.p_CT) {
      if (p) *p = correction.Correct(*p);
    }
  }
  return out;
}

void EstimatorConfig::Validate() const {
  line_fit.Validate();
  refinement.Validate();
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("EstimatorConfig." + what);
  };
  if (!(max_missing_fraction >= 0 && max_missing_fraction <= 1)) fail("max_missing_fraction must be in [0, 1]");
  if (!(min_r2 > 0 && min_r2 <= 1)) fail("min_r2 must be in (0, 1]");
  if (!(max_sweep_residual_rms_deg > 0)) fail("max_sweep_residual_rms_deg must be > 0");
  if (!(max_rejected_fraction >= 0 && max_rejected_fraction < 1)) fail("max_rejected_fraction must be in [0, 1)");
  if (!(max_fit_rms_mm > 0) || !(max_fit_max_mm > 0)) fail("max_fit_rms_mm and max_fit_max_mm must be > 0");
  if (!(max_validation_rms_mm > 0) || !(max_validation_max_mm > 0)) {
    fail("max_validation_rms_mm and max_validation_max_mm must be > 0");
  }
  if (min_base_poses < 3) fail("min_base_poses must be >= 3 (a circle needs three points)");
  if (min_sweep_points < 3) fail("min_sweep_points must be >= 3");
  if (min_validation_poses < 0) fail("min_validation_poses must be >= 0");
}

std::optional<BaseFrameEstimate> EstimateBaseFrame(const CalibrationData& data,
                                                   const arm::ArmModel& nominal,
                                                   const EstimatorConfig& config, std::string* why) {
  const int needed_targets = nominal.geometry.tool_target ? 4 : 3;
  auto fail = [&](const std::string& reason) -> std::optional<BaseFrameEstimate> {
    if (why) *why = reason;
    return std::nullopt;
  };
  BaseFrameEstimate r;
  r.arm = nominal;
  // 1. Base axis and base point from the circles of the base rotation.
  std::vector<std::vector<Vector3>> sets(needed_targets);
  std::vector<const PoseObservation*> base_poses;
  for (const PoseObservation& pose : data.poses) {
    if (pose.role != PoseRole::kBase) continue;
    base_poses.push_back(&pose);
    for (int k = 0; k < needed_targets; ++k) {
      if (pose.p_CT[k]) sets[k].push_back(*pose.p_CT[k]);
    }
  }
  if (static_cast<int>(sets[0].size()) < config.min_base_poses) {
    return fail("only " + std::to_string(sets[0].size()) +
           " base rotation poses show the shoulder target; at least " +
           std::to_string(config.min_base_poses) + " are needed");
  }
  const std::optional<AxisFit> axis = FitCommonAxis(sets);
  if (!axis) return fail("the base rotation poses do not lie on circles (collinear or too few points)");
  r.axis = *axis;
  Vector3 z_C = r.axis.direction;
  // Up: the elbow is above the shoulder where the nominal shoulder angle is in (0°, 180°).
  double up = 0;
  for (const PoseObservation* pose : base_poses) {
    if (!pose->p_CT[0] || !pose->p_CT[1]) continue;
    up += std::sin(NominalAngle(nominal, Joint::kShoulder, pose->pulses)) *
          (*pose->p_CT[1] - *pose->p_CT[0]).dot(z_C);
  }
  if (up < 0) z_C = -z_C;
  // B: on the axis at the shoulder target's height; the offset: the targets' radius.
  double height = 0, radius = 0;
  for (const Vector3& s : sets[0]) {
    const Vector3 d = s - r.axis.point;
    height += d.dot(z_C);
    radius += (d - d.dot(z_C) * z_C).norm();
  }
  height /= sets[0].size();
  radius /= sets[0].size();
  const Vector3 p_CB = r.axis.point + height * z_C;
  r.arm.geometry.target_offset = radius;
  const Vector3 x0 = common::AnyOrthogonal(z_C);
  common::Matrix3 R_CB0;
  R_CB0 << x0, z_C.cross(x0), z_C;
  RigidTransform X_CB0 = common::MakeTransform(R_CB0, p_CB);
  r.axis.direction = z_C;
  // Turn the provisional frame about z so that the first base pose's yaw matches the
  // nominal map: the sweep's angles then unwrap next to the map.
  {
    const PoseObservation& first = *base_poses.front();
    const auto yaw = MeasureBaseYaw(ToFrame(X_CB0.inverse(), first.p_CT), radius);
    if (yaw) {
      const double psi0 = *yaw - NominalAngle(nominal, Joint::kBase, first.pulses);
      X_CB0 = X_CB0 * RigidTransform(Eigen::AngleAxisd(psi0, Vector3::UnitZ()));
    }
  }

  // 2. The base servo's line in the provisional frame fixes B's x axis (the gauge: the
  // base keeps its nominal offset).
  {
    SweepResult base = MeasureSweep(data, Joint::kBase, X_CB0, r.arm, config.line_fit, nullptr);
    if (!base.fit.ok) {
      return fail("the base sweep has too few usable points");
    }
    // The fitted line's value at 1500 µs is where the nominal map's offset must point.
    const double psi = common::DegToRad(base.fit.offset_deg - nominal.servo(Joint::kBase).offset_deg);
    r.X_CB = X_CB0 * RigidTransform(Eigen::AngleAxisd(psi, Vector3::UnitZ()));
    r.arm.servo(Joint::kBase).gain_deg_per_us = base.fit.gain_deg_per_us;
  }

  return r;
}

EstimateResult EstimateCalibration(const CalibrationData& data, const arm::ArmModel& nominal,
                                   const EstimatorConfig& config) {
  config.Validate();
  EstimateResult r;
  r.arm_step = nominal;
  Calibration& cal = r.calibration;
  cal.arm = nominal;
  const bool has_tool = nominal.geometry.tool_target.has_value();
  const int needed_targets = has_tool ? 4 : 3;
  auto refuse = [&](const std::string& why) { r.refusals.push_back(why); };

  // Missing targets.
  for (const PoseObservation& pose : data.poses) {
    if (pose.role == PoseRole::kProbe) continue;
    bool any_missing = false;
    for (int k = 0; k < needed_targets; ++k) {
      ++r.needed[k];
      if (!pose.p_CT[k]) {
        ++r.missing[k];
        any_missing = true;
      }
    }
    cal.procedure.poses_missing_targets += any_missing;
  }
  for (int k = 0; k < needed_targets; ++k) {
    if (r.needed[k] > 0 && r.missing[k] > config.max_missing_fraction * r.needed[k]) {
      refuse("the " + std::string(arm::TargetName(static_cast<arm::Target>(k))) + " target is missing in " +
             std::to_string(r.missing[k]) + " of " + std::to_string(r.needed[k]) +
             " poses, more than " + Format(100 * config.max_missing_fraction) + "%");
    }
  }

  std::string why;
  const auto base = EstimateBaseFrame(data, nominal, config, &why);
  if (!base) {
    refuse(why);
    return r;
  }
  r.axis = base->axis;
  r.X_CB_step = base->X_CB;
  r.arm_step = base->arm;

  // 3. The sweeps, from the base up (the paper's Figure 5).
  std::set<int> rejected_poses;
  std::array<bool, arm::kKinematicJointCount> calibrate = {true, true, true, has_tool};
  for (Joint joint : {Joint::kBase, Joint::kShoulder, Joint::kElbow, Joint::kWrist}) {
    const int j = static_cast<int>(joint);
    if (!calibrate[j]) continue;
    std::vector<int> index;
    SweepResult s = MeasureSweep(data, joint, r.X_CB_step, r.arm_step, config.line_fit, &index);
    if (!s.fit.ok || static_cast<int>(s.pulse_us.size()) < config.min_sweep_points) {
      refuse("the " + std::string(arm::JointName(joint)) + " sweep has " +
             std::to_string(s.pulse_us.size()) + " usable points; at least " +
             std::to_string(config.min_sweep_points) + " are needed");
      calibrate[j] = false;
      continue;
    }
    for (std::size_t i = 0; i < index.size(); ++i) {
      if (!s.fit.kept[i]) rejected_poses.insert(index[i]);
    }
    arm::ServoMap& map = r.arm_step.servo(joint);
    map.gain_deg_per_us = s.fit.gain_deg_per_us;
    if (joint != Joint::kBase) map.offset_deg = s.fit.offset_deg;
  }
  if (!r.refusals.empty() && std::any_of(calibrate.begin(), calibrate.begin() + 3,
                                         [](bool b) { return !b; })) {
    return r;
  }

  // 4. Joint refinement over every fit observation.
  std::vector<TargetMeasurement> observations;
  for (int i = 0; i < static_cast<int>(data.poses.size()); ++i) {
    const PoseObservation& pose = data.poses[i];
    if (pose.role == PoseRole::kValidation || pose.role == PoseRole::kProbe || rejected_poses.count(i)) continue;
    for (int k = 0; k < needed_targets; ++k) {
      if (!pose.p_CT[k]) continue;
      observations.push_back({pose.pulses, static_cast<arm::Target>(k), *pose.p_CT[k],
                              pose.covariance_CT[k].value_or(common::Matrix3::Zero()), i,
                              pose.common_mode_range_variance});
    }
  }
  // With a range-error model the nominal arm's lengths are the prior that fixes the scale
  // (RefinementConfig::geometry_prior), unless the config gives one.
  RefinementConfig refinement = config.refinement;
  if (refinement.range_model != tof::RangeModel::kNone && !refinement.geometry_prior) {
    refinement.geometry_prior = nominal.geometry;
  }
  r.refinement = RefineCalibration(observations, r.X_CB_step, r.arm_step, calibrate, refinement);
  const RefinementResult& ref = r.refinement;
  cal.arm = ref.arm;
  cal.X_CB = ref.X_CB;
  cal.X_CB_rotation_sigma_deg = ref.sigmas.rotation_deg;
  cal.X_CB_translation_sigma_mm = ref.sigmas.translation_mm;
  cal.geometry_sigma.refined = config.refinement.refine_geometry;
  cal.geometry_sigma.shoulder_elbow_mm = ref.sigmas.shoulder_elbow_mm;
  cal.geometry_sigma.elbow_wrist_mm = ref.sigmas.elbow_wrist_mm;
  cal.geometry_sigma.target_offset_mm = ref.sigmas.target_offset_mm;
  cal.geometry_sigma.tool_target_mm = ref.sigmas.tool_target_mm;
  cal.refinement = {ref.converged,   ref.initial_cost,    ref.final_cost,     ref.iterations,
                    ref.observations, ref.residual_rms_mm, ref.residual_max_mm, ref.message};
  cal.refinement.sigma_source = ref.sigma_source == RefinementResult::SigmaSource::kMeasurementNoise
                                    ? RefinementReport::kMeasurementNoiseSigma
                                    : RefinementReport::kResidualScatterSigma;
  cal.refinement.variance_factor = ref.variance_factor;
  cal.refinement.weighting = WeightingName(config.refinement.weighting);
  cal.refinement.bias_floor_mm =
      config.refinement.weighting == RefinementConfig::Weighting::kCovariance ? config.refinement.bias_floor_mm : 0.0;
  cal.refinement.tool_wrist_correlation = config.refinement.tool_wrist_correlation;
  cal.range_error = ref.range_correction;
  if (!ref.converged) refuse("the joint refinement did not converge: " + ref.message);
  if (ref.residual_rms_mm > config.max_fit_rms_mm || ref.residual_max_mm > config.max_fit_max_mm) {
    refuse("the refinement's residuals (RMS " + Format(ref.residual_rms_mm) + " mm, max " +
           Format(ref.residual_max_mm) + " mm) exceed the bounds (" + Format(config.max_fit_rms_mm) +
           " mm, " + Format(config.max_fit_max_mm) + " mm)");
  }

  // With a range-error model, the quality and validation below judge the corrected points.
  const CalibrationData corrected = CorrectRanges(data, cal.range_error);

  // 5. Each sweep's line again, measured in the refined frame: the reported quality.
  for (Joint joint : {Joint::kBase, Joint::kShoulder, Joint::kElbow, Joint::kWrist}) {
    const int j = static_cast<int>(joint);
    ServoCalibration& q = cal.servos[j];
    q.calibrated = calibrate[j];
    if (!calibrate[j]) continue;
    SweepResult s = MeasureSweep(corrected, joint, cal.X_CB, cal.arm, config.line_fit, nullptr);
    q.gain_sigma_deg_per_us = ref.sigmas.gain_deg_per_us[j];
    q.offset_sigma_deg = ref.sigmas.offset_deg[j];
    q.r2 = s.fit.r2;
    q.residual_rms_deg = s.fit.residual_rms_deg;
    q.points_used = static_cast<int>(std::count(s.fit.kept.begin(), s.fit.kept.end(), true));
    q.rejected = s.fit.rejected;
    const std::string name(arm::JointName(joint));
    if (s.fit.r2 < config.min_r2) {
      refuse("the " + name + " sweep's line fit has r2 " + Format(s.fit.r2, 6) + " < " +
             Format(config.min_r2, 6));
    }
    if (s.fit.residual_rms_deg > config.max_sweep_residual_rms_deg) {
      refuse("the " + name + " sweep's residual RMS " + Format(s.fit.residual_rms_deg) + " deg exceeds " +
             Format(config.max_sweep_residual_rms_deg) + " deg");
    }
    if (s.fit.rejected.size() > config.max_rejected_fraction * s.pulse_us.size()) {
      refuse("the " + name + " sweep rejected " + std::to_string(s.fit.rejected.size()) + " of " +
             std::to_string(s.pulse_us.size()) + " points as outliers");
    }
    r.sweeps.push_back(std::move(s));
  }

  // 6. Validation on the held-out poses.
  double sum2 = 0;
  for (const PoseObservation& pose : corrected.poses) {
    if (pose.role != PoseRole::kValidation) continue;
    ++cal.validation_poses;
    for (int k = 0; k < needed_targets; ++k) {
      if (!pose.p_CT[k]) continue;
      const auto predicted = arm::PredictTarget(cal.arm, cal.X_CB, pose.pulses, static_cast<arm::Target>(k));
      const double e = (*predicted - *pose.p_CT[k]).norm() * 1e3;
      r.validation_errors_mm.push_back(e);
      sum2 += e * e;
      cal.validation_max_mm = std::max(cal.validation_max_mm, e);
    }
  }
  if (!r.validation_errors_mm.empty()) cal.validation_rms_mm = std::sqrt(sum2 / r.validation_errors_mm.size());
  if (cal.validation_poses < config.min_validation_poses) {
    refuse("only " + std::to_string(cal.validation_poses) + " validation poses; at least " +
           std::to_string(config.min_validation_poses) + " are needed");
  }
  if (cal.validation_rms_mm > config.max_validation_rms_mm ||
      cal.validation_max_mm > config.max_validation_max_mm) {
    refuse("the validation error (RMS " + Format(cal.validation_rms_mm) + " mm, max " +
           Format(cal.validation_max_mm) + " mm over " + std::to_string(cal.validation_poses) +
           " poses) exceeds the bounds (" + Format(config.max_validation_rms_mm) + " mm, " +
           Format(config.max_validation_max_mm) + " mm)");
  }
  r.accepted = r.refusals.empty();
  return r;
}

}  // namespace tofarm::calib
