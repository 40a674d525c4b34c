// tofarm::sim ToF sensor simulator: the cost of one simulated 176 × 144 SR4000 frame with
// 4 × 4 supersampling (405,504 sub-rays) and of further noisy frames of the same pose, which
// reuse the cached ray casting. The world is an analytic caster (AnalyticCaster) shaped like
// the paper's set-up: a wall, a table, a dark arm of four rectangles and four retro discs.
//
// Figures (CPU time per iteration, one core), with ratios measured in the same run:
//   BM_CastOnly        the sub-rays cast into the world and nothing else (the baseline)
//   BM_FirstFrame      Render (cast + per-pixel phasors) + Capture + tof::Demodulate
//   BM_FurtherFrame    Capture + tof::Demodulate from the cached render
//   BM_Average50       Render + 50 × (Capture + range-only Demodulate + tof::FrameAverager),
//                      as SimCamera::CaptureAveraged does
//   BM_Average50AverageFrames  the same keeping the 50 frames for tof::AverageFrames
//   BM_FirstFrameMultipath  BM_FirstFrame with single-bounce multipath on
// Target (issue 3, item 7): BM_FirstFrame ≤ 20 ms, BM_FurtherFrame far below it.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/best_runs.h"
#include "tofarm/sim/analytic_caster.h"
#include "tofarm/sim/tof_sensor.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/frame_averager.h"

namespace {

using tofarm::common::RigidTransform;
using tofarm::common::Vector3;
using tofarm::sim::AnalyticCaster;
using tofarm::sim::Material;
using tofarm::sim::SensorConfig;
using tofarm::sim::TofSensor;

// Camera frame C = W: x right, y down, z forward.
AnalyticCaster PaperLikeWorld() {
  const Material dark{Material::Kind::kLambertian, 0.08};
  const Material retro{Material::Kind::kRetroReflective, tofarm::sim::kBlackSheetingGain};
  AnalyticCaster world;
  world.AddPlane({0, 0, 1.30}, {0, 0, 1}, {Material::Kind::kLambertian, 0.6});  // wall
  world.AddPlane({0, 0.15, 0}, {0, 1, 0}, {Material::Kind::kLambertian, 0.3});  // table
  // Arm: base, upper arm, forearm, gripper (rectangles facing the camera).
  world.AddRectangle({0.00, 0.10, 0.92}, {0, 0, 1}, {1, 0, 0}, 0.05, 0.05, dark);
  world.AddRectangle({0.00, 0.00, 0.92}, {0, 0, 1}, {0, 1, 0}, 0.075, 0.02, dark);
  world.AddRectangle({0.09, -0.07, 0.92}, {0, 0, 1}, {1, 0, 0}, 0.095, 0.02, dark);
  world.AddRectangle({0.23, -0.05, 0.92}, {0, 0, 1}, {1, 0.4, 0}, 0.05, 0.015, dark);
  for (const Vector3& c : {Vector3(0.0, 0.07, 0.9), Vector3(0.0, -0.07, 0.9),
                           Vector3(0.185, -0.07, 0.9), Vector3(0.245, -0.04, 0.9)}) {
    world.AddDisc(c, {0, 0, 1}, 0.014, retro);
  }
  return world;
}

SensorConfig PaperConfig(bool multipath) {
  SensorConfig c;
  c.integration_time_ms = tofarm::sim::kPaperLowIntegrationTimeMs;
  c.multipath = multipath;
  return c;
}

const RigidTransform kX_WC = RigidTransform::Identity();

void SetFrameCounters(benchmark::State& state, double frames_per_iteration) {
  state.counters["frames/s"] = benchmark::Counter(
      frames_per_iteration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_CastOnly(benchmark::State& state) {
  const AnalyticCaster world = PaperLikeWorld();
  const tofarm::tof::CameraModel camera(tofarm::tof::Sr4000Config());
  // The same sub-ray directions the sensor casts.
  std::vector<Vector3> rays;
  const int n = 4;
  for (int v = 0; v < camera.height(); ++v) {
    for (int u = 0; u < camera.width(); ++u) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          rays.push_back(camera.Unproject({u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n}));
        }
      }
    }
  }
  for (auto _ : state) {
    double sum = 0;
    for (const Vector3& d : rays) {
      const auto hit = world.Cast(kX_WC.translation(), kX_WC.linear() * d);
      if (hit) sum += hit->distance;
    }
    benchmark::DoNotOptimize(sum);
  }
  SetFrameCounters(state, 1);
}
BENCHMARK(BM_CastOnly)->Unit(benchmark::kMillisecond);

void FirstFrame(benchmark::State& state, bool multipath) {
  const AnalyticCaster world = PaperLikeWorld();
  TofSensor sensor(tofarm::tof::CameraModel(tofarm::tof::Sr4000Config()), PaperConfig(multipath),
                   1);
  tofarm::tof::RawCaptures raw;
  tofarm::tof::Frame frame;
  for (auto _ : state) {
    sensor.Render(world, kX_WC);
    sensor.Capture(raw);
    tofarm::tof::Demodulate(raw, sensor.camera(), frame);
    benchmark::DoNotOptimize(frame.distance.data());
  }
  state.counters["rays"] = static_cast<double>(sensor.rays_cast());
  SetFrameCounters(state, 1);
}

void BM_FirstFrame(benchmark::State& state) { FirstFrame(state, false); }
BENCHMARK(BM_FirstFrame)->Unit(benchmark::kMillisecond);

void BM_FirstFrameMultipath(benchmark::State& state) { FirstFrame(state, true); }
BENCHMARK(BM_FirstFrameMultipath)->Unit(benchmark::kMillisecond);

void BM_FurtherFrame(benchmark::State& state) {
  const AnalyticCaster world = PaperLikeWorld();
  TofSensor sensor(tofarm::tof::CameraModel(tofarm::tof::Sr4000Config()), PaperConfig(false), 1);
  sensor.Render(world, kX_WC);
  tofarm::tof::RawCaptures raw;
  tofarm::tof::Frame frame;
  for (auto _ : state) {
    sensor.Capture(raw);
    tofarm::tof::Demodulate(raw, sensor.camera(), frame);
    benchmark::DoNotOptimize(frame.distance.data());
  }
  SetFrameCounters(state, 1);
}
BENCHMARK(BM_FurtherFrame)->Unit(benchmark::kMillisecond);

void BM_Average50(benchmark::State& state) {
  const AnalyticCaster world = PaperLikeWorld();
  TofSensor sensor(tofarm::tof::CameraModel(tofarm::tof::Sr4000Config()), PaperConfig(false), 1);
  tofarm::tof::RawCaptures raw;
  tofarm::tof::Frame frame;
  tofarm::tof::FrameAverager averager(sensor.camera());
  for (auto _ : state) {
    sensor.Render(world, kX_WC);
    averager.Reset();
    for (int k = 0; k < 50; ++k) {
      sensor.Capture(raw);
      tofarm::tof::Demodulate(raw, sensor.camera(), frame,
                              tofarm::tof::DemodulateOutput::kNoCartesian);
      averager.Add(frame);
    }
    const tofarm::tof::Frame average = averager.Result(frame.width, frame.height);
    benchmark::DoNotOptimize(average.distance.data());
  }
  SetFrameCounters(state, 50);
}
// The same with all 50 frames kept and averaged by the reference tof::AverageFrames.
void BM_Average50AverageFrames(benchmark::State& state) {
  const AnalyticCaster world = PaperLikeWorld();
  TofSensor sensor(tofarm::tof::CameraModel(tofarm::tof::Sr4000Config()), PaperConfig(false), 1);
  tofarm::tof::RawCaptures raw;
  std::vector<tofarm::tof::Frame> frames(50);
  for (auto _ : state) {
    sensor.Render(world, kX_WC);
    for (auto& f : frames) {
      sensor.Capture(raw);
      tofarm::tof::Demodulate(raw, sensor.camera(), f);
    }
    const tofarm::tof::Frame average = tofarm::tof::AverageFrames(frames);
    benchmark::DoNotOptimize(average.distance.data());
  }
  SetFrameCounters(state, 50);
}
BENCHMARK(BM_Average50AverageFrames)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Average50)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  tofarm::bench::BestRunReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  // CPU ms of the best repetition; 0 for a benchmark that did not run.
  auto get = [&](const char* name) {
    const double ns = reporter.times(name).cpu_ns;
    return std::isnan(ns) ? 0.0 : ns * 1e-6;
  };
  const double cast = get("BM_CastOnly"), first = get("BM_FirstFrame"),
               further = get("BM_FurtherFrame"), average = get("BM_Average50"),
               multipath = get("BM_FirstFrameMultipath");
  std::printf("\n176x144 SR4000 frame, 4x4 supersampling, CPU ms on one core (same run):\n");
  if (first > 0 && cast > 0) {
    std::printf(
        "  first frame (cast + render + capture + demodulate) %8.2f ms  (%.2f x the "
        "bare ray casting, %.2f ms; target <= 20 ms)\n",
        first, first / cast, cast);
  }
  if (first > 0 && further > 0) {
    std::printf(
        "  further frame (capture + demodulate)              %8.2f ms  (%.3f x the "
        "first frame)\n",
        further, further / first);
  }
  if (first > 0 && average > 0) {
    std::printf(
        "  50-frame average of one pose                      %8.2f ms  (%.2f x one "
        "first frame)\n",
        average, average / first);
  }
  if (first > 0 && multipath > 0) {
    std::printf("  first frame with multipath                        %8.2f ms  (%.2f x without)\n",
                multipath, multipath / first);
  }
  return 0;
}
