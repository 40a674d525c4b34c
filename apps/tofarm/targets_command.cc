// tofarm targets: find, centroid and name the retro-reflective targets of SR4000 frames
// (.dat files) or of the simulated rig (docs/targets.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/tofarm/arm_source.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/rig.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/targets/exposure.h"
#include "tofarm/targets/precise_capture.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"
#include "tofarm/tof/sr4000_file.h"

namespace tofarm::apps {
namespace {

struct TargetsFlags {
  std::vector<std::string> frames;
  std::string scene_file;
  bool scene = false;
  std::string pose;
  int average = 0;  // 0: 50 for the simulator
  double target_sigma_mm = 0;  // > 0: targets::CapturePrecise instead of `average` frames
  int max_frames = 400;
  bool json = false;
  double threshold = 0;  // 0: automatic
  std::string threshold_method = "far-above-background";
  std::string centroid_method = "plane-area";
  bool local_background = false;  // CentroidConfig::local_background
  bool one_background = false;    // CentroidConfig::two_surface_background off
  std::string arm_file;
  std::string calibration_file;
  long long seed = -1;
  std::string camera = "sim";  // another value: capture from a live SR4000 or a replay
  Sr4000Flags sr4000;
  std::string record;
};

// The targets' positions in C predicted by a calibration's arm model and X_CB for the pulse
// widths `pulses`, in arm::Target order (`count` entries: 3, or 4 with the tool disc).
std::vector<common::Vector3> PredictTargets(const ArmSource& source, const arm::PulseWidths& pulses,
                                            int count) {
  const arm::JointAngles q = arm::AnglesFromPulses(source.arm, pulses);
  const arm::ArmPoints p =
      arm::TransformPoints(*source.X_CB, arm::ForwardKinematics(source.arm.geometry, q));
  std::vector<common::Vector3> out = {p.shoulder_target, p.elbow_target, p.wrist_target};
  if (count == 4) {
    if (!p.tool_target) {
      throw std::invalid_argument(
          "targets: --calibration: the calibrated arm has no tool target, but the separations "
          "name four targets");
    }
    out.push_back(*p.tool_target);
  }
  return out;
}

targets::TargetSeparations SeparationsOf(const arm::ArmGeometry& g) {
  targets::TargetSeparations s;
  s.shoulder_elbow = g.shoulder_elbow;
  s.elbow_wrist = g.elbow_wrist;
  s.wrist_tool = g.tool_target;
  return s;
}

// Applies --pose to the scene's initial pulse widths, rejecting (never clamping) pulses
// outside a servo's range or joint limits.
void ApplyPose(const std::string& pose, sim::Scene& scene) {
  if (pose.empty()) return;
  if (!scene.arm.present) throw std::invalid_argument("targets: --pose: the scene has no arm");
  arm::PulseWidths pulses;
  try {
    pulses = arm::ParsePulseAssignments(pose, scene.arm.initial_pulses_us);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("targets: --pose: ") + e.what());
  }
  for (const arm::Joint j : arm::kAllJoints) {
    const arm::ServoMap& m = scene.arm.model.servo(j);
    const double p = pulses[static_cast<int>(j)];
    const double a = m.AngleDeg(p);
    if (p < m.min_us || p > m.max_us || a < m.min_angle_deg || a > m.max_angle_deg) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "targets: --pose: %s pulse %g µs (%g°) is outside the servo's [%g, %g] µs "
                    "or the joint's [%g, %g]°",
                    std::string(arm::JointName(j)).c_str(), p, a, m.min_us, m.max_us,
                    m.min_angle_deg, m.max_angle_deg);
      throw std::invalid_argument(buf);
    }
  }
  scene.arm.initial_pulses_us = pulses;
}

common::Json Vec(const common::Vector3& v, double scale) {
  return common::Json(common::Json::Array{v.x() * scale, v.y() * scale, v.z() * scale});
}

void Run(const TargetsFlags& flags, int& exit_code) {
  const bool simulated = flags.scene;
  const bool from_camera = flags.camera != "sim";
  if (int(simulated) + int(!flags.frames.empty()) + int(from_camera) != 1) {
    throw std::invalid_argument(
        "targets: give one of FRAME.dat files, --scene [FILE] or --camera sr4000:...|replay:DIR");
  }
  if (!flags.frames.empty() && flags.average != 0) {
    throw std::invalid_argument(
        "targets: --average applies to --scene and --camera; the given .dat frames are averaged together");
  }
  if (flags.target_sigma_mm > 0 && (!flags.frames.empty() || flags.average != 0)) {
    throw std::invalid_argument(
        "targets: --target-sigma-mm chooses the frames of a capture (--scene or --camera); not with --average or "
        ".dat frames");
  }
  if (flags.target_sigma_mm <= 0 && flags.max_frames != 400) {
    throw std::invalid_argument("targets: --max-frames applies to --target-sigma-mm");
  }
  if (!flags.frames.empty() && !flags.record.empty()) {
    throw std::invalid_argument("targets: --record applies to --scene and --camera (it records a capture)");
  }
  RigFlags rig_flags;
  rig_flags.camera = flags.camera;
  rig_flags.sr4000 = flags.sr4000;
  rig_flags.record = flags.record;
  rig_flags.scene_file = flags.scene_file;
  if (simulated && !flags.arm_file.empty()) {
    throw std::invalid_argument("targets: --arm applies to .dat frames; the scene has its arm");
  }
  if (!flags.arm_file.empty() && !flags.calibration_file.empty()) {
    throw std::invalid_argument("targets: give --arm or --calibration, not both");
  }
  if (!simulated && !flags.pose.empty() && flags.calibration_file.empty()) {
    throw std::invalid_argument(
        "targets: --pose with .dat frames needs --calibration FILE (to predict the targets)");
  }
  // A calibration predicts where each target is for the pose (identification uses it).
  std::optional<ArmSource> calibrated;
  if (!flags.calibration_file.empty()) {
    calibrated = LoadArmSource("targets", "", flags.calibration_file, "camera");
  }
  std::optional<arm::PulseWidths> pose_pulses;
  targets::TargetFinderConfig cfg;
  if (flags.threshold > 0) cfg.segmentation.threshold = flags.threshold;
  cfg.segmentation.method = targets::ThresholdMethodFromName(flags.threshold_method);
  cfg.centroid.method = targets::CentroidMethodFromName(flags.centroid_method);
  cfg.centroid.model_sigma_px = targets::CentroidConfig::kModelSigmaPx;
  cfg.centroid.local_background = flags.local_background;
  cfg.centroid.two_surface_background = !flags.one_background;

  std::optional<tof::CameraModel> camera;
  tof::Frame frame;
  std::vector<sim::TargetPoint> truth;
  std::optional<targets::ExposureResult> exposure;
  std::optional<targets::PreciseCaptureResult> precise;
  int averaged = 1;
  // --average frames, or with --target-sigma-mm as many as the least precise target needs.
  auto capture = [&](tof::Camera& cam, const targets::TargetFinderConfig& finder_config) {
    if (flags.target_sigma_mm <= 0) {
      averaged = flags.average > 0 ? flags.average : 50;
      return cam.CaptureAveraged(averaged);
    }
    targets::PreciseCaptureConfig pc;
    pc.target_sigma_mm = flags.target_sigma_mm;
    pc.max_frames = flags.max_frames;
    pc.probe_frames = std::min(pc.probe_frames, pc.max_frames);
    targets::TargetFinder precise_finder(cam.model(), finder_config);
    precise = targets::CapturePrecise(cam, precise_finder, pc);
    averaged = precise->frames;
    return std::move(precise->frame);
  };
  if (simulated) {
    sim::Scene scene = flags.scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(flags.scene_file);
    if (flags.seed >= 0) scene.seed = static_cast<std::uint64_t>(flags.seed);
    ApplyPose(flags.pose, scene);
    cfg.identification.separations = SeparationsOf(scene.arm.model.geometry);
    pose_pulses = scene.arm.initial_pulses_us;
    cfg.centroid.modulation_frequency_hz = scene.camera.model.modulation_frequency_hz;
    cfg.centroid.common_mode_range_sigma = scene.camera.sensor.range_jitter_mm * 1e-3;
    cfg.disc_diameter = scene.arm.model.geometry.target_diameter;
    const std::unique_ptr<Rig> rig = Rig::OpenCamera(rig_flags, "targets", [&] { return scene; });
    // The jitter the σ hold, so that a replay reports the same σ (and --target-sigma-mm
    // captures the same frames).
    char jitter[32];
    std::snprintf(jitter, sizeof jitter, "%.17g", cfg.centroid.common_mode_range_sigma);
    rig->Note("common_mode_range_sigma_m", jitter);
    rig->Note("local_background", flags.local_background ? "true" : "false");
    rig->Note("two_surface_background", cfg.centroid.two_surface_background ? "true" : "false");
    targets::TargetFinder exposure_finder(rig->camera()->model(), cfg);
    exposure = targets::ChooseIntegrationTime(*rig->camera(), exposure_finder);
    frame = capture(*rig->camera(), cfg);
    rig->Finish();
    camera.emplace(rig->camera()->model().config());
    truth = rig->simulation()->Truth().targets_C;
  } else {
    const arm::ArmModel arm = calibrated                ? calibrated->arm
                              : flags.arm_file.empty() ? arm::Al5dPreset()
                                                       : arm::LoadArmModel(flags.arm_file);
    cfg.identification.separations = SeparationsOf(arm.geometry);
    cfg.disc_diameter = arm.geometry.target_diameter;
    if (!flags.pose.empty()) {
      try {
        pose_pulses = arm::ParsePulseAssignments(flags.pose, arm::NeutralPulses());
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("targets: --pose: ") + e.what());
      }
    }
    if (from_camera) {
      const std::unique_ptr<Rig> rig = Rig::OpenCamera(rig_flags, "targets", [] { return sim::DefaultScene(); });
      if (const auto jitter = rig->Noted("common_mode_range_sigma_m")) {
        const std::optional<double> sigma = common::ParseWholeNumber(*jitter);
        if (!sigma || !(*sigma >= 0 && *sigma < 1)) {
          throw std::invalid_argument("targets: the session's invocation.common_mode_range_sigma_m \"" + *jitter +
                                      "\" is not a range in m in [0, 1)");
        }
        cfg.centroid.common_mode_range_sigma = *sigma;
      }
      // A recorded run's estimator: the replay finds what the run found.
      if (const std::optional<bool> local = rig->NotedFlag("local_background")) {
        if (flags.local_background && !*local) {
          throw std::invalid_argument("targets --local-background: the session was recorded without it; replay it "
                                      "without the flag");
        }
        cfg.centroid.local_background = *local;
        // A run recorded before the two-surface background (2026-12-25) notes nothing: one level.
        const bool two_surface = rig->NotedFlag("two_surface_background").value_or(false);
        if (flags.one_background && two_surface) {
          throw std::invalid_argument("targets --one-background: the session was recorded with the two-surface "
                                      "background; replay it without the flag");
        }
        cfg.centroid.two_surface_background = two_surface;
      }
      frame = capture(*rig->camera(), cfg);
      rig->Finish();
      camera.emplace(rig->camera()->model().config());
    } else {
      std::vector<tof::Frame> frames;
      for (const std::string& f : flags.frames) frames.push_back(tof::ReadSr4000File(f));
      frame = frames.size() == 1 ? frames.front() : tof::AverageFrames(frames);
      averaged = static_cast<int>(frames.size());
      camera.emplace(tof::Sr4000Config());
    }
  }

  std::optional<std::vector<common::Vector3>> predicted;
  if (calibrated && pose_pulses) {
    predicted = PredictTargets(*calibrated, *pose_pulses,
                               cfg.identification.separations.target_count());
  } else if (calibrated) {
    throw std::invalid_argument(
        "targets: --calibration needs the pose the frames show: --pose base=US,shoulder=US,...");
  }
  targets::TargetFinder finder(*camera, cfg);
  const targets::FoundTargets& found = finder.Find(frame, predicted);
  const targets::Identification& id = found.identification;

  // Errors against the simulator's truth, by name.
  auto truth_of = [&](const std::optional<arm::Target>& name) -> std::optional<common::Vector3> {
    if (!name) return std::nullopt;
    for (const auto& t : truth) {
      if (t.target == *name) return t.p_C;
    }
    return std::nullopt;
  };
  double worst_error = 0;
  int with_truth = 0;
  for (const auto& t : found.targets) {
    if (const auto p = truth_of(t.name); p && t.trusted()) {
      worst_error = std::max(worst_error, (t.observation.p_C - *p).norm());
      ++with_truth;
    }
  }
  const bool all_named = id.identified();

  if (flags.json) {
    common::Json out = common::Json::MakeArray();
    for (const auto& t : found.targets) {
      const targets::TargetObservation& o = t.observation;
      common::Json obj = common::Json::MakeObject();
      obj.Set("name", t.name ? common::Json(std::string(arm::TargetName(*t.name))) : common::Json());
      obj.Set("pixel", common::Json(common::Json::Array{o.pixel.x(), o.pixel.y()}));
      obj.Set("p_C_mm", Vec(o.p_C, 1e3));
      obj.Set("pixels", o.pixels);
      obj.Set("nan_pixels", o.nan_pixels);
      obj.Set("sigma_mm", Vec(o.sigma_C, 1e3));
      obj.Set("trusted", t.trusted());
      if (!t.doubt.empty()) obj.Set("doubt", t.doubt);
      if (const auto p = truth_of(t.name)) {
        obj.Set("truth_p_C_mm", Vec(*p, 1e3));
        obj.Set("error_mm", (o.p_C - *p).norm() * 1e3);
      }
      out.Push(std::move(obj));
    }
    std::cout << out.Dump(2) << "\n";
  } else {
    std::printf("%s: %zu target(s) of %d component(s), amplitude threshold %.1f, %d frame%s "
                "averaged, centroid %s%s%s\n",
                simulated     ? (flags.scene_file.empty() ? "default scene" : flags.scene_file.c_str())
                : from_camera ? flags.camera.c_str()
                              : flags.frames.front().c_str(),
                found.targets.size(), found.components, found.threshold, averaged,
                averaged == 1 ? "" : "s", flags.centroid_method.c_str(),
                cfg.centroid.local_background ? " with the local background" : "",
                cfg.centroid.two_surface_background ? "" : ", one background level for the rim");
    if (exposure) {
      std::printf("integration time %.1f ms, chosen in %d frame%s (%s)%s%s\n", exposure->integration_time_ms,
                  exposure->frames, exposure->frames == 1 ? "" : "s", exposure->log.c_str(),
                  exposure->problem.empty() ? "" : ": ", exposure->problem.c_str());
    }
    if (precise) {
      std::printf("frames for %.3f mm along the view ray: %d after a first %d (its least precise target %.3f mm; "
                  "now %.3f mm)%s%s\n",
                  flags.target_sigma_mm, precise->frames, precise->frames_captured == precise->frames
                                                              ? precise->frames
                                                              : precise->frames_captured - precise->frames,
                  precise->probe_sigma_mm, precise->sigma_mm, precise->problem.empty() ? "" : ": ",
                  precise->problem.c_str());
    }
    if (all_named) {
      std::printf("identified: RMS separation error %.2f mm", id.rms_separation_error * 1e3);
      if (std::isfinite(id.runner_up_rms_separation_error)) {
        std::printf(" (runner-up %.2f mm)", id.runner_up_rms_separation_error * 1e3);
      } else {
        std::printf(" (no other assignment within the tolerance)");
      }
      if (predicted) {
        std::printf("; RMS distance to the calibration's predictions %.2f mm",
                    id.rms_prediction_error * 1e3);
      }
      std::printf("\n");
    } else {
      std::printf("not identified: %s\n", id.reason.c_str());
    }
    std::printf("%-8s %8s %8s %9s %9s %9s %6s %4s %7s %7s %7s%s\n", "name", "u_px", "v_px",
                "x_mm", "y_mm", "z_mm", "pixels", "nan", "sx_mm", "sy_mm", "sz_mm",
                truth.empty() ? "" : "  error_mm");
    for (const auto& t : found.targets) {
      const targets::TargetObservation& o = t.observation;
      std::printf("%-8s %8.3f %8.3f %9.3f %9.3f %9.3f %6d %4d %7.3f %7.3f %7.3f",
                  t.name ? std::string(arm::TargetName(*t.name)).c_str() : "-", o.pixel.x(),
                  o.pixel.y(), o.p_C.x() * 1e3, o.p_C.y() * 1e3, o.p_C.z() * 1e3, o.pixels,
                  o.nan_pixels, o.sigma_C.x() * 1e3, o.sigma_C.y() * 1e3, o.sigma_C.z() * 1e3);
      if (const auto p = truth_of(t.name)) std::printf("  %8.3f", (o.p_C - *p).norm() * 1e3);
      if (!t.doubt.empty()) std::printf("  not trusted: %s", t.doubt.c_str());
      std::printf("\n");
    }
    if (!truth.empty()) {
      const bool every = all_named && with_truth == static_cast<int>(truth.size());
      std::printf("truth: %d of %zu discs named; largest error %.3f mm (accuracy bar 0.3 mm: %s)\n",
                  with_truth, truth.size(), worst_error * 1e3,
                  every && worst_error <= 0.3e-3 ? "pass" : "FAIL");
    }
  }
  exit_code = all_named ? kExitOk : kExitNoAnswer;
}

}  // namespace

void AddTargetsCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<TargetsFlags>();
  CLI::App* cmd = app.add_subcommand(
      "targets",
      "Find, centroid and name the retro-reflective targets (shoulder, elbow, wrist, tool) of "
      "SR4000 .dat frames (averaged together), of the simulated rig or of a live SR4000 (--camera)");
  cmd->add_option("frames", flags->frames, "SwissRangerViewer .dat frames");
  CLI::Option* scene =
      cmd->add_option("--scene", flags->scene_file,
                      "Simulate: the scene YAML file (docs/scene.md); no value: the embedded "
                      "default scene. Prints the errors against the simulator's truth")
          ->expected(0, 1);
  cmd->add_option("--pose", flags->pose,
                  "Pulse widths, e.g. base=1500,shoulder=1400: with --scene the pose to simulate "
                  "(joints not named keep the scene's initial_us); with .dat frames and "
                  "--calibration the pose they show (joints not named: 1500)");
  cmd->add_option("--average", flags->average, "With --scene: frames averaged (default 50)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--target-sigma-mm", flags->target_sigma_mm,
                  "With --scene or --camera: average until every named target's 1 sigma along its view ray is at "
                  "most this (a first 20 frames, then as many as the least precise target needs; docs/targets.md)")
      ->check(CLI::Range(0.001, 100.0));
  cmd->add_option("--max-frames", flags->max_frames, "With --target-sigma-mm: the most frames averaged (default 400)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--json", flags->json,
                "Print a JSON array of {name, pixel, p_C_mm, pixels, nan_pixels, sigma_mm}");
  cmd->add_option("--threshold", flags->threshold, "Amplitude threshold (default: automatic)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threshold-method", flags->threshold_method,
                  "Automatic threshold: far-above-background or otsu-log")
      ->capture_default_str();
  cmd->add_option("--centroid", flags->centroid_method,
                  "3D estimator: plane-area, ray-plane, filled-eq6 or eq6 (the paper's Eq. 6)")
      ->capture_default_str();
  cmd->add_flag("--local-background", flags->local_background,
                "plane-area: each edge pixel's background from the pixels two out beside it, not the ring's median "
                "(docs/targets.md; off by default: it moves the calibration's wrist)");
  cmd->add_flag("--one-background", flags->one_background,
                "plane-area: one background level for a disc's rim pixels, as before 2026-12-25, instead of "
                "solving each as a mix of the disc and the near and far surfaces of its ring (docs/targets.md)");
  cmd->add_option("--arm", flags->arm_file,
                  "With .dat frames: arm YAML giving the target separations (default AL5D)");
  cmd->add_option("--calibration", flags->calibration_file,
                  "Calibration YAML (tofarm calibrate): its arm gives the separations and, with "
                  "the pose, each target's predicted position, which identification uses");
  cmd->add_option("--seed", flags->seed, "With --scene: random seed (overrides the scene's)");
  AddCameraOptions(cmd, flags->camera, flags->sr4000);
  AddRecordOption(cmd, flags->record);
  cmd->callback([flags, scene, &exit_code]() {
    flags->scene = scene->count() > 0;
    Run(*flags, exit_code);
  });
}

}  // namespace tofarm::apps
