// Speed of the whole target path for one 176 × 144 frame: four raw captures → demodulation
// (tof::Demodulate) → segmentation → centroids → identification (tofarm::targets), against a
// reference implementation of the same steps with OpenCV (cv::phase, cv::magnitude,
// cv::threshold, cv::connectedComponentsWithStats and the Eq. 5/6 weighted sums) built in the
// same binary. The scene: four 28 mm retro-reflective discs on the arm (shoulder, elbow,
// wrist, tool) at about 0.9 m in front of a wall, rendered analytically
// (tofarm/targets/test/synthetic_disc.h) into raw captures with shot-like noise.
//
// Prints frames/s of each variant (best repetition) and the ratio to the OpenCV reference;
// then the ratios measured interleaved (rounds of 100 frames of each pipeline in turn, so
// both see the same state of a shared machine). The figures the issue asks for: ≥ 10,000
// frames/s on one core and ≥ 3× the OpenCV reference.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench/best_runs.h"
#include "tofarm/common/units.h"
#include "tofarm/targets/identification.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/amcw.h"

namespace {

using tofarm::common::Vector3;
namespace targets = tofarm::targets;
namespace tof = tofarm::tof;

const tof::CameraModel& Camera() {
  static const tof::CameraModel camera(tof::Sr4000Config());
  return camera;
}

// Four discs along an arm pose (separations 146.5, 186.5, 60 mm) at about 0.9 m.
const tof::RawCaptures& Captures() {
  static const tof::RawCaptures captures = [] {
    targets::testing::SyntheticScene scene;
    const Vector3 s(-0.10, 0.05, 0.90);
    const Vector3 e = s + 0.1465 * Vector3(std::cos(1.2), -std::sin(1.2), 0.0);
    const Vector3 w = e + 0.1865 * Vector3(std::cos(-0.3), -std::sin(-0.3), 0.0);
    const Vector3 t = w + 0.060 * Vector3(std::cos(-0.9), -std::sin(-0.9), 0.0);
    for (const Vector3& p : {s, e, w, t}) {
      targets::testing::SyntheticDisc d;
      d.center_C = p;
      d.amplitude_at_1m = 6000;
      scene.discs.push_back(d);
    }
    scene.background_point_C = Vector3(0, 0, 1.3);
    scene.background_amplitude_at_1m = 300;
    const tof::Frame f = targets::testing::RenderSyntheticFrame(Camera(), scene);
    // C_k = B + A·sin(φ + k·π/2), B = 800 + A, with Gaussian noise of √B counts per tap.
    tof::RawCaptures c;
    c.Resize(f.width, f.height);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> gauss(0, 1);
    const double k_phase = 4 * tofarm::common::kPi * 30e6 / tofarm::common::kSpeedOfLight;
    for (int i = 0; i < f.pixel_count(); ++i) {
      const double a = f.amplitude[i], b = 800 + a, phi = k_phase * f.distance[i];
      for (int k = 0; k < 4; ++k) {
        const double v = b + a * std::sin(phi + k * tofarm::common::kPi / 2) + std::sqrt(b) * gauss(rng);
        c.c[k][i] = static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L));
      }
    }
    return c;
  }();
  return captures;
}

void Record(benchmark::State& state, const std::string& name) {
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
  state.SetItemsProcessed(state.iterations());
  (void)name;
}

targets::TargetFinderConfig FinderConfig(bool automatic_threshold) {
  targets::TargetFinderConfig cfg;
  if (!automatic_threshold) cfg.segmentation.threshold = 1500;
  return cfg;
}

void RunTofarm(benchmark::State& state, bool automatic_threshold) {
  const tof::RawCaptures& captures = Captures();
  targets::TargetFinder finder(Camera(), FinderConfig(automatic_threshold));
  tof::Frame frame;
  int named = 0;
  for (auto _ : state) {
    tof::Demodulate(captures, Camera(), frame);
    const targets::FoundTargets& found = finder.Find(frame);
    named += found.identification.identified();
    benchmark::DoNotOptimize(found.targets.data());
  }
  if (named != static_cast<int>(state.iterations())) state.SkipWithError("targets not identified");
  Record(state, "");
}

void BM_TofarmTargetsFixedThreshold(benchmark::State& state) { RunTofarm(state, false); }
void BM_TofarmTargetsAutoThreshold(benchmark::State& state) { RunTofarm(state, true); }

// The same steps with OpenCV: demodulation with cv::phase / cv::magnitude and ray images,
// a fixed threshold, 8-connected components with stats, then Eq. 5 and Eq. 6 sums per
// component over its bounding box and the same identification.
struct OpenCvPipeline {
  cv::Mat c[4], s, cc, phase, amplitude, distance, x, y, z, ray_x, ray_y, ray_z, mask, labels,
      stats, centroids;
  OpenCvPipeline() {
    const int w = Camera().width(), h = Camera().height();
    ray_x.create(h, w, CV_32F);
    ray_y.create(h, w, CV_32F);
    ray_z.create(h, w, CV_32F);
    for (int i = 0; i < w * h; ++i) {
      ray_x.at<float>(i / w, i % w) = static_cast<float>(Camera().ray(i).x());
      ray_y.at<float>(i / w, i % w) = static_cast<float>(Camera().ray(i).y());
      ray_z.at<float>(i / w, i % w) = static_cast<float>(Camera().ray(i).z());
    }
  }
  int Run(const tof::RawCaptures& captures, double threshold) {
    const int w = captures.width, h = captures.height;
    for (int k = 0; k < 4; ++k) {
      cv::Mat raw(h, w, CV_16U, const_cast<std::uint16_t*>(captures.c[k].data()));
      raw.convertTo(c[k], CV_32F);
    }
    cv::subtract(c[0], c[2], s);
    cv::subtract(c[1], c[3], cc);
    cv::phase(cc, s, phase);  // atan2(C0 − C2, C1 − C3) in [0, 2π)
    cv::magnitude(s, cc, amplitude);
    amplitude *= 0.5;
    const double k = tofarm::common::kSpeedOfLight / (4 * tofarm::common::kPi * 30e6);
    distance = phase * k;
    cv::multiply(distance, ray_x, x);
    cv::multiply(distance, ray_y, y);
    cv::multiply(distance, ray_z, z);
    cv::threshold(amplitude, mask, threshold, 255, cv::THRESH_BINARY);
    mask.convertTo(mask, CV_8U);
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    positions.clear();
    for (int l = 1; l < n; ++l) {
      const int area = stats.at<int>(l, cv::CC_STAT_AREA);
      if (area < 3 || area > 2000) continue;
      const int u0 = stats.at<int>(l, cv::CC_STAT_LEFT), v0 = stats.at<int>(l, cv::CC_STAT_TOP);
      const int u1 = u0 + stats.at<int>(l, cv::CC_STAT_WIDTH), v1 = v0 + stats.at<int>(l, cv::CC_STAT_HEIGHT);
      double sa = 0, su = 0, sv = 0;
      Vector3 sp = Vector3::Zero();
      double sp_w = 0;
      for (int v = v0; v < v1; ++v) {
        const int* lab = labels.ptr<int>(v);
        const float* a = amplitude.ptr<float>(v);
        const float* px = x.ptr<float>(v);
        const float* py = y.ptr<float>(v);
        const float* pz = z.ptr<float>(v);
        for (int u = u0; u < u1; ++u) {
          if (lab[u] != l) continue;
          sa += a[u];
          su += u * a[u];
          sv += v * a[u];
          if (std::isfinite(px[u])) {
            sp += a[u] * Vector3(px[u], py[u], pz[u]);
            sp_w += a[u];
          }
        }
      }
      pixels.emplace_back(su / sa, sv / sa);
      positions.push_back(sp / sp_w);
    }
    const targets::Identification id = targets::IdentifyTargets(positions, identification);
    pixels.clear();
    return id.identified();
  }
  std::vector<Vector3> positions;
  std::vector<Eigen::Vector2d> pixels;
  targets::IdentificationConfig identification;
};

void BM_OpenCvReference(benchmark::State& state) {
  cv::setNumThreads(1);
  const tof::RawCaptures& captures = Captures();
  OpenCvPipeline pipeline;
  int named = 0;
  for (auto _ : state) named += pipeline.Run(captures, 1500);
  if (named != static_cast<int>(state.iterations())) state.SkipWithError("targets not identified");
  Record(state, "");
}

void BM_DemodulateOnly(benchmark::State& state) {
  const tof::RawCaptures& captures = Captures();
  tof::Frame frame;
  for (auto _ : state) {
    tof::Demodulate(captures, Camera(), frame);
    benchmark::DoNotOptimize(frame.x.data());
  }
  Record(state, "");
}

// The parts, on a demodulated frame.
void BM_PartAutomaticThreshold(benchmark::State& state) {
  const tof::Frame frame = tof::Demodulate(Captures(), Camera());
  targets::SegmentationConfig cfg;
  for (auto _ : state) benchmark::DoNotOptimize(targets::AutomaticThreshold(frame, cfg));
  Record(state, "");
}
void BM_PartSegmentFixedThreshold(benchmark::State& state) {
  const tof::Frame frame = tof::Demodulate(Captures(), Camera());
  targets::SegmentationConfig cfg;
  cfg.threshold = 1500;
  targets::Segmenter seg(cfg);
  targets::Segmentation out;
  for (auto _ : state) {
    seg.Segment(frame, out);
    benchmark::DoNotOptimize(out.components.data());
  }
  Record(state, "");
}
void BM_PartCentroidsAndIdentification(benchmark::State& state) {
  const tof::Frame frame = tof::Demodulate(Captures(), Camera());
  targets::SegmentationConfig cfg;
  cfg.threshold = 1500;
  targets::Segmenter seg(cfg);
  const targets::Segmentation s = seg.Segment(frame);
  targets::CentroidEstimator est(Camera());
  targets::IdentificationConfig id;
  std::vector<Vector3> p;
  for (auto _ : state) {
    p.clear();
    for (const auto& c : s.components) p.push_back(est.Estimate(frame, s, c).p_C);
    benchmark::DoNotOptimize(targets::IdentifyTargets(p, id).status);
  }
  Record(state, "");
}
BENCHMARK(BM_PartAutomaticThreshold);
BENCHMARK(BM_PartSegmentFixedThreshold);
BENCHMARK(BM_PartCentroidsAndIdentification);
BENCHMARK(BM_TofarmTargetsFixedThreshold);
BENCHMARK(BM_TofarmTargetsAutoThreshold);
BENCHMARK(BM_OpenCvReference);
BENCHMARK(BM_DemodulateOnly);

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The ratios again, measured interleaved: rounds of 100 frames of each pipeline in turn, so
// that both see the same state of a shared machine; the median of the rounds' ratios.
void InterleavedRatios(int rounds) {
  const tof::RawCaptures& captures = Captures();
  targets::TargetFinder fixed(Camera(), FinderConfig(false)), automatic(Camera(), FinderConfig(true));
  OpenCvPipeline pipeline;
  tof::Frame frame;
  constexpr int kFrames = 100;
  auto time = [&](auto&& run) {
    const double t0 = ThreadCpuSeconds();
    for (int k = 0; k < kFrames; ++k) run();
    return (ThreadCpuSeconds() - t0) / kFrames;
  };
  auto ours = [&](targets::TargetFinder& finder) {
    return [&] {
      tof::Demodulate(captures, Camera(), frame);
      benchmark::DoNotOptimize(finder.Find(frame).targets.data());
    };
  };
  std::vector<double> r_fixed, r_auto;
  for (int round = 0; round < rounds; ++round) {
    const double t_fixed = time(ours(fixed));
    const double t_cv = time([&] { benchmark::DoNotOptimize(pipeline.Run(captures, 1500)); });
    const double t_auto = time(ours(automatic));
    r_fixed.push_back(t_cv / t_fixed);
    r_auto.push_back(t_cv / t_auto);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  auto range = [](const std::vector<double>& v) {
    return std::make_pair(*std::min_element(v.begin(), v.end()),
                          *std::max_element(v.begin(), v.end()));
  };
  const auto [f_lo, f_hi] = range(r_fixed);
  const auto [a_lo, a_hi] = range(r_auto);
  std::printf("interleaved, %d rounds of %d frames each (CPU time): OpenCV / tofarm median %.2fx "
              "fixed threshold (%.2f-%.2f; bar 3x: %s), %.2fx automatic (%.2f-%.2f; bar 3x: %s)\n",
              rounds, kFrames, median(r_fixed), f_lo, f_hi, median(r_fixed) >= 3 ? "pass" : "FAIL",
              median(r_auto), a_lo, a_hi, median(r_auto) >= 3 ? "pass" : "FAIL");
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  tofarm::bench::BestRunReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  // Frames/s of the best repetition (CPU time); NaN for a benchmark that did not run.
  auto rate = [&](const char* name) { return 1e9 / reporter.times(name).cpu_ns; };
  const double ref = rate("BM_OpenCvReference");
  std::printf("\ncaptures -> named targets, one 176x144 frame, one core:\n");
  for (const char* name : {"BM_TofarmTargetsFixedThreshold", "BM_TofarmTargetsAutoThreshold"}) {
    const double r = rate(name);
    if (std::isnan(r) || !(ref > 0)) continue;
    std::printf("  %-32s %9.0f frames/s  (bar 10000: %s)  %.2fx the OpenCV reference (%.0f frames/s; bar 3x: %s)\n",
                name, r, r >= 10000 ? "pass" : "FAIL", r / ref, ref, r / ref >= 3 ? "pass" : "FAIL");
  }
  if (const double r = rate("BM_DemodulateOnly"); !std::isnan(r)) {
    std::printf("  demodulation alone: %.0f frames/s\n", r);
  }
  InterleavedRatios(15);
  return 0;
}
