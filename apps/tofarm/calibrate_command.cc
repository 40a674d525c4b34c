// tofarm calibrate: run the calibration procedure (docs/calibration.md) on the simulated rig
// and write the calibration file, or refuse it with the reasons.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "apps/tofarm/camera_source.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/rig.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/json.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::apps {
namespace {

using common::Json;

struct CalibrateFlags {
  RigFlags rig;
  std::string camera = "sim";
  Sr4000Flags sr4000;
  std::string arm_file;
  std::optional<std::uint64_t> seed;
  std::string out = "calibration.yaml";
  bool json = false;
  bool quiet = false;
};

using common::NowIso8601;

const char* RoleName(calib::PoseRole role) {
  switch (role) {
    case calib::PoseRole::kProbe:
      return "probe";
    case calib::PoseRole::kBase:
      return "base rotation";
    case calib::PoseRole::kSweep:
      return "sweep";
    case calib::PoseRole::kValidation:
      return "validation";
  }
  return "?";
}

Json ServoJson(arm::Joint joint, const arm::ServoMap& map, const calib::ServoCalibration& q) {
  Json rejected = Json::MakeArray();
  for (const calib::RejectedPoint& p : q.rejected) {
    rejected.Push(Json::MakeObject()
                      .Set("pulse_us", p.pulse_us)
                      .Set("residual_deg", p.residual_deg)
                      .Set("reason", p.reason));
  }
  return Json::MakeObject()
      .Set("joint", std::string(arm::JointName(joint)))
      .Set("calibrated", q.calibrated)
      .Set("gain_deg_per_us", map.gain_deg_per_us)
      .Set("offset_deg", map.offset_deg)
      .Set("gain_sigma_deg_per_us", q.gain_sigma_deg_per_us)
      .Set("offset_sigma_deg", q.offset_sigma_deg)
      .Set("r2", q.r2)
      .Set("residual_rms_deg", q.residual_rms_deg)
      .Set("points_used", q.points_used)
      .Set("rejected", rejected);
}

void PrintSummary(const calib::CalibrationRun& run, const CalibrateFlags& flags, double wall_s) {
  const calib::Calibration& c = run.estimate.calibration;
  std::printf("%-9s %-10s %16s %12s %10s %9s %9s\n", "servo", "status", "gain deg/us", "offset deg",
              "r2", "rms deg", "rejected");
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    const auto joint = static_cast<arm::Joint>(j);
    const calib::ServoCalibration& q = c.servos[j];
    const arm::ServoMap& m = c.arm.servos[j];
    if (!q.calibrated) {
      std::printf("%-9s %-10s %16.5f %12.3f   (kept at its nominal map: %s)\n",
                  std::string(arm::JointName(joint)).c_str(), "nominal", m.gain_deg_per_us,
                  m.offset_deg,
                  c.arm.geometry.tool_target ? "its sweep failed"
                                             : "no tool target, the wrist cannot be seen to turn");
      continue;
    }
    std::printf("%-9s %-10s %9.5f+-%.5f %7.3f+-%.3f %10.6f %9.3f %9zu\n",
                std::string(arm::JointName(joint)).c_str(), "calibrated", m.gain_deg_per_us,
                q.gain_sigma_deg_per_us, m.offset_deg, q.offset_sigma_deg, q.r2, q.residual_rms_deg,
                q.rejected.size());
    for (const calib::RejectedPoint& p : q.rejected) {
      std::printf("          rejected %.0f us: %s\n", p.pulse_us, p.reason.c_str());
    }
  }
  std::printf("base point in C: [%.2f, %.2f, %.2f] mm (1 sigma [%.2f, %.2f, %.2f] mm)\n",
              c.X_CB.translation().x() * 1e3, c.X_CB.translation().y() * 1e3,
              c.X_CB.translation().z() * 1e3, c.X_CB_translation_sigma_mm.x(),
              c.X_CB_translation_sigma_mm.y(), c.X_CB_translation_sigma_mm.z());
  std::printf("refinement: %s after %d iterations, cost %.4g -> %.4g, residual RMS %.3f mm, max %.3f mm over %d targets\n",
              c.refinement.converged ? "converged" : "NOT converged", c.refinement.iterations,
              c.refinement.initial_cost, c.refinement.final_cost, c.refinement.residual_rms_mm,
              c.refinement.residual_max_mm, c.refinement.observations);
  std::printf("validation: RMS %.3f mm, max %.3f mm over %d held-out poses\n", c.validation_rms_mm,
              c.validation_max_mm, c.validation_poses);
  std::printf("procedure: %d moves, %d captures of %d frames, %d poses missing a target; "
              "%.0f s on real hardware (1 s a move, 30 frames/s), %.0f s simulated, %.1f s wall\n",
              c.procedure.moves, c.procedure.captures, c.procedure.frames_per_capture,
              c.procedure.poses_missing_targets, c.procedure.real_hardware_s,
              run.procedure.controller_time_s, wall_s);
  if (std::isfinite(run.procedure.min_integration_time_ms)) {
    std::printf("integration time %.1f-%.1f ms, chosen before each capture (%d frames)\n",
                run.procedure.min_integration_time_ms, run.procedure.max_integration_time_ms,
                run.procedure.exposure_frames);
  }
  if (run.estimate.accepted) {
    std::printf("calibration accepted, written to %s\n", flags.out.c_str());
  } else {
    std::printf("calibration REFUSED (nothing written to %s):\n", flags.out.c_str());
    for (const std::string& why : run.estimate.refusals) std::printf("  - %s\n", why.c_str());
  }
}

void Run(const CalibrateFlags& flags, int& exit_code) {
  const CameraSpec camera = ParseCameraSpec(flags.camera);
  RequireAvailable(camera, "calibrate");
  // Checked before anything is opened: nothing reaches a board the calibration cannot watch.
  if (!flags.rig.port.empty() && !camera.live()) {
    throw std::invalid_argument("calibrate --port needs a camera: --camera sr4000:eth:ADDRESS or "
                                "sr4000:usb[:SERIAL]; the simulated camera cannot see a real arm. Nothing "
                                "was sent to " + flags.rig.port);
  }
  if (flags.rig.port.empty() && camera.live()) {
    throw std::invalid_argument("calibrate --camera " + camera.text +
                                " needs the real arm it sees: --port DEVICE (the simulated arm is not in "
                                "front of a real camera)");
  }
  const auto start = std::chrono::steady_clock::now();
  const bool show_progress = !flags.quiet && !flags.json;
  calib::ProgressFn progress;
  if (show_progress) {
    progress = [](const calib::ProcedureProgress& p) {
      std::fprintf(stderr, "\rpose %d/%d captured (%s%s%s, %d/%d targets)   ", p.pose, p.total,
                   RoleName(p.role), p.role == calib::PoseRole::kSweep ? " " : "",
                   p.role == calib::PoseRole::kSweep ? std::string(arm::JointName(p.swept)).c_str() : "",
                   p.targets_found, p.targets_expected);
      if (p.pose == p.total) std::fprintf(stderr, "\n");
    };
  }
  // The nominal arm is what the user knows about their arm (the preset or --arm), never the
  // simulator's truth.
  const arm::ArmModel nominal = flags.arm_file.empty() ? arm::Al5dPreset() : arm::LoadArmModel(flags.arm_file);
  calib::CalibrationRun run;
  std::string source;
  if (camera.live()) {
    // The camera first: a camera that cannot be opened sends nothing to the board.
    const std::unique_ptr<tof::MesaSrCamera> sr4000 = OpenSr4000(camera, flags.sr4000);
    const std::unique_ptr<Rig> rig = Rig::Open(flags.rig, nominal);
    const calib::FindTargetsFn find = calib::MakeTargetFinder(sr4000->model(), nominal);
    run = calib::Calibrate(rig->controller(), *sr4000, nominal, find, {}, {}, progress);
    source = rig->description() + ", " + sr4000->description();
  } else {
    const std::string& scene_file = flags.rig.scene_file;
    sim::Scene scene = scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(scene_file);
    if (flags.seed) scene.seed = *flags.seed;
    sim::Simulation simulation(scene);
    run = studies::CalibrateInSimulation(simulation, nominal, {}, {}, progress);
    source = "simulator: " + (scene_file.empty() ? std::string("embedded default scene") : scene_file) +
             ", seed " + std::to_string(scene.seed);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  calib::Calibration& c = run.estimate.calibration;
  c.created = NowIso8601();
  c.source = source;
  if (run.estimate.accepted) calib::SaveCalibration(c, flags.out);
  exit_code = run.estimate.accepted ? kExitOk : kExitNoAnswer;

  if (!flags.json) {
    PrintSummary(run, flags, wall_s);
    return;
  }
  Json servos = Json::MakeArray();
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    servos.Push(ServoJson(static_cast<arm::Joint>(j), c.arm.servos[j], c.servos[j]));
  }
  Json refusals = Json::MakeArray();
  for (const std::string& why : run.estimate.refusals) refusals.Push(why);
  Json out = Json::MakeObject();
  out.Set("tofarm_version", c.tofarm_version)
      .Set("accepted", run.estimate.accepted)
      .Set("refusals", refusals)
      .Set("output", run.estimate.accepted ? Json(flags.out) : Json(nullptr))
      .Set("servos", servos)
      .Set("base_point_mm", Json(Json::Array{c.X_CB.translation().x() * 1e3, c.X_CB.translation().y() * 1e3,
                                             c.X_CB.translation().z() * 1e3}))
      .Set("refinement", Json::MakeObject()
                             .Set("converged", c.refinement.converged)
                             .Set("iterations", c.refinement.iterations)
                             .Set("initial_cost", c.refinement.initial_cost)
                             .Set("final_cost", c.refinement.final_cost)
                             .Set("residual_rms_mm", c.refinement.residual_rms_mm)
                             .Set("residual_max_mm", c.refinement.residual_max_mm))
      .Set("validation", Json::MakeObject()
                             .Set("rms_mm", c.validation_rms_mm)
                             .Set("max_mm", c.validation_max_mm)
                             .Set("poses", c.validation_poses))
      .Set("procedure", Json::MakeObject()
                            .Set("moves", c.procedure.moves)
                            .Set("captures", c.procedure.captures)
                            .Set("frames_per_capture", c.procedure.frames_per_capture)
                            .Set("poses_missing_targets", c.procedure.poses_missing_targets)
                            .Set("real_hardware_s", c.procedure.real_hardware_s)
                            .Set("simulated_s", run.procedure.controller_time_s)
                            .Set("wall_s", wall_s));
  std::cout << out.Dump(2) << "\n";
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Calibrate the simulated rig: base rotation, servo sweeps, joint refinement, validation "
      "(docs/calibration.md). Exit 3 when the calibration is refused (nothing is written).");
  AddRigOptions(sub, flags->rig);
  AddCameraOptions(sub, flags->camera, flags->sr4000);
  sub->add_option("--arm", flags->arm_file,
                  "Nominal arm file (docs/arm.md) the calibration starts from: its geometry, "
                  "channels, limits and workspace; omitted: the AL5D preset")
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", flags->seed, "Override the scene's seed (sensor noise)");
  sub->add_option("--out", flags->out, "Calibration file to write (atomically)")
      ->capture_default_str();
  sub->add_flag("--json", flags->json, "Print the summary as JSON on stdout (no progress display)");
  sub->add_flag("--quiet", flags->quiet, "No progress display");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
