// Issue #12's figures: picking the paper's cylinder (20 mm across, 40 mm tall, 9 g) at random
// placements within reach on three scenes (default, oblique 45°, 1.3 m; servo maps perturbed
// from nominal, 4 µs deadband and 0.3° backlash), each scene calibrated first: the grasp's
// success rate (bar 98 %), the axis point's location error (bar 2 mm RMS) beside the paper's
// surface centroid, the naive control's success rate (the paper's: the tool centre point to the
// centroid, then close) and how far it pushed the object, wall time per pick and the
// real-hardware time model.
//
//   pick_bench [placements per scene, default 100] [--quick: the default scene only]
//              [--only SCENE: that scene only, e.g. "at 1.3 m"; "extras": the objects not gated]
//              [--mode grasp|naive: that control only]
//              [--errors: the camera's systematic_errors sr4000] [--range-model none|offset|cyclic:
//              the calibration's range-error model, which the pick's object location uses]
//              [--error cyclic|amplitude|scattering|warm-up: that error of the profile alone]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tofarm/studies/bench_scenes.h"
#include "tofarm/studies/pick_study.h"
#include "tofarm/studies/simulated_calibration.h"

namespace {

using namespace tofarm;

constexpr double kBarSuccess = 0.98;
constexpr double kBarAxisRmsMm = 2.0;

struct Tally {
  int n = 0, found = 0, grasped = 0;
  double axis_ss = 0, along_sum = 0, along_ss = 0, surface_ss = 0, pushed_sum = 0, wall_s = 0, real_s = 0;
  std::vector<std::string> failures;
  void Add(const studies::PickTrial& t) {
    ++n;
    found += t.found ? 1 : 0;
    grasped += t.grasped ? 1 : 0;
    axis_ss += t.axis_error * t.axis_error;
    if (t.found) {
      along_sum += t.axis_error_along_ray;
      along_ss += t.axis_error_along_ray * t.axis_error_along_ray;
    }
    surface_ss += t.surface_error * t.surface_error;
    pushed_sum += t.pushed;
    wall_s += t.wall_s;
    real_s += t.real_hardware_s;
  }
};

}  // namespace

int main(int argc, char** argv) {
  int placements = 100;
  bool quick = false;
  std::string only, only_mode;
  bool errors = false;  // --errors: camera.systematic_errors sr4000 (issue #19)
  std::string one_error;  // --error NAME: that error of the sr4000 profile alone
  tof::RangeModel range_model = tof::RangeModel::kNone;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else if (std::strcmp(argv[i], "--errors") == 0) {
      errors = true;
    } else if (std::strcmp(argv[i], "--error") == 0 && i + 1 < argc) {
      one_error = argv[++i];
      if (one_error != "cyclic" && one_error != "amplitude" && one_error != "scattering" &&
          one_error != "warm-up") {
        std::fprintf(stderr, "pick_bench: --error is cyclic, amplitude, scattering or warm-up, not %s\n",
                     one_error.c_str());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--range-model") == 0 && i + 1 < argc) {
      try {
        range_model = tof::ParseRangeModel(argv[++i]);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "pick_bench: --range-model: %s\n", e.what());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--mode") == 0 && i + 1 < argc) {
      only_mode = argv[++i];
      if (only_mode != "grasp" && only_mode != "naive") {
        std::fprintf(stderr, "pick_bench: --mode is grasp or naive, not %s\n", only_mode.c_str());
        return 2;
      }
    } else {
      placements = std::max(1, std::atoi(argv[i]));
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::printf("pick of the paper's cylinder, %d random placements per scene (seed 12), deadband 4 us and backlash "
              "0.3 deg on every servo\n", placements);
  std::printf("%-14s %-6s %8s %8s %13s %13s %10s %8s %8s\n", "scene", "mode", "found", "grasped", "axis rms mm",
              "surface rms", "pushed mm", "wall s", "real s");
  double worst_success = 1, worst_axis = 0;
  for (studies::NamedScene& v : studies::BenchScenes()) {
    if (v.name != "default" && v.name != "oblique 45deg" && v.name != "at 1.3 m") continue;
    if ((quick && v.name != "default") || (!only.empty() && v.name != only)) continue;
    studies::SetServoPlay(v.scene, 4.0, 0.3);
    if (errors) sim::ApplySystematicErrorsProfile("sr4000", v.scene.camera.sensor);
    if (!one_error.empty()) {
      sim::SensorConfig all;
      sim::ApplySystematicErrorsProfile("sr4000", all);
      sim::SensorConfig& s = v.scene.camera.sensor;
      if (one_error == "cyclic") s.cyclic_amplitude_mm = all.cyclic_amplitude_mm;
      if (one_error == "amplitude") s.amplitude_offset_mm_per_decade = all.amplitude_offset_mm_per_decade;
      if (one_error == "scattering") s.scattering_fraction = all.scattering_fraction;
      if (one_error == "warm-up") s.warm_up_drift_mm = all.warm_up_drift_mm;
    }
    sim::Simulation calibration_cell(v.scene);
    calib::EstimatorConfig estimator;
    estimator.refinement.range_model = range_model;
    const calib::CalibrationRun run =
        studies::CalibrateInSimulation(calibration_cell, arm::Al5dPreset(), {}, estimator);
    if (!run.estimate.accepted) {
      std::printf("%-14s calibration refused: %s\n", v.name.c_str(), run.estimate.refusals.front().c_str());
      worst_success = 0;
      continue;
    }
    const calib::Calibration& c = run.estimate.calibration;
    const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
    const objects::BackgroundModel background = studies::SceneBackground(v.scene);
    const std::vector<common::Vector2> where = studies::RandomPlacements(v.scene, placements, 12);
    for (const motion::PickMode mode : {motion::PickMode::kGrasp, motion::PickMode::kNaive}) {
      if (!only_mode.empty() && (only_mode == "grasp") != (mode == motion::PickMode::kGrasp)) continue;
      Tally tally;
      for (const common::Vector2& xy : where) {
        sim::Scene scene = v.scene;
        scene.objects.push_back(studies::PaperCylinder(xy.x(), xy.y()));
        const studies::PickTrial t = studies::RunPickTrial(scene, background, cal, mode);
        tally.Add(t);
        if (!t.grasped && mode == motion::PickMode::kGrasp) {
          char line[300];
          std::snprintf(line, sizeof line, "  at (%.0f, %.0f) mm: %s, lifted %.1f mm, axis error %.2f mm, tool centre point %.2f mm off the axis%s%s",
                        xy.x() * 1e3, xy.y() * 1e3, t.found ? t.approach.c_str() : "not found", t.lifted * 1e3,
                        t.axis_error * 1e3, t.tcp_offset * 1e3, t.reason.empty() ? "" : ": ", t.reason.c_str());
          tally.failures.push_back(line);
        }
      }
      const double success = static_cast<double>(tally.grasped) / tally.n;
      const double axis_rms = std::sqrt(tally.axis_ss / std::max(tally.found, 1)) * 1e3;
      std::printf("%-14s %-6s %8d %7.1f%% %13.3f %13.3f %10.1f %8.2f %8.1f\n", v.name.c_str(),
                  mode == motion::PickMode::kGrasp ? "grasp" : "naive", tally.found, 100 * success, axis_rms,
                  std::sqrt(tally.surface_ss / std::max(tally.found, 1)) * 1e3, tally.pushed_sum / tally.n * 1e3,
                  tally.wall_s / tally.n, tally.real_s / tally.n);
      if (tally.found > 1) {
        const double m = tally.along_sum / tally.found;
        std::printf("  axis error along the line of sight: mean %+.3f mm, sd %.3f mm; across it %.3f mm RMS\n",
                    m * 1e3, std::sqrt(std::max(tally.along_ss / tally.found - m * m, 0.0)) * 1e3,
                    std::sqrt(std::max(tally.axis_ss - tally.along_ss, 0.0) / tally.found) * 1e3);
      }
      for (const std::string& f : tally.failures) std::printf("%s\n", f.c_str());
      if (mode == motion::PickMode::kGrasp) {
        worst_success = std::min(worst_success, success);
        worst_axis = std::max(worst_axis, axis_rms);
      }
    }
  }
  // Objects the paper did not try, on the default scene: reported, not gated.
  if (!quick && (only.empty() || only == "extras")) {
    const int n = std::max(1, placements / 5);
    studies::NamedScene v = studies::BenchScenes().front();
    studies::SetServoPlay(v.scene, 4.0, 0.3);
    sim::Simulation calibration_cell(v.scene);
    const calib::CalibrationRun run = studies::CalibrateInSimulation(calibration_cell, arm::Al5dPreset());
    const calib::Calibration& c = run.estimate.calibration;
    const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
    const objects::BackgroundModel background = studies::SceneBackground(v.scene);
    const std::vector<common::Vector2> where = studies::RandomPlacements(v.scene, n, 13);
    std::printf("not gated, default scene, %d placements each:\n", n);
    for (const int kind : {0, 1, 2}) {
      Tally tally;
      int refused = 0;
      for (const common::Vector2& xy : where) {
        sim::Scene scene = v.scene;
        sim::SceneObject o = studies::PaperCylinder(xy.x(), xy.y());
        if (kind == 0) {
          o.name = "cube";
          o.shape = sim::SceneObject::Shape::kBox;
          o.size = {0.030, 0.030, 0.030};
          o.position_W.z() = 0.015;
          o.mass = 0.020;
        } else if (kind == 1) {
          o.name = "sphere";
          o.shape = sim::SceneObject::Shape::kSphere;
          o.size = {0.025, 0, 0};
          o.position_W.z() = 0.0125;
          o.mass = 0.006;
        }
        scene.objects.push_back(o);
        if (kind == 2) {
          // A second cylinder 70 mm further out along the same line: the larger image is picked.
          const common::Vector2 out = xy + 0.070 * xy.normalized();
          sim::SceneObject second = studies::PaperCylinder(out.x(), out.y());
          second.name = "cylinder_2";
          scene.objects.push_back(second);
        }
        const studies::PickTrial t = studies::RunPickTrial(scene, background, cal, motion::PickMode::kGrasp);
        tally.Add(t);
        refused += t.found && !t.attempted ? 1 : 0;
      }
      const char* names[] = {"30 mm cube", "25 mm sphere", "two cylinders"};
      std::printf("%-14s %-6s %8d %7.1f%% %13.3f %13.3f %10.1f %8.2f %8.1f  (%d refused)\n", names[kind], "grasp",
                  tally.found, 100.0 * tally.grasped / tally.n, std::sqrt(tally.axis_ss / std::max(tally.found, 1)) * 1e3,
                  std::sqrt(tally.surface_ss / std::max(tally.found, 1)) * 1e3, tally.pushed_sum / tally.n * 1e3,
                  tally.wall_s / tally.n, tally.real_s / tally.n, refused);
    }
    std::printf("(two cylinders: the largest found is picked and judged against the scene object nearest to it)\n");
  }
  std::printf("worst / bar: success %.1f %% / %.0f %%, axis error %.3f / %.1f mm RMS = %.2f\n", 100 * worst_success,
              100 * kBarSuccess, worst_axis, kBarAxisRmsMm, worst_axis / kBarAxisRmsMm);
  return worst_success >= kBarSuccess && worst_axis <= kBarAxisRmsMm ? 0 : 1;
}
