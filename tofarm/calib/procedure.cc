#include "tofarm/calib/procedure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>

#include "tofarm/calib/angle_measurement.h"
#include "tofarm/calib/refinement.h"
#include "tofarm/common/units.h"
#include "tofarm/targets/exposure.h"

namespace tofarm::calib {
namespace {

using arm::Joint;

using arm::kNeutralPulseUs;

arm::PulseWidths Nominal() { return arm::NeutralPulses(); }

std::vector<double> Sweep(double half_span, int points) {
  std::vector<double> v;
  for (int i = 0; i < points; ++i) {
    v.push_back(kNeutralPulseUs - half_span + 2.0 * half_span * i / (points - 1));
  }
  return v;
}

std::string RoleName(PoseRole role) {
  switch (role) {
    case PoseRole::kProbe:
      return "probe";
    case PoseRole::kBase:
      return "base rotation";
    case PoseRole::kSweep:
      return "sweep";
    case PoseRole::kValidation:
      return "validation";
  }
  return "?";
}

control::CommanderConfig CommanderConfigOf(const ProcedureConfig& config) {
  control::CommanderConfig c;
  c.approach_us = config.overshoot_us;
  c.move_time_s = config.move_time_s;
  c.move_timeout_s = config.move_timeout_s;
  return c;
}

}  // namespace

FindTargetsFn MakeTargetFinder(const tof::CameraModel& camera, const arm::ArmModel& nominal,
                               targets::TargetFinderConfig config) {
  config.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
  config.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
  config.identification.separations.wrist_tool = nominal.geometry.tool_target;
  config.disc_diameter = nominal.geometry.target_diameter;
  auto finder = std::make_shared<targets::TargetFinder>(camera, config);
  return [finder](const tof::Frame& frame, const std::optional<std::vector<common::Vector3>>& predicted) {
    const targets::FoundTargets& found = finder->Find(frame, predicted);
    TargetPositions p_CT;
    if (!found.identification.identified()) return p_CT;
    const auto& of_name = found.identification.observation_of_name;
    for (std::size_t k = 0; k < of_name.size() && k < p_CT.size(); ++k) {
      if (of_name[k] < 0) continue;
      const targets::FoundTarget& t = found.targets[static_cast<std::size_t>(of_name[k])];
      if (t.trusted()) p_CT[k] = t.observation.p_C;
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
  if (!(std::abs(shoulder_sweep_wrist_us) <= 1000)) fail("shoulder_sweep_wrist_us must be within ±1000 µs");
  if (!(move_time_s >= 0) || !(settle_s >= 0) || !(move_timeout_s > 0)) {
    fail("move_time_s and settle_s must be >= 0, move_timeout_s > 0");
  }
  if (validation_poses < 0) fail("validation_poses must be >= 0");
  if (!probe_offsets_us.empty() && probe_offsets_us.size() < 3) fail("probe_offsets_us needs none or at least three positions");
  if (!(max_centre_shift_us >= 0)) fail("max_centre_shift_us must be >= 0");
  if (!(real_move_s >= 0) || !(real_frame_rate_hz > 0)) fail("real_move_s >= 0 and real_frame_rate_hz > 0");
}

void CheckPlan(const arm::ArmModel& nominal, const ProcedureConfig& config,
               const std::vector<PlannedPose>& plan) {
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const PlannedPose& p = plan[i];
    if (const auto refusal = control::CheckApproach(nominal, p.pulses, config.overshoot_us)) {
      std::string what = RoleName(p.role);
      if (p.role == PoseRole::kSweep) what = std::string(arm::JointName(p.swept)) + " " + what;
      throw std::invalid_argument(
          "calibration plan: pose " + std::to_string(i + 1) + " of " + std::to_string(plan.size()) +
          " (" + what + ") is refused before any move: " + refusal->message() +
          "; narrow the sweep, lower the overshoot or widen the servo's limits");
    }
  }
}

std::string PlanId(const arm::ArmModel& nominal, const ProcedureConfig& config) {
  std::uint64_t hash = 14695981039346656037ull;
  auto add = [&](double v) {
    char buf[32];
    const int n = std::snprintf(buf, sizeof buf, "%.17g;", v);
    for (int i = 0; i < n; ++i) {
      hash ^= static_cast<unsigned char>(buf[i]);
      hash *= 1099511628211ull;
    }
  };
  add(config.frames_per_capture);
  add(config.overshoot_us);
  add(config.move_time_s);
  add(config.settle_s);
  add(config.max_centre_shift_us);
  for (const std::vector<PlannedPose>& poses : {PlanProbe(config), PlanCalibration(nominal, config)}) {
    add(static_cast<double>(poses.size()));
    for (const PlannedPose& p : poses) {
      add(static_cast<double>(p.role));
      add(static_cast<double>(p.swept));
      for (const double pulse : p.pulses) add(pulse);
    }
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(hash));
  return out;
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
  // The turn closest to the map's neutral angle.
  angle_deg = base.offset_deg + common::RadToDeg(WrapAngle(common::DegToRad(angle_deg - base.offset_deg)));
  const double pulse = base.PulseUs(angle_deg);
  // Where the plan is centred (a choice within the allowed shift, not a command: every pose
  // of the plan is then checked against the limits).
  return std::round(std::clamp(pulse, kNeutralPulseUs - max_shift_us, kNeutralPulseUs + max_shift_us));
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
      if (s.joint == Joint::kShoulder) p.pulses[static_cast<int>(Joint::kWrist)] += config.shoulder_sweep_wrist_us;
      plan.push_back(p);
    }
  }
  std::mt19937 rng(config.validation_seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  // Validation poses: random within 80 % of the sweeps' spans; a draw that the joint
  // commander would refuse (e.g. the tool below the table) is drawn again.
  constexpr int kMaxDraws = 1000;
  for (int i = 0, draws = 0; i < config.validation_poses; ++draws) {
    if (draws >= kMaxDraws) {
      throw std::invalid_argument("calibration plan: no validation pose within the sweeps' spans is "
                                  "inside the arm's limits and workspace");
    }
    PlannedPose p{PoseRole::kValidation, Joint::kBase, centred()};
    p.pulses[0] += 0.8 * config.base_offsets_us.back() * unit(rng);
    p.pulses[1] += 0.8 * config.shoulder_half_span_us * unit(rng);
    p.pulses[2] += 0.8 * config.elbow_half_span_us * unit(rng);
    if (nominal.geometry.tool_target) p.pulses[3] += 0.8 * config.wrist_half_span_us * unit(rng);
    if (control::CheckApproach(nominal, p.pulses, config.overshoot_us)) continue;
    plan.push_back(p);
    ++i;
  }
  CheckPlan(nominal, config, plan);
  return plan;
}

ProcedureRun RunProcedure(control::ServoController& controller, tof::Camera& camera,
                          const arm::ArmModel& nominal, const FindTargetsFn& find_targets,
                          const ProcedureConfig& config, const ProgressFn& progress) {
  const std::vector<PlannedPose> probe = PlanProbe(config);
  // Every pose is checked before the first move: the probe and the plan as it would be
  // centred without the probe's correction (the re-centred plan is checked again below).
  CheckPlan(nominal, config, probe);
  const std::size_t plan_size = PlanCalibration(nominal, config).size();
  control::JointCommander commander(controller, nominal, CommanderConfigOf(config));
  ProcedureRun run;
  const double start = controller.Now();
  const int expected = nominal.geometry.tool_target ? 4 : 3;
  std::optional<common::RigidTransform> X_CB_known;
  arm::ArmModel model = nominal;
  int done = 0, total = static_cast<int>(probe.size());
  int camera_failures_in_a_row = 0;
  auto skip = [&](const PlannedPose& planned, const std::string& why) {
    ++done;
    run.skipped.push_back("pose " + std::to_string(done) + ": " + why);
    if (progress) progress({done, total, planned.role, planned.swept, 0, expected, why});
  };
  // The exposure's own finder (the finder behind find_targets is not reachable from here).
  std::optional<targets::TargetFinder> exposure_finder;
  if (config.choose_integration_time) {
    targets::TargetFinderConfig fc;
    fc.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
    fc.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
    fc.identification.separations.wrist_tool = nominal.geometry.tool_target;
    fc.disc_diameter = nominal.geometry.target_diameter;
    exposure_finder.emplace(camera.model(), fc);
  }
  run.min_integration_time_ms = std::numeric_limits<double>::infinity();
  run.max_integration_time_ms = -std::numeric_limits<double>::infinity();
  auto visit = [&](const PlannedPose& planned) {
    // Approach from below on every joint: the same side for every point.
    commander.Approach(planned.pulses);
    commander.Settle(config.settle_s);
    std::optional<tof::Frame> captured;
    std::string failure;
    for (int attempt = 0; attempt < 2 && !captured; ++attempt) {
      try {
        if (exposure_finder) run.exposure_frames += targets::ChooseIntegrationTime(camera, *exposure_finder).frames;
        captured = camera.CaptureAveraged(config.frames_per_capture);
      } catch (const std::runtime_error& e) {
        failure = e.what();
      }
    }
    if (!captured) {
      if (++camera_failures_in_a_row >= kMaxCameraFailuresInARow) {
        commander.Stop();
        throw std::runtime_error("calibration stopped after " + std::to_string(done + 1) +
                                 " poses: the camera failed at " +
                                 std::to_string(camera_failures_in_a_row) +
                                 " poses in a row (" + failure + "); the arm was stopped");
      }
      skip(planned, "the camera failed twice (" + failure + ")");
      return;
    }
    camera_failures_in_a_row = 0;
    const double t_ms = camera.integration_time_ms().value_or(std::numeric_limits<double>::quiet_NaN());
    run.min_integration_time_ms = std::fmin(run.min_integration_time_ms, t_ms);
    run.max_integration_time_ms = std::fmax(run.max_integration_time_ms, t_ms);
    const tof::Frame& frame = *captured;
    ++run.captures;
    int valid = 0;
    for (int i = 0; i < frame.pixel_count() && valid == 0; ++i) valid += frame.valid(i);
    if (frame.pixel_count() > 0 && valid == 0) {  // a frame of NaN (an empty one: a test's fake)
      skip(planned, "the frame has no valid pixel");
      return;
    }
    std::optional<std::vector<common::Vector3>> predicted;
    if (X_CB_known) {
      predicted.emplace();
      for (int k = 0; k < expected; ++k) {
        predicted->push_back(
            *arm::PredictTarget(model, *X_CB_known, planned.pulses, static_cast<arm::Target>(k)));
      }
    }
    PoseObservation obs{planned.role, planned.swept, planned.pulses, find_targets(frame, predicted)};
    run.data.poses.push_back(obs);
    ++done;
    if (progress) {
      int found = 0;
      for (int k = 0; k < expected; ++k) found += obs.p_CT[k].has_value();
      progress({done, total, planned.role, planned.swept, found, expected, {}});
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
  total += static_cast<int>(plan_size);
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
  if (!std::isfinite(run.min_integration_time_ms)) {
    run.min_integration_time_ms = run.max_integration_time_ms = std::numeric_limits<double>::quiet_NaN();
  }
  run.moves = commander.moves();
  run.controller_time_s = controller.Now() - start;
  run.real_hardware_s = run.moves * config.real_move_s +
                        (run.captures * config.frames_per_capture + run.exposure_frames) / config.real_frame_rate_hz;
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
