// Demodulation throughput (the paper's Eq. 1–4 plus radial → x, y, z) for one SR4000 frame
// of 176 × 144 pixels: four uint16 captures in; A, B, d, x, y, z (float) and flags out.
//
//   BM_Demodulate          tof::Demodulate, the vectorised path used by the library
//   BM_DemodulateExact     tof::DemodulateExact, scalar std::atan2 per pixel (reference)
//   BM_CopyBaseline        memcpy of the same bytes: 4 uint16 in, 6 float out per pixel
//
// Each reports frames/s and ns/pixel; after the run the program prints every benchmark's
// time per frame as a ratio to BM_CopyBaseline measured in the same run.
// Run: build/bin/demodulate_bench --benchmark_min_time=0.5

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench/best_runs.h"
#include "tofarm/tof/amcw.h"
#include "tofarm/tof/camera_model.h"

namespace {

using tofarm::tof::CameraModel;
using tofarm::tof::Frame;
using tofarm::tof::RawCaptures;

/// Captures of a scene with varied phase and amplitude, a few saturated pixels.
RawCaptures MakeCaptures(const CameraModel& cam) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> phi(0, 2 * M_PI), amp(10, 12000), off(14000, 30000);
  RawCaptures raw;
  raw.Resize(cam.width(), cam.height());
  for (int i = 0; i < raw.pixel_count(); ++i) {
    const double a = amp(rng), b = off(rng), p = phi(rng);
    for (int k = 0; k < 4; ++k) {
      const double c = b + a * std::sin(p + k * M_PI / 2);
      raw.c[k][i] = static_cast<std::uint16_t>(std::clamp(std::lround(c), 0L, 65535L));
    }
    if (i % 500 == 0) raw.c[0][i] = 65535;
  }
  return raw;
}

void SetCounters(benchmark::State& state, int pixels) {
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pixels/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * pixels,
                                                  benchmark::Counter::kIsRate);
}

void BM_Demodulate(benchmark::State& state) {
  const CameraModel cam(tofarm::tof::Sr4000Config());
  const RawCaptures raw = MakeCaptures(cam);
  Frame frame;
  tofarm::tof::Demodulate(raw, cam, frame);
  for (auto _ : state) {
    tofarm::tof::Demodulate(raw, cam, frame);
    benchmark::DoNotOptimize(frame.z.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, raw.pixel_count());
}
BENCHMARK(BM_Demodulate);

void BM_DemodulateExact(benchmark::State& state) {
  const CameraModel cam(tofarm::tof::Sr4000Config());
  const RawCaptures raw = MakeCaptures(cam);
  Frame frame;
  tofarm::tof::DemodulateExact(raw, cam, frame);
  for (auto _ : state) {
    tofarm::tof::DemodulateExact(raw, cam, frame);
    benchmark::DoNotOptimize(frame.z.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, raw.pixel_count());
}
BENCHMARK(BM_DemodulateExact);

void BM_CopyBaseline(benchmark::State& state) {
  const CameraModel cam(tofarm::tof::Sr4000Config());
  const RawCaptures raw = MakeCaptures(cam);
  const std::size_t n = static_cast<std::size_t>(raw.pixel_count());
  Frame frame;
  frame.Resize(cam.width(), cam.height());
  std::vector<float>* outs[6] = {&frame.amplitude, &frame.offset, &frame.distance,
                                 &frame.x,         &frame.y,      &frame.z};
  for (auto _ : state) {
    // Each float output image (4 bytes per pixel) receives two captures' bytes, so the
    // loop reads the 4 × 2 input bytes of a pixel and writes its 6 × 4 output bytes.
    for (int k = 0; k < 6; ++k) {
      auto* dst = reinterpret_cast<unsigned char*>(outs[k]->data());
      std::memcpy(dst, raw.c[(2 * k) % 4].data(), 2 * n);
      std::memcpy(dst + 2 * n, raw.c[(2 * k + 1) % 4].data(), 2 * n);
    }
    benchmark::DoNotOptimize(frame.z.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, raw.pixel_count());
}
BENCHMARK(BM_CopyBaseline);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  tofarm::bench::BestRunReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  const double base = reporter.times("BM_CopyBaseline").cpu_ns;
  const double pixels = 176.0 * 144.0;
  std::printf("\nper 176x144 frame, CPU time (same run; best repetition, or the median with aggregates only):\n");
  for (const auto& [name, times] : reporter.all()) {
    const double t = times.cpu_ns;
    std::printf("  %-20s %9.2f us/frame %8.3f ns/pixel %10.0f frames/s", name.c_str(), t * 1e-3,
                t / pixels, 1e9 / t);
    if (!std::isnan(base)) std::printf("  %6.2f x memcpy", t / base);
    std::printf("\n");
  }
  return 0;
}
