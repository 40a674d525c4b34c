#include "tofarm/studies/pick_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include "tofarm/calib/procedure.h"
#include "tofarm/objects/object_finder.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::studies {

using common::Vector3;

sim::SceneObject PaperCylinder(double x, double y) {
  sim::SceneObject o;
  o.name = "cylinder";
  o.shape = sim::SceneObject::Shape::kCylinder;
  o.size = {0.020, 0.040, 0};
  o.position_W = {x, y, 0.020};
  o.dynamic = true;
  o.mass = 0.009;
  return o;
}

std::vector<common::Vector2> RandomPlacements(const sim::Scene& scene, int n, std::uint32_t seed) {
  const common::RigidTransform X_WB = scene.arm.X_WB();
  const Vector3 camera_B = X_WB.inverse() * scene.camera.position_W;
  const double toward_deg = std::atan2(camera_B.y(), camera_B.x()) * 180 / std::numbers::pi;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> radius(0.150, 0.270);
  std::uniform_real_distribution<double> azimuth_deg(std::max(toward_deg - 50, -80.0), std::min(toward_deg + 50, 80.0));
  std::vector<common::Vector2> out;
  for (int i = 0; i < n; ++i) {
    const double r = radius(rng), a = azimuth_deg(rng) * std::numbers::pi / 180;
    const Vector3 p_W = X_WB * Vector3(r * std::cos(a), r * std::sin(a), 0);
    out.emplace_back(p_W.x(), p_W.y());
  }
  return out;
}

std::uint64_t BackgroundSeed(std::uint64_t scene_seed) { return scene_seed ^ 0x9e3779b97f4a7c15ULL; }

objects::BackgroundModel SceneBackground(const sim::Scene& scene, int frames) {
  sim::Scene empty = scene;
  std::erase_if(empty.objects, [](const sim::SceneObject& o) { return o.dynamic; });
  // Taken at another time than the scene's frames: its noise is not theirs.
  empty.seed = BackgroundSeed(scene.seed);
  sim::Simulation s(empty);
  return objects::BackgroundFromFrame(s.camera().CaptureAveraged(frames), frames);
}

PickTrial RunPickTrial(const sim::Scene& scene, const objects::BackgroundModel& background,
                       const motion::CalibratedArm& cal, motion::PickMode mode) {
  const auto start = std::chrono::steady_clock::now();
  PickTrial t;
  sim::Simulation s(scene);
  s.controller().Sleep(0.5);
  constexpr int kFrames = 50;
  const objects::ArmVolume arm_volume(cal.arm, cal.X_CB, scene.arm.initial_pulses_us);
  const objects::FindResult found =
      objects::CaptureAndFind(s.camera(), background, kFrames, "the background", {}, &arm_volume);
  if (found.objects.empty()) {
    t.reason = found.reason.empty() ? found.NoObjectReason() : found.reason;
    return t;
  }
  t.found = true;
  if (found.objects.front().touches_arm()) {
    t.reason = "the object touches the arm";
    return t;
  }
  const objects::ObjectEstimate& e = found.objects.front().estimate;
  const sim::SimTruth before = s.Truth();
  std::size_t k = 0;
  for (std::size_t i = 1; i < before.objects.size(); ++i) {
    if ((before.objects[i].X_CO.translation() - e.axis_C).norm() <
        (before.objects[k].X_CO.translation() - e.axis_C).norm()) {
      k = i;
    }
  }
  const Vector3 start_W = before.objects[k].state.X_WO.translation();
  const Vector3 truth_C = before.objects[k].X_CO.translation();
  // The location the pick acts on: corrected by the calibration's range-error model (none:
  // as measured).
  const motion::PickObject located = motion::CorrectRanges({e.axis_C, e.surface_C, e.table.normal_C, e.width, e.height},
                                                           cal.range_correction);
  t.axis_error = (located.axis_C - truth_C).norm();
  t.axis_error_along_ray = (located.axis_C - truth_C).dot(truth_C.normalized());
  t.surface_error = (located.surface_C - truth_C).norm();
  motion::PickObject target{e.axis_C, e.surface_C, e.table.normal_C, e.width, e.height};
  motion::PickConfig config;
  const sim::SceneGripper& g = scene.arm.gripper;
  config.gripper = {g.open_us, g.closed_us, g.max_opening};
  control::CommanderConfig cc;
  cc.approach_us = calib::ProcedureConfig{}.overshoot_us;
  control::JointCommander commander(s.controller(), cal.arm, cc);
  const motion::PickResult r =
      motion::Pick(commander, &s.camera(), cal, target, mode, config, [&](const motion::PickPhase& p) {
        if (p.name == "descend" || (mode == motion::PickMode::kNaive && p.name == "approach")) {
          const sim::SimTruth now = s.Truth();
          t.pushed = (now.objects[k].state.X_WO.translation() - start_W).head<2>().norm();
          if (now.tcp_C) t.tcp_offset = ((now.X_WC * *now.tcp_C) - start_W).head<2>().norm();
        }
      });
  t.attempted = r.attempted;
  t.reason = r.reason;
  t.approach = r.approach;
  t.real_hardware_s = r.real_hardware_s;
  const sim::SimTruth after = s.Truth();
  t.lifted = after.objects[k].state.X_WO.translation().z() - start_W.z();
  t.grasped = r.attempted && r.reason.empty() && t.lifted >= 0.040 && after.objects[k].held();
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

}  // namespace tofarm::studies
