// tofarm::sim with the MuJoCo world: the cost of one simulated 176 × 144 SR4000 frame of the
// embedded default scene (the paper's set-up) with 4 × 4 supersampling, 405,504 sub-rays cast
// with MuJoCo's ray functions, and of further noisy frames of the same static pose.
//
// Figures (CPU time of this thread, best of several repetitions, so that other processes on
// the machine inflate them as little as possible), with ratios measured in the same run:
//   mj_ray frame       TofSensor::Render through one mj_ray per sub-ray over the whole model,
//                      + Capture + Demodulate (the baseline)
//   grid frame         the same through World::Cast (viewpoint grid, nearest-first
//                      candidates, face planes of boxes) — issue 3 asks for <= 20 ms
//   cast only          World::Cast of the 405,504 sub-rays and nothing else
//   further frame      Capture + Demodulate of the cached render: a further noisy frame
//   frame after move   SimCamera::Capture() after a pose change: the world's update, one cast
//   average of 50      SimCamera::CaptureAveraged(50) after a pose change (one cast), and
//                      its ratio to the frame after a move (issue 3: "little more than one")
//   physics, arm       the physical cell (physical_cell.h) stepping every millisecond (fast
//                      path off) while the arm moves, touching nothing: CPU per simulated
//                      second, the real-time factor and the cost of one step
//   physics, holding   the same with a 10 g box held between the fingers (contacts)
//   frame, kinematic   SimCamera::Capture() during a slow base motion, the world posed
//                      kinematically from the servos (SimCamera's first constructor): the
//                      baseline of the next line
//   frame, physical    the same through the physical cell (Simulation's camera, fast path on)
//   8x8 frame          the grid frame with 8 × 8 sub-rays on every pixel
//   edge 8, 16 frame   the grid frame at 4 × 4 with the edge refinement at 8 × 8 and at
//                      16 × 16 (SensorConfig::edge_supersampling; docs/tof_model.md), and the
//                      pixels it refined
//
// Usage: sim_bench [repetitions]   (default 7)

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <limits>
#include <vector>

#include "tofarm/control/joint_commander.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/sim/tof_sensor.h"
#include "tofarm/sim/world.h"
#include "tofarm/tof/amcw.h"

namespace {

using tofarm::common::Vector3;
using namespace tofarm;

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double WallSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double cpu_ms = std::numeric_limits<double>::infinity();
  double wall_ms = std::numeric_limits<double>::infinity();
};

// Best (smallest) CPU and wall time of `reps` runs of `f`, ms.
Timing Measure(int reps, const std::function<void()>& f) {
  Timing t;
  for (int r = 0; r < reps; ++r) {
    const double c0 = ThreadCpuSeconds(), w0 = WallSeconds();
    f();
    t.cpu_ms = std::min(t.cpu_ms, (ThreadCpuSeconds() - c0) * 1e3);
    t.wall_ms = std::min(t.wall_ms, (WallSeconds() - w0) * 1e3);
  }
  return t;
}

// The world through one mj_ray per ray over the whole model.
class MjRayCaster final : public sim::RayCaster {
 public:
  explicit MjRayCaster(const sim::World& world) : world_(world) {}
  std::optional<sim::RayHit> Cast(const Vector3& o, const Vector3& d) const override {
    return world_.CastWithMjRay(o, d);
  }

 private:
  const sim::World& world_;
};

void Print(const char* name, const Timing& t, double baseline_cpu_ms, const char* baseline) {
  std::printf("%-16s %8.2f ms CPU  %8.2f ms wall   %6.3f x %s\n", name, t.cpu_ms, t.wall_ms,
              t.cpu_ms / baseline_cpu_ms, baseline);
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
  const sim::Scene scene = sim::DefaultScene();
  sim::World world(scene);
  const tof::CameraModel camera(scene.camera.model);
  const auto X_WC = scene.camera.X_WC();
  world.SetViewpoint(X_WC, camera);
  sim::TofSensor sensor(camera, scene.camera.sensor, scene.seed);
  tof::RawCaptures raw;
  tof::Frame frame;

  std::printf(
      "sim_bench: default scene, %d x %d px, %d x %d sub-rays per pixel, %d geoms, "
      "best of %d\n",
      camera.width(), camera.height(), scene.camera.sensor.supersampling,
      scene.camera.sensor.supersampling, world.geom_count(), reps);

  const MjRayCaster mj(world);
  const Timing mj_frame = Measure(std::max(1, reps / 2), [&] {
    sensor.Render(mj, X_WC);
    sensor.Capture(raw);
    tof::Demodulate(raw, camera, frame);
  });
  const Timing grid_frame = Measure(reps, [&] {
    sensor.Render(world, X_WC);
    sensor.Capture(raw);
    tof::Demodulate(raw, camera, frame);
  });
  // The quantised edge coverage (issues #16, #18): every pixel at 8 × 8, against 4 × 4 with
  // the edge pixels alone at 16 × 16.
  sim::SensorConfig dense_config = scene.camera.sensor, edge8_config = scene.camera.sensor;
  dense_config.supersampling = 8;
  edge8_config.edge_supersampling = 8;
  sim::SensorConfig edge16_config = edge8_config;
  edge16_config.edge_supersampling = 16;
  sim::TofSensor dense(camera, dense_config, scene.seed), edged8(camera, edge8_config, scene.seed),
      edged16(camera, edge16_config, scene.seed);
  auto frame_of = [&](sim::TofSensor& s) {
    s.Render(world, X_WC);
    s.Capture(raw);
    tof::Demodulate(raw, camera, frame);
  };
  const Timing dense_frame = Measure(std::max(1, reps / 2), [&] { frame_of(dense); });
  const Timing edge8_frame = Measure(reps, [&] { frame_of(edged8); });
  const Timing edge16_frame = Measure(reps, [&] { frame_of(edged16); });
  // The sub-rays the sensor casts, for the cast-only figure.
  const int n = scene.camera.sensor.supersampling;
  std::vector<Vector3> rays_W;
  for (int v = 0; v < camera.height(); ++v) {
    for (int u = 0; u < camera.width(); ++u) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          rays_W.push_back(X_WC.linear() *
                           camera.Unproject({u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n}));
        }
      }
    }
  }
  double sink = 0;
  const Timing cast_only = Measure(reps, [&] {
    for (const Vector3& d : rays_W) {
      if (const auto hit = world.Cast(X_WC.translation(), d)) sink += hit->distance;
    }
  });
  const Timing further = Measure(reps * 3, [&] {
    sensor.Capture(raw);
    tof::Demodulate(raw, camera, frame);
  });

  sim::Simulation simulation(scene);
  // Moves go through the joint commander, as everywhere (no approach, full speed).
  control::CommanderConfig moves;
  moves.approach_us = 0;
  moves.move_time_s = 0;
  control::JointCommander commander(simulation.controller(), simulation.scene().arm.model, moves);
  auto base_pose = [](int k) {
    arm::PulseWidths p = arm::NeutralPulses();
    p[0] += 20 * (k % 2);
    return p;
  };
  int pose = 0;
  // One frame after a pose change: the world's update (joints, the viewpoint grid), one cast
  // and one noisy frame, through SimCamera like the average below.
  const Timing moved_frame = Measure(std::max(1, reps / 2), [&] {
    commander.MoveTo(base_pose(++pose));
    const tof::Frame one = simulation.camera().Capture();
    sink += one.amplitude[0];
  });
  const Timing average50 = Measure(std::max(1, reps / 2), [&] {
    // A small base move so that each repetition casts once.
    commander.MoveTo(base_pose(++pose));
    const tof::Frame mean = simulation.camera().CaptureAveraged(50);
    sink += mean.amplitude[0];
  });

  // The physical cell, every millisecond stepped.
  auto pulse = [&](arm::Joint j, double angle_deg) {
    const arm::ServoMap& m = scene.arm.model.servo(j);
    return 1500 + (angle_deg - m.offset_deg) / m.gain_deg_per_us;
  };
  const double simulated_s = 2.0;
  // Best CPU time (ms) of stepping `simulated_s` and the number of steps; building the
  // cell and closing the gripper are not timed.
  auto physics = [&](bool holding) {
    sim::Scene ps = scene;
    ps.physics.kinematic_at_rest = false;
    if (holding) {
      // Gripper down, tool centre point 20 mm above the table, a 10 g box between the fingers.
      ps.arm.initial_pulses_us = {1500, pulse(arm::Joint::kShoulder, 60),
                                  pulse(arm::Joint::kElbow, -84), pulse(arm::Joint::kWrist, -66),
                                  ps.arm.gripper.open_us};
      sim::SceneObject box;
      box.name = "box";
      box.size = Vector3(0.02, 0.02, 0.03);
      box.position_W = Vector3(0.2437, 0, 0.015);
      box.dynamic = true;
      box.mass = 0.01;
      ps.objects.push_back(box);
    }
    double best_ms = std::numeric_limits<double>::infinity();
    long steps = 0;
    for (int r = 0; r < std::max(1, reps / 2); ++r) {
      sim::Simulation cell(ps);
      if (holding) {
        cell.controller().Move({{4, ps.arm.gripper.closed_us}}, 0.5);
        cell.controller().Sleep(1.0);
        sink += cell.Truth().gripper_opening;
      }
      const long steps0 = cell.cell().steps();
      const double c0 = ThreadCpuSeconds();
      if (holding) {
        cell.controller().Move({{1, pulse(arm::Joint::kShoulder, 75)}}, 1.0);
      } else {
        cell.controller().Move({{0, 1700}, {1, 1300}, {2, 1700}, {3, 1300}}, 1.5);
      }
      cell.controller().Sleep(simulated_s);
      cell.cell().Sync();
      best_ms = std::min(best_ms, (ThreadCpuSeconds() - c0) * 1e3);
      steps = cell.cell().steps() - steps0;
    }
    return std::make_pair(best_ms, steps);
  };
  const auto [arm_ms, arm_steps] = physics(false);
  const auto [held_ms, held_steps] = physics(true);

  // A frame while the arm moves: kinematic baseline and the physical cell.
  auto moving_frames = [&](sim::SimCamera& camera, control::ServoController& servos) {
    servos.Move({{0, 1500}}, 0);
    servos.WaitUntilDone(5);
    servos.Sleep(1.0);
    servos.Move({{0, 1900}}, 10.0);  // 36° in 10 s: a new pose every frame
    servos.Sleep(0.1);               // past the backlash's play
    const int renders = camera.render_count();
    const Timing t = Measure(reps, [&] { sink += camera.Capture().amplitude[0]; });
    if (camera.render_count() - renders != reps) std::printf("(a frame was not re-rendered)\n");
    return t;
  };
  sim::SimClock kin_clock;
  sim::World kin_world(scene);
  sim::SimServoController kin_servos(scene.arm, kin_clock);
  sim::SimCamera kin_camera(kin_world, kin_servos, kin_clock, scene.camera, scene.seed);
  const Timing kinematic_frame = moving_frames(kin_camera, kin_servos);
  sim::Simulation physical(scene);
  const Timing physical_frame = moving_frames(physical.camera(), physical.controller());

  Print("mj_ray frame", mj_frame, mj_frame.cpu_ms, "mj_ray frame");
  Print("grid frame", grid_frame, mj_frame.cpu_ms, "mj_ray frame");
  Print("cast only", cast_only, grid_frame.cpu_ms, "grid frame");
  Print("8x8 frame", dense_frame, grid_frame.cpu_ms, "grid frame");
  Print("edge 8 frame", edge8_frame, grid_frame.cpu_ms, "grid frame");
  Print("edge 16 frame", edge16_frame, grid_frame.cpu_ms, "grid frame");
  std::printf("edge refinement: %zu of %d pixels cast again, %lld sub-rays at 8 x 8, %lld at 16 x 16 "
              "(4 x 4: %lld, every pixel at 8 x 8: %lld)\n",
              edged16.refined_pixel_count(), camera.width() * camera.height(),
              static_cast<long long>(edged8.rays_cast()), static_cast<long long>(edged16.rays_cast()),
              static_cast<long long>(sensor.rays_cast()), static_cast<long long>(dense.rays_cast()));
  Print("further frame", further, grid_frame.cpu_ms, "grid frame");
  Print("frame after move", moved_frame, grid_frame.cpu_ms, "grid frame");
  Print("average of 50", average50, moved_frame.cpu_ms, "frame after move");
  std::printf("a 50-frame average after a pose change costs %.2f single frames after one\n",
              average50.cpu_ms / moved_frame.cpu_ms);
  std::printf("physics, arm      %8.2f ms CPU per simulated s   real-time factor %6.1f   "
              "%6.2f us per mj_step (%ld steps)\n",
              arm_ms / simulated_s, simulated_s * 1e3 / arm_ms, arm_ms * 1e3 / arm_steps,
              arm_steps);
  std::printf("physics, holding %8.2f ms CPU per simulated s   real-time factor %6.1f   "
              "%6.2f us per mj_step (%ld steps)   %.3f x physics, arm\n",
              held_ms / simulated_s, simulated_s * 1e3 / held_ms, held_ms * 1e3 / held_steps,
              held_steps, held_ms / arm_ms);
  Print("frame, kinematic", kinematic_frame, kinematic_frame.cpu_ms, "frame, kinematic");
  Print("frame, physical", physical_frame, kinematic_frame.cpu_ms, "frame, kinematic");
  std::printf("(checksum %.3f)\n", sink);
  return 0;
}
