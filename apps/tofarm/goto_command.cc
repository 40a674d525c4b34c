// tofarm goto: move the tool centre point to a point in camera (or base) coordinates, with
// closed-loop correction by the camera (docs/motion.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/tofarm/camera_source.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/predict_visibility.h"
#include "apps/tofarm/rig.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/common/json.h"
#include "tofarm/common/units.h"
#include "tofarm/motion/goto.h"

namespace tofarm::apps {
namespace {

using common::Json;
using common::Vector3;

struct GotoFlags {
  std::string calibration_file;
  std::vector<double> target_mm;
  std::string frame = "camera";
  std::optional<double> pitch_deg;
  RigFlags rig;
  int correct = 2;
  double move_time_s = 1.0;
  bool json = false;
  bool predict_visibility = false;  ///< --predict-visibility (motion::GotoConfig::arm_shape)
};

void Run(const GotoFlags& flags, int& exit_code) {
  for (const double v : flags.target_mm) {
    if (!std::isfinite(v)) throw std::invalid_argument("goto: --target-mm: expected three finite numbers");
  }
  if (flags.pitch_deg && !std::isfinite(*flags.pitch_deg)) {
    throw std::invalid_argument("goto: --pitch-deg: expected a finite number");
  }
  const calib::Calibration c = calib::LoadCalibration(flags.calibration_file);
  const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
  const Vector3 target(common::MmToM(flags.target_mm[0]), common::MmToM(flags.target_mm[1]),
                       common::MmToM(flags.target_mm[2]));
  const bool camera_frame = flags.frame == "camera";
  const Vector3 p_CE = camera_frame ? target : cal.X_CB * target;
  const common::RigidTransform X_out_C = camera_frame ? common::RigidTransform::Identity() : cal.X_CB.inverse();

  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<Rig> rig = Rig::Open(flags.rig, cal.arm, "goto");
  control::CommanderConfig commander_config;
  commander_config.approach_us = calib::ProcedureConfig{}.overshoot_us;  // the calibration's side
  commander_config.move_time_s = flags.move_time_s;
  control::JointCommander commander(rig->controller(), cal.arm, commander_config);
  motion::GotoConfig config;
  config.correction_rounds = flags.correct;
  config.two_surface_background = rig->TwoSurfaceBackground(config.two_surface_background);
  // --predict-visibility, or a replayed session's own setting.
  const std::optional<VisibilitySetting> visibility =
      VisibilityOnRig(*rig, flags.rig, flags.predict_visibility, "goto", config.min_predicted_visible);
  ApplyVisibility(visibility, cal.arm, config);
  std::optional<double> pitch;
  if (flags.pitch_deg) pitch = common::DegToRad(*flags.pitch_deg);
  motion::GotoResult r;
  try {
    r = motion::Goto(commander, rig->camera(), cal, p_CE, pitch, config);
  } catch (...) {
    commander.Stop();
    throw;
  }
  rig->Finish();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  exit_code = r.reachable ? kExitOk : kExitNoAnswer;
  std::optional<Vector3> truth_C;
  if (rig->simulation() && r.reachable) truth_C = rig->simulation()->Truth().tcp_C;

  if (flags.json) {
    Json iterations = Json::MakeArray();
    for (const motion::GotoIteration& it : r.iterations) {
      iterations.Push(Json::MakeObject()
                          .Set("pulse_us", PulseJson(it.pulses))
                          .Set("goal_mm", PointJsonMm(X_out_C * it.goal_C))
                          .Set("measured_tcp_mm", it.measured_tcp_C ? PointJsonMm(X_out_C * *it.measured_tcp_C) : Json())
                          .Set("correction_mm", it.correction ? Json(*it.correction * 1e3) : Json())
                          .Set("applied", &it != &r.iterations.back())
                          .Set("note", it.note.empty() ? Json() : Json(it.note)));
    }
    Json out = Json::MakeObject();
    out.Set("reachable", r.reachable)
        .Set("reason", r.reachable ? Json() : Json(r.reason))
        .Set("frame", flags.frame)
        .Set("target_mm", PointJsonMm(target))
        .Set("pitch_deg", r.reachable ? Json(common::RadToDeg(r.pitch)) : Json())
        .Set("pulse_us", r.reachable ? PulseJson(r.pulses) : Json())
        .Set("iterations", iterations)
        .Set("predicted_tcp_mm", r.reachable ? PointJsonMm(X_out_C * r.predicted_tcp_C) : Json())
        .Set("moves", r.moves)
        .Set("captures", r.captures)
        .Set("real_hardware_s", r.real_hardware_s)
        .Set("wall_s", wall_s)
        .Set("rig", rig->description())
        .Set("predicted_visibility", visibility ? Json(std::string(arm::ShapeKindName(visibility->shape))) : Json())
        .Set("note", r.note.empty() ? Json() : Json(r.note));
    if (truth_C) {
      out.Set("truth_tcp_C_mm", PointJsonMm(*truth_C)).Set("landed_error_mm", (*truth_C - p_CE).norm() * 1e3);
    }
    std::cout << out.Dump(2) << "\n";
    return;
  }
  if (!r.reachable) {
    std::printf("goto: not moved: %s\n", r.reason.c_str());
    return;
  }
  std::printf("target %.2f %.2f %.2f mm in the %s frame, pitch %.1f°, %s\n", flags.target_mm[0],
              flags.target_mm[1], flags.target_mm[2], flags.frame.c_str(), common::RadToDeg(r.pitch),
              rig->description().c_str());
  for (std::size_t i = 0; i < r.iterations.size(); ++i) {
    const motion::GotoIteration& it = r.iterations[i];
    std::printf("  pose %zu: ", i + 1);
    for (const arm::Joint j : arm::kAllJoints) {
      std::printf("%s=%.0f ", std::string(arm::JointName(j)).c_str(), it.pulses[static_cast<int>(j)]);
    }
    if (it.correction) {
      std::printf(" measured tool target off by %.3f mm (counts above %.3f mm)", *it.correction * 1e3,
                  it.significant.value_or(0) * 1e3);
    } else if (!it.note.empty()) {
      std::printf(" (%s)", it.note.c_str());
    }
    std::printf("\n");
  }
  if (!r.note.empty()) std::printf("note: %s\n", r.note.c_str());
  PrintToolDiscVisibility(visibility, rig->replaying());
  if (truth_C) {
    std::printf("landed %.3f mm from the target (simulator's truth)\n", (*truth_C - p_CE).norm() * 1e3);
  }
  if (std::isfinite(r.integration_time_ms)) std::printf("integration time %.1f ms\n", r.integration_time_ms);
  std::printf("%d moves, %d captures: %.1f s on real hardware (1 s a move, 50 frames at 30 frames/s), %.2f s wall\n",
              r.moves, r.captures, r.real_hardware_s, wall_s);
}

}  // namespace

void AddGotoCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<GotoFlags>();
  CLI::App* sub = app.add_subcommand(
      "goto",
      "Move the tool centre point to a point (camera frame by default) through the calibration, "
      "approaching from the calibrated side, then correct with the camera (docs/motion.md). "
      "Exit 3, with nothing moved, for an unreachable or unsafe target.");
  sub->add_option("--calibration", flags->calibration_file, "Calibration file (tofarm calibrate)")
      ->required();
  sub->add_option("--target-mm", flags->target_mm, "X Y Z of the tool centre point, mm")
      ->required()
      ->expected(3);
  sub->add_option("--frame", flags->frame, "Frame of --target-mm and of the output: camera or base")
      ->capture_default_str()
      ->check(CLI::IsMember({"camera", "base"}));
  sub->add_option("--pitch-deg", flags->pitch_deg,
                  "Gripper pitch above the base's horizontal plane (-90: pointing down); default: the "
                  "first reachable of 0, -5, +5, ... ±90");
  AddCapturingRigOptions(sub, flags->rig);
  sub->add_option("--correct", flags->correct, "Correction rounds with the camera (0: open loop)")
      ->capture_default_str()
      ->check(CLI::Range(0, 20));
  sub->add_option("--move-time-s", flags->move_time_s, "Duration of each move (the SSC-32's T), s")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 65.535));
  sub->add_flag("--json", flags->json, "Print the result as JSON");
  sub->add_flag("--predict-visibility", flags->predict_visibility,
                "Do not correct from a tool disc that the arm's own shape (the AL5D's; a simulated arm: the scene's) "
                "is predicted by the calibration to hide partly (docs/targets.md, \"What the pose predicts\"); a "
                "recorded session keeps the setting for its replay");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
