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
#include "tofarm/calib/pose_design.h"
#include "tofarm/calib/refinement.h"
#include "tofarm/common/units.h"
#include "tofarm/targets/disc_visibility.h"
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
  c.calibrated_side = true;
  c.move_time_s = config.move_time_s;
  c.speed_us_per_s = config.move_speed_us_per_s;
  c.servo_speed_deg_per_s = config.real_servo_speed_deg_per_s;
  c.move_timeout_s = config.move_timeout_s;
  return c;
}

}  // namespace

std::string PhaseName(PoseRole role, arm::Joint swept) {
  switch (role) {
    case PoseRole::kProbe:
      return "probe";
    case PoseRole::kBase:
      return "base_rotation";
    case PoseRole::kSweep:
      return std::string(arm::JointName(swept)) + "_sweep";
    case PoseRole::kValidation:
      return "validation";
  }
  return "?";
}

FindTargetsFn MakeTargetFinder(const tof::CameraModel& camera, const arm::ArmModel& nominal,
                               targets::TargetFinderConfig config) {
  config.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
  config.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
  config.identification.separations.wrist_tool = nominal.geometry.tool_target;
  config.disc_diameter = nominal.geometry.target_diameter;
  auto finder = std::make_shared<targets::TargetFinder>(camera, config);
  return [finder](const tof::Frame& frame, const std::optional<std::vector<common::Vector3>>& predicted) {
    const targets::FoundTargets& found = finder->Find(frame, predicted);
    FoundPositions out;
    if (!found.identification.identified()) return out;
    const double jitter = finder->config().centroid.common_mode_range_sigma;
    if (jitter > 0) {
      float frames = 1;
      for (const float n : frame.count) frames = std::max(frames, n);
      out.common_mode_range_variance = jitter * jitter / frames;
    }
    const auto& of_name = found.identification.observation_of_name;
    for (std::size_t k = 0; k < of_name.size() && k < out.p_CT.size(); ++k) {
      if (of_name[k] < 0) continue;
      const targets::FoundTarget& t = found.targets[static_cast<std::size_t>(of_name[k])];
      if (!t.trusted()) continue;
      out.p_CT[k] = t.observation.p_C;
      if (t.observation.covariance_C.allFinite()) out.covariance_CT[k] = t.observation.covariance_C;
    }
    return out;
  };
}

std::string PlanName(PlanKind plan) { return plan == PlanKind::kDesigned ? "designed" : "paper"; }

std::optional<PlanKind> PlanFromName(const std::string& name) {
  if (name == "paper") return PlanKind::kPaper;
  if (name == "designed") return PlanKind::kDesigned;
  return std::nullopt;
}

std::pair<double, double> ProcedureConfig::MinBaseRotationRange() const {
  const auto [lo, hi] = std::minmax_element(base_offsets_us.begin(), base_offsets_us.end());
  if (plan != PlanKind::kDesigned) return {*lo, *hi};
  return {std::max(-designed_base_half_span_us, *lo), std::min(designed_base_half_span_us, *hi)};
}

std::pair<double, double> ProcedureConfig::BaseRotationRange(const arm::ServoMap& base, double centre_us) const {
  const auto [min_lo, min_hi] = MinBaseRotationRange();
  if (plan != PlanKind::kDesigned) return {min_lo, min_hi};
  const double room = std::min(centre_us - (base.min_us + overshoot_us), base.max_us - centre_us);
  const double half = std::min(designed_base_half_span_us, room);
  return {std::min(-half, min_lo), std::max(half, min_hi)};
}

bool ProcedureConfig::TurnsTooFarFromFacing(const arm::ArmModel& nominal, double base_pulse_us,
                                            double facing_us) const {
  return plan == PlanKind::kDesigned && std::isfinite(facing_us) &&
         std::abs(base_pulse_us - facing_us) * std::abs(nominal.servo(Joint::kBase).gain_deg_per_us) >
             designed_max_facing_deg;
}

void ProcedureConfig::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("ProcedureConfig." + what); };
  if (!(min_predicted_visible >= 0 && min_predicted_visible <= 1)) fail("min_predicted_visible must be in [0, 1]");
  try {
    visibility.Validate();
  } catch (const std::invalid_argument& e) {
    fail(std::string("visibility: ") + e.what());
  }
  if (designed_min_poses < 5) fail("designed_min_poses must be >= 5 (a sweep's line needs five points)");
  if (designed_max_fit_poses < 4 * designed_min_poses) {
    fail("designed_max_fit_poses must be >= 4 * designed_min_poses (every phase's minimum)");
  }
  if (designed_grid_points < 3) fail("designed_grid_points must be >= 3");
  if (!(designed_others_fraction >= 0 && designed_others_fraction <= 1)) {
    fail("designed_others_fraction must be in [0, 1]");
  }
  if (frames_per_capture < 1) fail("frames_per_capture must be >= 1");
  if (min_frames_per_capture < 1) fail("min_frames_per_capture must be >= 1");
  if (probe_frames_per_capture < 1) fail("probe_frames_per_capture must be >= 1");
  if (designed_frames_per_capture < 1) fail("designed_frames_per_capture must be >= 1");
  if (!(target_sigma_mm > 0)) fail("target_sigma_mm must be > 0");
  if (base_offsets_us.size() < 3) fail("base_offsets_us needs at least three base positions");
  if (!(designed_max_facing_deg > 0 && designed_max_facing_deg <= 180)) fail("designed_max_facing_deg must be in (0, 180]");
  if (!(designed_base_half_span_us > 0 && designed_base_half_span_us <= 1000)) {
    fail("designed_base_half_span_us must be in (0, 1000] µs");
  }
  if (!(designed_others_fraction >= 0 && designed_others_fraction <= 1)) {
    fail("designed_others_fraction must be in [0, 1]");
  }
  if (!(designed_wrist_fraction >= 0 && designed_wrist_fraction <= 1)) {
    fail("designed_wrist_fraction must be in [0, 1]");
  }
  if (sweep_points < 3) fail("sweep_points must be >= 3");
  if (!(shoulder_half_span_us > 0 && elbow_half_span_us > 0 && wrist_half_span_us > 0)) {
    fail("sweep half spans must be > 0");
  }
  if (!(overshoot_us >= 0)) fail("overshoot_us must be >= 0");
  if (!(std::abs(shoulder_sweep_wrist_us) <= 1000)) fail("shoulder_sweep_wrist_us must be within ±1000 µs");
  if (!(move_time_s >= 0) || !(settle_s >= 0) || !(move_timeout_s > 0)) {
    fail("move_time_s and settle_s must be >= 0, move_timeout_s > 0");
  }
  if (!(move_speed_us_per_s >= 0 && std::isfinite(move_speed_us_per_s))) {
    fail("move_speed_us_per_s must be a finite number >= 0");
  }
  if (validation_poses < 0) fail("validation_poses must be >= 0");
  if (!probe_offsets_us.empty() && probe_offsets_us.size() < 3) fail("probe_offsets_us needs none or at least three positions");
  if (!(max_centre_shift_us >= 0)) fail("max_centre_shift_us must be >= 0");
  if (!(centre_step_us >= 0 && centre_step_us <= 100)) fail("centre_step_us must be within 0-100 µs");
  if (!(wide_probe_step_us >= 0)) fail("wide_probe_step_us must be >= 0");
  if (!(real_servo_speed_deg_per_s > 0) || !(real_frame_rate_hz > 0)) {
    fail("real_servo_speed_deg_per_s and real_frame_rate_hz must be > 0");
  }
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
  add(static_cast<double>(config.plan));
  add(config.frames_per_capture);
  add(config.min_frames_per_capture);
  add(config.probe_frames_per_capture);
  add(config.designed_frames_per_capture);
  add(config.target_sigma_mm);
  add(config.overshoot_us);
  add(config.move_time_s);
  add(config.move_speed_us_per_s);
  add(config.settle_s);
  add(config.max_centre_shift_us);
  // Sessions recorded before the centre's rounding planned to the µs and hashed no step:
  // theirs stay the same id.
  if (config.centre_step_us > 1) add(config.centre_step_us);
  add(config.wide_probe_step_us);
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

double RoundPlanCentre(double centre_us, double low_us, double high_us, double step_us) {
  if (step_us > 1) {
    const double down = std::floor(centre_us / step_us) * step_us, up = down + step_us;
    const bool down_ok = down >= low_us && down <= high_us, up_ok = up >= low_us && up <= high_us;
    if (down_ok && (!up_ok || centre_us - down <= up - centre_us)) return down;
    if (up_ok) return up;
  }
  const double lo = std::ceil(low_us), hi = std::floor(high_us);
  return lo <= hi ? std::clamp(std::round(centre_us), lo, hi) : std::round(centre_us);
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

std::vector<PlannedPose> PlanWideProbe(const arm::ArmModel& nominal, const ProcedureConfig& config) {
  config.Validate();
  std::vector<PlannedPose> plan;
  if (!(config.wide_probe_step_us > 0) || config.probe_offsets_us.empty()) return plan;
  const auto [lo, hi] = std::minmax_element(config.probe_offsets_us.begin(), config.probe_offsets_us.end());
  const arm::ServoMap& base = nominal.servo(Joint::kBase);
  for (int k = 1;; ++k) {
    bool inside = false;
    for (const double pulse : {kNeutralPulseUs + *lo - k * config.wide_probe_step_us,
                               kNeutralPulseUs + *hi + k * config.wide_probe_step_us}) {
      if (pulse < base.min_us || pulse > base.max_us) continue;
      inside = true;
      PlannedPose p{PoseRole::kProbe, Joint::kBase, Nominal()};
      p.pulses[0] = pulse;
      if (!control::CheckApproach(nominal, p.pulses, config.overshoot_us)) plan.push_back(p);
    }
    if (!inside) break;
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
                                         double base_centre_us, double facing_us) {
  config.Validate();
  std::vector<PlannedPose> plan;
  auto centred = [&] {
    arm::PulseWidths p = Nominal();
    p[0] = base_centre_us;
    return p;
  };
  if (config.plan == PlanKind::kDesigned) {
    plan = DesignFitPoses(nominal, config, base_centre_us, facing_us);
  } else {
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
    if (config.TurnsTooFarFromFacing(nominal, p.pulses[0], facing_us)) continue;  // an arm turned away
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
  double facing_us = std::numeric_limits<double>::quiet_NaN();  // from the probe, if it ran
  arm::ArmModel model = nominal;
  int done = 0, total = static_cast<int>(probe.size());
  int camera_failures_in_a_row = 0;
  auto skip = [&](const PlannedPose& planned, const std::string& why) {
    ++done;
    run.skipped.push_back("pose " + std::to_string(done) + ": " + why);
    if (progress) progress({done, total, planned.role, planned.swept, 0, expected, why});
  };
  // The exposure's and the averaging's own finder (the finder behind find_targets is not
  // reachable from here).
  const int most_frames = config.MostFrames();
  const bool adaptive = config.min_frames_per_capture < most_frames;
  std::optional<targets::TargetFinder> exposure_finder;
  if (config.choose_integration_time || adaptive) {
    targets::TargetFinderConfig fc;
    fc.identification.separations.shoulder_elbow = nominal.geometry.shoulder_elbow;
    fc.identification.separations.elbow_wrist = nominal.geometry.elbow_wrist;
    fc.identification.separations.wrist_tool = nominal.geometry.tool_target;
    fc.disc_diameter = nominal.geometry.target_diameter;
    exposure_finder.emplace(camera.model(), fc);
  }
  run.min_integration_time_ms = std::numeric_limits<double>::infinity();
  run.max_integration_time_ms = -std::numeric_limits<double>::infinity();
  // The phase a pose belongs to, added when its first pose is visited (phases stay in the
  // order they start).
  auto phase_of = [&](const PlannedPose& planned) -> PhaseTiming& {
    const std::string name = PhaseName(planned.role, planned.swept);
    for (PhaseTiming& phase : run.phases) {
      if (phase.name == name) return phase;
    }
    run.phases.push_back({name});
    return run.phases.back();
  };
  // The targets' positions the model predicts at `pulses` once the base is known.
  auto predict = [&](const arm::PulseWidths& pulses) {
    std::optional<std::vector<common::Vector3>> predicted;
    if (X_CB_known) {
      predicted.emplace();
      for (int k = 0; k < expected; ++k) {
        predicted->push_back(*arm::PredictTarget(model, *X_CB_known, pulses, static_cast<arm::Target>(k)));
      }
    }
    return predicted;
  };
  // The frames the next pose averages, from the averaged `frame` of `frames` frames just
  // taken: as many as its worst target's reported 1σ asks for to reach target_sigma_mm
  // (σ ∝ 1/√frames), within [min_frames_per_capture, frames_per_capture]; `frames` again
  // when a target is missing or not trusted (no σ to judge by).
  auto frames_next = [&](const tof::Frame& frame, int frames,
                         const std::optional<std::vector<common::Vector3>>& predicted) {
    // A frame without pixels or that is not an average (a test's fake) gives nothing to judge by.
    if (frame.pixel_count() == 0 || !frame.averaged()) return frames;
    const targets::FoundTargets& found = exposure_finder->Find(frame, predicted);
    if (!found.identification.identified()) return frames;
    const auto& of_name = found.identification.observation_of_name;
    double worst = 0;
    for (int k = 0; k < expected; ++k) {
      if (static_cast<std::size_t>(k) >= of_name.size() || of_name[k] < 0) return frames;
      const targets::FoundTarget& t = found.targets[static_cast<std::size_t>(of_name[k])];
      if (!t.trusted()) return frames;
      const double sigma_mm = t.observation.sigma_C.norm() * 1e3;
      if (!std::isfinite(sigma_mm)) return frames;
      worst = std::max(worst, sigma_mm);
    }
    const double ratio = worst / config.target_sigma_mm;
    const double wanted = std::ceil(frames * ratio * ratio);
    return static_cast<int>(std::clamp<double>(wanted, config.min_frames_per_capture, most_frames));
  };
  int next_frames = adaptive ? config.min_frames_per_capture : most_frames;
  auto visit = [&](const PlannedPose& planned) {
    PhaseTiming& timing = phase_of(planned);
    ++timing.poses;
    const int moves_before = commander.moves();
    const double move_s_before = commander.modelled_move_s();
    // Every joint from below, the same side for every point: an overshoot below and back on
    // every joint, not only on those that arrive from above (MoveTo), so that the pose does
    // not depend on how the arm got to the previous one (after a resumed session's replay
    // the live arm is not where the replayed commands left it).
    commander.Approach(planned.pulses);
    commander.Settle(config.settle_s);
    timing.moves += commander.moves() - moves_before;
    timing.move_s += commander.modelled_move_s() - move_s_before;
    timing.settle_s += config.settle_s;
    const std::optional<std::vector<common::Vector3>> predicted = predict(planned.pulses);
    std::optional<tof::Frame> captured;
    int frames = 0;
    std::string failure;
    for (int attempt = 0; attempt < 2 && !captured; ++attempt) {
      try {
        if (config.choose_integration_time) {
          const int exposure = targets::ChooseIntegrationTime(camera, *exposure_finder).frames;
          run.exposure_frames += exposure;
          timing.frames += exposure;
        }
        frames = planned.role == PoseRole::kProbe && config.ProbeFrames() > 0 ? config.ProbeFrames() : next_frames;
        timing.frames += frames;
        tof::Frame average = camera.CaptureAveraged(frames);
        if (adaptive) next_frames = frames_next(average, frames, predicted);
        captured = std::move(average);
      } catch (const std::runtime_error& e) {
        failure = e.what();
      }
    }
    timing.capture_s = timing.frames / config.real_frame_rate_hz;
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
    FoundPositions found = find_targets(frame, predicted);
    if (config.arm_shape && X_CB_known) {
      // The discs the arm's own parts partly hide by the current estimate: left out, whatever
      // their pixels (a disc 94 % visible can look whole).
      // `model` is the nominal arm with the estimated servo maps: the nominal workspace's table.
      std::vector<std::string> hidden_by;
      const std::vector<double> visible = targets::PredictDiscVisibility(
          model, *config.arm_shape, planned.pulses, *X_CB_known, config.visibility, &hidden_by);
      for (std::size_t k = 0; k < visible.size() && k < found.p_CT.size(); ++k) {
        if (!found.p_CT[k] || !(visible[k] < config.min_predicted_visible)) continue;
        found.p_CT[k].reset();
        found.covariance_CT[k].reset();
        char note[160];
        std::snprintf(note, sizeof note, "pose %d: %s %.0f %% visible (behind %s)", done + 1,
                      std::string(arm::TargetName(static_cast<arm::Target>(k))).c_str(), 100 * visible[k],
                      hidden_by[k].c_str());
        run.predicted_hidden.push_back(note);
      }
    }
    PoseObservation obs{planned.role,   planned.swept,          planned.pulses,
                        found.p_CT,     found.covariance_CT,    found.common_mode_range_variance};
    run.data.poses.push_back(obs);
    run.frames_per_pose.push_back(frames);
    run.frames += frames;
    ++done;
    if (progress) {
      int found = 0;
      for (int k = 0; k < expected; ++k) found += obs.p_CT[k].has_value();
      progress({done, total, planned.role, planned.swept, found, expected, {}, frames});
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

  // Refused after the probe (run.refusal set): nothing more moves.
  auto refused = [&]() -> ProcedureRun {
    commander.Stop();
    run.moves = commander.moves();
    run.controller_time_s = controller.Now() - start;
    for (const PhaseTiming& phase : run.phases) run.real_hardware_s += phase.total_s();
    run.min_integration_time_ms = run.max_integration_time_ms = std::numeric_limits<double>::quiet_NaN();
    return run;
  };

  // Probe: which base yaw turns the discs towards the camera?
  total += static_cast<int>(plan_size);
  for (const PlannedPose& p : probe) visit(p);
  if (!probe.empty()) {
    std::optional<BaseFrameEstimate> base = base_frame(PoseRole::kProbe);
    // The arm turned away: the rest of the base servo's range, until the targets show.
    std::vector<double> probed;
    for (const PlannedPose& p : probe) probed.push_back(p.pulses[0]);
    if (!base) {
      const std::vector<PlannedPose> wide = PlanWideProbe(nominal, config);
      total += static_cast<int>(wide.size());
      for (std::size_t i = 0; i < wide.size() && !base; ++i) {
        visit(wide[i]);
        probed.push_back(wide[i].pulses[0]);
        base = base_frame(PoseRole::kProbe);
        if (base) total -= static_cast<int>(wide.size() - i - 1);
      }
    }
    if (!base) {
      const arm::ServoMap& b = nominal.servo(Joint::kBase);
      std::sort(probed.begin(), probed.end());
      char range[96];
      std::snprintf(range, sizeof range, "%.0f-%.0f µs (%zu poses, every %.0f µs or closer)", probed.front(),
                    probed.back(), probed.size(), config.wide_probe_step_us);
      run.refusal = "no base pulse in the base servo's range [" + std::to_string(static_cast<int>(b.min_us)) + ", " +
                    std::to_string(static_cast<int>(b.max_us)) + "] µs shows the targets to the camera (probed " +
                    range + "; at least three poses must show the shoulder target): turn the arm on the table so "
                    "that the side carrying the discs faces the camera at a base pulse near 1500 µs (or move "
                    "the camera to that side), check that the whole arm is in the camera's view, and "
                    "calibrate again";
      return refused();
    }
    // The centre within the allowed shift and where the base rotation and its approach keep
    // inside the base servo's limits (a choice of plan, not a command).
    const arm::ServoMap& b = nominal.servo(Joint::kBase);
    const auto [lo, hi] = config.MinBaseRotationRange();
    const double facing = FacingBasePulse(base->X_CB, base->arm, 1e6);
    facing_us = facing;
    const double low = b.min_us + config.overshoot_us - lo, high = b.max_us - hi;
    const double centre = std::clamp(std::clamp(facing, kNeutralPulseUs - config.max_centre_shift_us,
                                                kNeutralPulseUs + config.max_centre_shift_us),
                                     low, high);
    run.base_centre_us = RoundPlanCentre(centre, low, high, config.centre_step_us);
    if (std::abs(run.base_centre_us - facing) > std::max(1.0, config.centre_step_us / 2 + 0.5)) {
      run.centre_note = "the discs face the camera best at base " + std::to_string(static_cast<int>(facing)) +
                        " µs, beyond where the base rotation fits in the base servo's range; the plan is centred "
                        "at " + std::to_string(static_cast<int>(run.base_centre_us)) +
                        " µs, where the camera sees the discs obliquely: turn the arm on the table towards that "
                        "side (or move the camera) for a better calibration";
    }
    X_CB_known = base->X_CB;
    model = base->arm;
  }
  std::vector<PlannedPose> main_plan;
  try {
    main_plan = PlanCalibration(nominal, config, run.base_centre_us, facing_us);
  } catch (const std::invalid_argument& e) {
    // The plan re-centred by the probe cannot be made (e.g. the designed base rotation has too
    // few poses facing the camera): refused before any move of it.
    run.refusal = e.what();
    return refused();
  }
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
  run.real_hardware_s = 0;
  for (const PhaseTiming& phase : run.phases) run.real_hardware_s += phase.total_s();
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
  if (!run.procedure.refusal.empty()) {
    run.estimate.accepted = false;
    run.estimate.refusals.insert(run.estimate.refusals.begin(), run.procedure.refusal);
  } else if (!run.estimate.accepted && !run.procedure.centre_note.empty()) {
    run.estimate.refusals.push_back(run.procedure.centre_note);
  }
  FillProcedureReport(run.procedure, procedure_config.MostFrames(), run.estimate.calibration.procedure);
  return run;
}

void FillProcedureReport(const ProcedureRun& run, int frames_per_capture, ProcedureReport& report) {
  report.moves = run.moves;
  report.captures = run.captures;
  report.frames_per_capture = frames_per_capture;
  report.frames = run.frames;
  report.real_hardware_s = run.real_hardware_s;
  report.phases_s.clear();
  for (const PhaseTiming& phase : run.phases) report.phases_s.push_back({phase.name, phase.total_s()});
}

}  // namespace tofarm::calib
