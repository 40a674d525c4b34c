#include "tofarm/calib/procedure.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "tofarm/calib/angle_measurement.h"
#include "tofarm/calib/refinement.h"
#include "tofarm/common/units.h"

namespace tofarm::calib {
namespace {

using arm::Joint;

arm::PulseWidths Nominal() {
  arm::PulseWidths p;
  p.fill(1500.0);
  return p;
}

std::vector<double> Sweep(double half_span, int points) {
  std::vector<double> v;
  for (int i = 0; i < points; ++i) v.push_back(1500.0 - half_span + 2.0 * half_span * i / (points - 1));
  return v;
}

std::vector<control::ChannelPulse> ToChannels(const arm::ArmModel& arm, const arm::PulseWidths& p) {
  std::vector<control::ChannelPulse> out;
  for (int j = 0; j < arm::kJointCount; ++j) out.push_back({arm.servos[j].channel, p[j]});
  return out;
}

}  // namespace

FindTargetsFn MakeTargetFinder(const tof::CameraModel& camera, const arm::ArmModel& nominal,
                               targets::TargetFinderConfig config) {
  config.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
  config.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
  config.identification.separations.wrist_tool = nominal.geometry.tool_target;
  auto finder = std::make_shared<targets::TargetFinder>(camera, config);
  return [finder](const tof::Frame& frame, const std::optional<std::vector<common::Vector3>>& predicted) {
    const targets::FoundTargets& found = finder->Find(frame, predicted);
    TargetPositions p_CT;
    if (!found.identification.identified()) return p_CT;
    const auto& of_name = found.identification.observation_of_name;
    for (std::size_t k = 0; k < of_name.size() && k < p_CT.size(); ++k) {
      if (of_name[k] < 0) continue;
      const targets::TargetObservation& o = found.targets[static_cast<std::size_t>(of_name[k])].observation;
      if (o.has_position) p_CT[k] = o.p_C;
    }
    return p_CT;
  };
}

void ProcedureConfig::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("ProcedureConfig." + what); };
  if (frames_per_capture < 1) fail("frames_per_capture must be >= 1");
  if (base_offsets_us.size() < 3) fail("base_offsets_us needs at least three base positions");
  if (sweep_points < 3) fail("sweep_points must be >= 3");
  if (!(shoulder_half_span_us > 0 && elbow_half_span_us > 0 && wrist_half_span_us > 0)) {
    fail("sweep half spans must be > 0");
  }
  if (!(overshoot_us >= 0)) fail("overshoot_us must be >= 0");
  if (!(move_time_s >= 0) || !(settle_s >= 0) || !(move_timeout_s > 0)) {
    fail("move_time_s and settle_s must be >= 0, move_timeout_s > 0");
  }
  if (validation_poses < 0) fail("validation_poses must be >= 0");
  if (!probe_offsets_us.empty() && probe_offsets_us.size() < 3) fail("probe_offsets_us needs none or at least three positions");
  if (!(max_centre_shift_us >= 0)) fail("max_centre_shift_us must be >= 0");
  if (!(real_move_s >= 0) || !(real_frame_rate_hz > 0)) fail("real_move_s >= 0 and real_frame_rate_hz > 0");
}

std::vector<PlannedPose> PlanProbe(const ProcedureConfig& config) {
  config.Validate();
  std::vector<PlannedPose> plan;
  for (double d : config.probe_offsets_us) {
    PlannedPose p{PoseRole::kProbe, Joint::kBase, Nominal()};
    p.pulses[0] += d;
    plan.push_back(p);
  }
  return plan;
}

double FacingBasePulse(const common::RigidTransform& X_CB, const arm::ArmModel& arm, double max_shift_us) {
  const common::Vector3 p_BC = X_CB.inverse().translation();
  // n(θ) = (−sin θ, cos θ, 0) points along (cos(θ + 90°), sin(θ + 90°), 0).
  const double yaw = std::atan2(p_BC.y(), p_BC.x()) - common::kPi / 2;
  const arm::ServoMap& base = arm.servo(Joint::kBase);
  double angle_deg = common::RadToDeg(yaw);
  // The turn closest to the map's 1500 µs angle.
  angle_deg = base.offset_deg + common::RadToDeg(WrapAngle(common::DegToRad(angle_deg - base.offset_deg)));
  const double pulse = base.PulseUs(angle_deg);
  return std::round(std::clamp(pulse, 1500.0 - max_shift_us, 1500.0 + max_shift_us));
}

std::vector<PlannedPose> PlanCalibration(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                         double base_centre_us) {
  config.Validate();
  std::vector<PlannedPose> plan;
  auto centred = [&] {
    arm::PulseWidths p = Nominal();
    p[0] = base_centre_us;
    return p;
  };
  for (double d : config.base_offsets_us) {
    PlannedPose p{PoseRole::kBase, Joint::kBase, centred()};
    p.pulses[0] += d;
    plan.push_back(p);
  }
  struct SweepSpec {
    Joint joint;
    double half_span;
  };
  std::vector<SweepSpec> sweeps = {{Joint::kShoulder, config.shoulder_half_span_us},
                                   {Joint::kElbow, config.elbow_half_span_us}};
  if (nominal.geometry.tool_target) sweeps.push_back({Joint::kWrist, config.wrist_half_span_us});
  for (const SweepSpec& s : sweeps) {
    for (double pulse : Sweep(s.half_span, config.sweep_points)) {
      PlannedPose p{PoseRole::kSweep, s.joint, centred()};
      p.pulses[static_cast<int>(s.joint)] = pulse;
      plan.push_back(p);
    }
  }
  std::mt19937 rng(config.validation_seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < config.validation_poses; ++i) {
    PlannedPose p{PoseRole::kValidation, Joint::kBase, centred()};
    p.pulses[0] += 0.8 * config.base_offsets_us.back() * unit(rng);
    p.pulses[1] += 0.8 * config.shoulder_half_span_us * unit(rng);
    p.pulses[2] += 0.8 * config.elbow_half_span_us * unit(rng);
    if (nominal.geometry.tool_target) p.pulses[3] += 0.8 * config.wrist_half_span_us * unit(rng);
    plan.push_back(p);
  }
  for (PlannedPose& p : plan) {
    for (int j = 0; j < arm::kJointCount; ++j) {
      if (p.pulses[j] < nominal.servos[j].min_us || p.pulses[j] > nominal.servos[j].max_us) {
        throw std::invalid_argument("PlanCalibration: a planned " +
                                    std::string(arm::JointName(static_cast<Joint>(j))) +
                                    " pulse is outside the servo's limits");
      }
    }
  }
  return plan;
}

ProcedureRun RunProcedure(control::ServoController& controller, tof::Camera& camera,
                          const arm::ArmModel& nominal, const FindTargetsFn& find_targets,
                          const ProcedureConfig& config, const ProgressFn& progress) {
  const std::vector<PlannedPose> probe = PlanProbe(config);
  ProcedureRun run;
  const double start = controller.Now();
  const int expected = nominal.geometry.tool_target ? 4 : 3;
  auto move = [&](const arm::PulseWidths& p) {
    controller.Move(ToChannels(nominal, p), config.move_time_s);
    if (!controller.WaitUntilDone(config.move_timeout_s)) {
      throw std::runtime_error("calibration: a move did not finish within " +
                               std::to_string(config.move_timeout_s) + " s");
    }
    ++run.moves;
  };
  std::optional<common::RigidTransform> X_CB_known;
  arm::ArmModel model = nominal;
  int done = 0, total = static_cast<int>(probe.size());
  auto visit = [&](const PlannedPose& planned) {
    if (config.overshoot_us > 0) {
      // Approach from below on every joint: the same side for every point.
      arm::PulseWidths below = planned.pulses;
      for (int j = 0; j < arm::kKinematicJointCount; ++j) below[j] -= config.overshoot_us;
      move(below);
    }
    move(planned.pulses);
    controller.Sleep(config.settle_s);
    const tof::Frame frame = camera.CaptureAveraged(config.frames_per_capture);
    ++run.captures;
    std::optional<std::vector<common::Vector3>> predicted;
    if (X_CB_known) {
      predicted.emplace();
      for (int k = 0; k < expected; ++k) {
        predicted->push_back(*PredictTarget(model, *X_CB_known, planned.pulses, static_cast<TargetId>(k)));
      }
    }
    PoseObservation obs{planned.role, planned.swept, planned.pulses, find_targets(frame, predicted)};
    run.data.poses.push_back(obs);
    ++done;
    if (progress) {
      int found = 0;
      for (int k = 0; k < expected; ++k) found += obs.p_CT[k].has_value();
      progress({done, total, planned.role, planned.swept, found, expected});
    }
  };
  // Estimates the base frame from the poses of `role` seen so far.
  auto base_frame = [&](PoseRole role) {
    CalibrationData subset;
    for (PoseObservation pose : run.data.poses) {
      if (pose.role != role) continue;
      pose.role = PoseRole::kBase;
      subset.poses.push_back(pose);
    }
    return EstimateBaseFrame(subset, nominal, EstimatorConfig{});
  };

  // Probe: which base yaw turns the discs towards the camera?
  total += static_cast<int>(PlanCalibration(nominal, config).size());
  for (const PlannedPose& p : probe) visit(p);
  if (!probe.empty()) {
    if (const auto base = base_frame(PoseRole::kProbe)) {
      run.base_centre_us = FacingBasePulse(base->X_CB, base->arm, config.max_centre_shift_us);
      X_CB_known = base->X_CB;
      model = base->arm;
    }
  }
  const std::vector<PlannedPose> main_plan = PlanCalibration(nominal, config, run.base_centre_us);
  for (std::size_t i = 0; i < main_plan.size(); ++i) {
    visit(main_plan[i]);
    // Once the base rotation is done, its base frame predicts where the targets are.
    if (main_plan[i].role == PoseRole::kBase &&
        (i + 1 == main_plan.size() || main_plan[i + 1].role != PoseRole::kBase)) {
      if (const auto base = base_frame(PoseRole::kBase)) {
        X_CB_known = base->X_CB;
        model = base->arm;
      }
    }
  }
  run.controller_time_s = controller.Now() - start;
  run.real_hardware_s = run.moves * config.real_move_s +
                        run.captures * config.frames_per_capture / config.real_frame_rate_hz;
  return run;
}

CalibrationRun Calibrate(control::ServoController& controller, tof::Camera& camera,
                         const arm::ArmModel& nominal, const FindTargetsFn& find_targets,
                         const ProcedureConfig& procedure_config,
                         const EstimatorConfig& estimator_config, const ProgressFn& progress) {
  estimator_config.Validate();
  CalibrationRun run;
  run.procedure = RunProcedure(controller, camera, nominal, find_targets, procedure_config, progress);
  run.estimate = EstimateCalibration(run.procedure.data, nominal, estimator_config);
  ProcedureReport& report = run.estimate.calibration.procedure;
  report.moves = run.procedure.moves;
  report.captures = run.procedure.captures;
  report.frames_per_capture = procedure_config.frames_per_capture;
  report.real_hardware_s = run.procedure.real_hardware_s;
  return run;
}

}  // namespace tofarm::calib
