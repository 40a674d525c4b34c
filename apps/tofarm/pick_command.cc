// tofarm pick: find a new object against the range background and pick it up, or, with
// --naive, the paper's control (docs/objects.md).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/tofarm/command_line.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/object_report.h"
#include "apps/tofarm/predict_visibility.h"
#include "apps/tofarm/progress_line.h"
#include "apps/tofarm/rig.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/version.h"
#include "tofarm/motion/pick.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/report/results.h"

namespace tofarm::apps {
namespace {

using common::Json;
using common::Vector3;

struct PickFlags {
  std::string calibration_file;
  std::string background_file;
  RigFlags rig;
  std::string object;
  bool naive = false;
  int frames = 50;
  bool json = false;
  std::string results;
  bool quiet = false;
  bool predict_visibility = false;  ///< --predict-visibility (the goto's motion::GotoConfig::arm_shape)
};

void Run(const PickFlags& flags, int& exit_code) {
  const calib::Calibration c = calib::LoadCalibration(flags.calibration_file);
  const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
  const objects::BackgroundModel background = objects::LoadBackground(flags.background_file);
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<Rig> rig = Rig::Open(flags.rig, cal.arm, "pick");
  if (!rig->camera()) {
    throw std::runtime_error("pick: needs a camera to find the object: with --port, a live one (--camera "
                             "sr4000:eth:ADDRESS or sr4000:usb[:SERIAL])");
  }
  sim::Simulation* simulation = rig->simulation();
  motion::PickConfig config;
  if (simulation) {
    const sim::SceneGripper& g = simulation->scene().arm.gripper;
    config.gripper = {g.open_us, g.closed_us, g.max_opening};
  }
  // The gripper the pick was planned for, so that a replay plans the same moves.
  auto& gripper = config.gripper;
  for (auto [key, value] : {std::pair{"gripper_open_us", &gripper.open_us}, std::pair{"gripper_closed_us", &gripper.closed_us},
                            std::pair{"gripper_max_opening_m", &gripper.max_opening}}) {
    if (const auto noted = rig->Noted(key)) {
      const std::optional<double> v = common::ParseWholeNumber(*noted);
      if (!v || !std::isfinite(*v)) {
        throw std::invalid_argument(std::string("pick: the replayed session's manifest.json: invocation.") + key +
                                    ": '" + *noted + "' is not a finite number");
      }
      *value = *v;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", *value);
    rig->Note(key, buf);
  }
  // --predict-visibility, or a replayed session's own setting: the goto to the stand-off
  // corrects only from a tool disc the arm's shape is not predicted to hide.
  const std::optional<VisibilitySetting> visibility =
      VisibilityOnRig(*rig, flags.rig, flags.predict_visibility, "pick", config.goto_config.min_predicted_visible);
  ApplyVisibility(visibility, cal.arm, config.goto_config);
  config.goto_config.two_surface_background = rig->TwoSurfaceBackground(config.goto_config.two_surface_background);
  ProgressLine progress("pick", ProgressLine::ModeFor(flags.quiet || flags.json, stderr));
  progress.Update("finding the object", 0, 0);
  rig->controller().Sleep(0.5);  // the dynamic objects come to rest
  const objects::ArmVolume arm_volume(cal.arm, cal.X_CB, rig->rest_pulses());
  tof::Frame scene;
  const objects::FindResult found = objects::CaptureAndFind(*rig->camera(), background, flags.frames,
                                                            flags.background_file, {}, &arm_volume, &scene);
  if (!found.reason.empty()) throw std::runtime_error(flags.background_file + ": " + found.reason);

  const objects::FoundObject* target = nullptr;
  for (const objects::FoundObject& o : found.objects) {
    if (flags.object.empty() || o.name == flags.object) {
      target = &o;
      break;
    }
  }
  Json out = Json::MakeObject();
  // --results FILE: the outcome beside the scene, its mask and the objects' location (`tofarm report`).
  const std::string source = rig->description();
  auto write_results = [&] {
    if (flags.results.empty()) return;
    const Json file = Json::MakeObject()
                          .Set("format", report::kPickResultsFormat)
                          .Set("provenance", Json::MakeObject()
                                                 .Set("tofarm_version", common::kVersion)
                                                 .Set("created", common::NowIso8601())
                                                 .Set("source", source)
                                                 .Set("command_line", CommandLine()))
                          .Set("result", out)
                          .Set("capture", report::PickCaptureJson(scene, rig->camera()->model(), found));
    common::WriteFileAtomically(flags.results, file.Dump(1) + "\n");
  };
  auto finish = [&](const std::string& reason) {
    rig->Finish();
    progress.Finish();
    exit_code = kExitNoAnswer;
    out.Set("found", target != nullptr).Set("grasped", false).Set("reason", reason);
    write_results();
    if (flags.json) {
      std::cout << out.Dump(2) << "\n";
    } else {
      std::printf("pick: nothing moved: %s\n", reason.c_str());
    }
  };
  if (!target) {
    finish(found.objects.empty() ? found.NoObjectReason() : "no object named " + flags.object + " (found " +
                                                         std::to_string(found.objects.size()) + ")");
    return;
  }
  const std::optional<ObjectTruth> truth = NearestTruth(simulation, target->estimate.axis_C);
  out.Set("object", ObjectJson(*target, cal.X_CB.inverse(), truth));
  if (target->touches_arm()) {
    finish(target->name + " touches the arm (" + std::to_string(target->pixels_touching_arm) +
           " of its pixels within " + std::to_string(static_cast<int>(arm_volume.config().touch_distance * 1e3)) +
           " mm of it): a pick would collide; move it away from the arm");
    return;
  }

  motion::PickObject object;
  object.axis_C = target->estimate.axis_C;
  object.surface_C = target->estimate.surface_C;
  object.up_C = target->estimate.table.normal_C;
  object.width = target->estimate.width;
  object.height = target->estimate.height;

  control::CommanderConfig commander_config;
  commander_config.approach_us = calib::ProcedureConfig{}.overshoot_us;
  control::JointCommander commander(rig->controller(), cal.arm, commander_config);

  auto object_W = [&]() -> std::optional<Vector3> {
    if (!simulation || !truth) return std::nullopt;
    return simulation->Truth().objects[static_cast<std::size_t>(truth->index)].state.X_WO.translation();
  };
  const std::optional<Vector3> start_W = object_W();
  std::optional<double> pushed;
  const motion::PickMode mode = flags.naive ? motion::PickMode::kNaive : motion::PickMode::kGrasp;
  motion::PickResult r;
  try {
    const int phase_count = flags.naive ? 5 : 6;  // motion::Pick's phases
    int phases_done = 0;
    r = motion::Pick(commander, rig->camera(), cal, object, mode, config, [&](const motion::PickPhase& p) {
      progress.Update(p.name + " done", ++phases_done, phase_count);
      if ((p.name == "descend" || (flags.naive && p.name == "approach")) && start_W) {
        const Vector3 now = *object_W();
        pushed = (now - *start_W).head<2>().norm();
      }
    });
  } catch (...) {
    commander.Stop();
    throw;
  }
  rig->Finish();
  progress.Finish();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!r.attempted) {
    finish(r.reason);
    return;
  }
  exit_code = kExitOk;
  std::optional<double> lifted;
  bool held = false;
  if (start_W) {
    lifted = object_W()->z() - start_W->z();
    held = simulation->Truth().objects[static_cast<std::size_t>(truth->index)].held();
  }
  const bool grasped = r.reason.empty() && lifted && *lifted >= 0.040 && held;
  // Below where it stood by more than 30 mm: it left the table (and falls on for as long as
  // the simulation runs, the cell having no floor), so how far it "lifted" means nothing.
  const bool off_table = lifted && *lifted < -0.030;
  {
    Json phases = Json::MakeArray();
    for (const motion::PickPhase& p : r.phases) {
      phases.Push(Json::MakeObject().Set("name", p.name).Set("pulse_us", PulseJson(p.pulses)).Set("time_s", p.time_s));
    }
    out.Set("found", true)
        .Set("mode", flags.naive ? "naive" : "grasp")
        .Set("approach", r.approach)
        .Set("grasped", simulation ? Json(grasped) : Json())
        .Set("held", simulation ? Json(held) : Json())
        .Set("lifted_mm", lifted ? Json(*lifted * 1e3) : Json())
        .Set("off_table", simulation ? Json(off_table) : Json())
        .Set("pushed_mm", pushed ? Json(*pushed * 1e3) : Json())
        .Set("phases", phases)
        .Set("moves", r.moves)
        .Set("real_hardware_s", r.real_hardware_s)
        .Set("wall_s", wall_s)
        .Set("rig", rig->description())
        .Set("predicted_visibility", visibility ? Json(std::string(arm::ShapeKindName(visibility->shape))) : Json())
        .Set("reason", r.reason.empty() ? Json() : Json(r.reason));
  }
  write_results();
  if (flags.json) {
    std::cout << out.Dump(2) << "\n";
    return;
  }
  const objects::ObjectEstimate& e = target->estimate;
  std::printf("%s: axis at %.1f %.1f %.1f mm (C), %.1f mm wide, %.1f mm tall", target->name.c_str(), e.axis_C.x() * 1e3,
              e.axis_C.y() * 1e3, e.axis_C.z() * 1e3, e.width * 1e3, e.height * 1e3);
  if (truth) std::printf(", %.2f mm from the truth", (e.axis_C - truth->p_C).norm() * 1e3);
  std::printf("\n%s pick (%s): ", flags.naive ? "naive" : "grasp", r.approach.c_str());
  for (const motion::PickPhase& p : r.phases) std::printf("%s %.1f s  ", p.name.c_str(), p.time_s);
  std::printf("\n");
  if (!r.reason.empty()) std::printf("stopped: %s\n", r.reason.c_str());
  if (simulation) {
    if (off_table) {
      std::printf("NOT GRASPED: knocked off the table, pushed %.1f mm before the gripper closed\n",
                  pushed.value_or(0) * 1e3);
    } else {
      std::printf("%s: lifted %.1f mm, %s between the fingers, pushed %.1f mm before the gripper closed\n",
                  grasped ? "GRASPED" : "NOT GRASPED", lifted.value_or(0) * 1e3, held ? "held" : "not",
                  pushed.value_or(0) * 1e3);
    }
  }
  PrintToolDiscVisibility(visibility, rig->replaying());
  std::printf("%d moves: %.1f s on real hardware, %.2f s wall\n", r.moves, r.real_hardware_s, wall_s);
}

}  // namespace

void AddPickCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<PickFlags>();
  CLI::App* sub = app.add_subcommand(
      "pick",
      "Find a new object against a range background and pick it up: open to its width, stand off, "
      "descend along the approach axis, close, lift 50 mm, hold 2 s; --naive: the paper's control "
      "(docs/objects.md). Exit 3, with nothing moved, for no object, one too wide or out of reach.");
  sub->add_option("--calibration", flags->calibration_file, "Calibration file (tofarm calibrate)")
      ->required();
  sub->add_option("--background", flags->background_file, "Background file (tofarm background)")->required();
  AddCapturingRigOptions(sub, flags->rig);
  sub->add_option("--object", flags->object, "Which object (object_0 is the largest); default: the largest");
  sub->add_flag("--naive", flags->naive, "The paper's control: the tool centre point to the centroid, then close");
  sub->add_option("--frames", flags->frames, "Frames averaged")->capture_default_str()->check(CLI::Range(2, 10000));
  sub->add_flag("--json", flags->json, "Print the result as JSON (no progress display)");
  sub->add_option("--results", flags->results,
                  "Also write the outcome with the scene's images, the background-subtraction mask and the "
                  "object's location for `tofarm report` (docs/formats.md)");
  sub->add_flag("--quiet", flags->quiet, "No progress display");
  sub->add_flag("--predict-visibility", flags->predict_visibility,
                "The goto to the stand-off does not correct from a tool disc that the arm's own shape (the AL5D's; a "
                "simulated arm: the scene's) is predicted by the calibration to hide partly (tofarm goto "
                "--predict-visibility); a recorded session keeps the setting for its replay");
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
