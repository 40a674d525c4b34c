// Centroid study on analytic discs (tofarm/targets/test/synthetic_disc.h): bias and noise
// of each 3D estimator (Eq. 6, ray-plane, filled Eq. 6, plane-area) for 28 mm discs over a
// grid of poses (distance, position in the image, tilt), with 0–3 saturated (NaN) pixels.
// Prints, per method and NaN count, the median and worst bias against the true centre and
// the per-axis noise of 50-frame averages; and the saturation figure: the robust
// estimator's bias with 1–3 NaN pixels beside plain Eq. 6's, with their ratio.
//
// Usage: centroid_study [--trials N] [--quick]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "tofarm/targets/centroid.h"
#include "tofarm/targets/segmentation.h"
#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace {

using tofarm::common::Vector3;
namespace targets = tofarm::targets;
namespace testing = tofarm::targets::testing;

struct Pose {
  Vector3 center;
  Vector3 normal;
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 20;
  bool quick = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--trials") && a + 1 < argc) trials = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--quick")) quick = true;
  }
  const tofarm::tof::CameraModel camera(tofarm::tof::Sr4000Config());
  std::vector<Pose> poses;
  std::mt19937_64 pose_rng(7);
  std::uniform_real_distribution<double> uni(0, 1);
  const int pose_count = quick ? 8 : 40;
  for (int k = 0; k < pose_count; ++k) {
    const double z = 0.7 + 0.4 * uni(pose_rng);
    const double x = (uni(pose_rng) - 0.5) * 0.6 * z;
    const double y = (uni(pose_rng) - 0.5) * 0.5 * z;
    const double tilt = tofarm::common::DegToRad(50.0 * uni(pose_rng));
    const double azimuth = 2 * tofarm::common::kPi * uni(pose_rng);
    poses.push_back({Vector3(x, y, z), testing::TiltedNormal(tilt, azimuth)});
  }
  const std::vector<targets::CentroidMethod> methods = {
      targets::CentroidMethod::kEq6, targets::CentroidMethod::kRayPlane,
      targets::CentroidMethod::kFilledEq6, targets::CentroidMethod::kPlaneArea};
  const int average = 50;
  // bias[method][nan] over poses (noise-free), noise[method] per axis (NaN-free).
  std::vector<std::vector<std::vector<double>>> bias(methods.size(),
                                                     std::vector<std::vector<double>>(4));
  std::vector<std::vector<double>> noise(methods.size(), std::vector<double>(3, 0.0));
  std::vector<std::vector<double>> sigma_reported(methods.size(), std::vector<double>(3, 0.0));
  int noise_samples = 0;
  std::mt19937_64 rng(11);
  for (const Pose& pose : poses) {
    testing::SyntheticScene scene;
    testing::SyntheticDisc disc;
    disc.center_C = pose.center;
    disc.normal_C = pose.normal;
    disc.radius = 0.014;
    scene.discs = {disc};
    scene.background_point_C = pose.center + Vector3(0, 0, 0.15);
    scene.range_sigma = 0.004;  // the SR4000's ±4 mm at the disc's reference amplitude
    scene.reference_amplitude = disc.amplitude_at_1m;
    const tofarm::tof::Frame clean = testing::RenderSyntheticFrame(camera, scene);
    targets::Segmenter segmenter;
    const targets::Segmentation seg0 = segmenter.Segment(clean);
    if (seg0.components.empty()) continue;
    const targets::Component& c0 = seg0.components[0];
    // Interior pixels (all 8 neighbours in the component), candidates for saturation.
    std::vector<int> interior;
    for (int k = 0; k < c0.area; ++k) {
      const int i = seg0.pixels[c0.first_pixel + k];
      const int u = i % clean.width, v = i / clean.width;
      int inside = 0;
      for (int kk = 0; kk < c0.area; ++kk) {
        const int j = seg0.pixels[c0.first_pixel + kk];
        if (std::abs(j % clean.width - u) <= 1 && std::abs(j / clean.width - v) <= 1) ++inside;
      }
      if (inside == 9) interior.push_back(i);
    }
    std::shuffle(interior.begin(), interior.end(), rng);
    for (int nan = 0; nan <= 3 && nan <= static_cast<int>(interior.size()); ++nan) {
      tofarm::tof::Frame f = clean;
      for (int q = 0; q < nan; ++q) {
        testing::Saturate(f, interior[q] % f.width, interior[q] / f.width, 100.0f);
      }
      const targets::Segmentation seg = segmenter.Segment(f);
      for (std::size_t m = 0; m < methods.size(); ++m) {
        targets::CentroidConfig cfg;
        cfg.method = methods[m];
        targets::CentroidEstimator est(camera, cfg);
        const auto obs = est.Estimate(f, seg, seg.components[0]);
        bias[m][nan].push_back((obs.p_C - pose.center).norm() * 1e3);
      }
    }
    // Noise of 50-frame averages.
    std::vector<std::vector<Vector3>> estimates(methods.size());
    std::vector<Vector3> sig(methods.size(), Vector3::Zero());
    for (int t = 0; t < trials; ++t) {
      const tofarm::tof::Frame f = testing::NoisyFrame(clean, camera, scene, rng, average);
      const targets::Segmentation seg = segmenter.Segment(f);
      if (seg.components.empty()) continue;
      for (std::size_t m = 0; m < methods.size(); ++m) {
        targets::CentroidConfig cfg;
        cfg.method = methods[m];
        targets::CentroidEstimator est(camera, cfg);
        const auto obs = est.Estimate(f, seg, seg.components[0]);
        estimates[m].push_back(obs.p_C);
        sig[m] += obs.sigma_C;
      }
    }
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const auto& e = estimates[m];
      if (e.size() < 2) continue;
      Vector3 mean = Vector3::Zero();
      for (const auto& p : e) mean += p;
      mean /= static_cast<double>(e.size());
      Vector3 var = Vector3::Zero();
      for (const auto& p : e) var += (p - mean).cwiseAbs2();
      var /= static_cast<double>(e.size() - 1);
      for (int a = 0; a < 3; ++a) {
        noise[m][a] += var(a);
        sigma_reported[m][a] += std::pow(sig[m](a) / static_cast<double>(e.size()), 2);
      }
    }
    ++noise_samples;
  }
  std::printf("centroid study: %zu poses of a 28 mm disc (0.7-1.1 m, tilt 0-50 deg), %d trials of "
              "%d-frame averages per pose, per-frame range sigma 4 mm at the disc's amplitude\n",
              poses.size(), trials, average);
  std::printf("%-11s | %-27s | %-27s | %-27s | %-27s | %-25s | %s\n", "method",
              "bias 0 NaN median/max mm", "bias 1 NaN median/max mm", "bias 2 NaN median/max mm",
              "bias 3 NaN median/max mm", "noise rms x,y,z mm", "reported sigma x,y,z mm");
  for (std::size_t m = 0; m < methods.size(); ++m) {
    std::printf("%-11s", targets::CentroidMethodName(methods[m]).c_str());
    for (int nan = 0; nan <= 3; ++nan) {
      const auto& b = bias[m][nan];
      std::printf(" | %12.4f / %-12.4f", Median(b), b.empty() ? NAN : *std::max_element(b.begin(), b.end()));
    }
    std::printf(" | %.4f %.4f %.4f", std::sqrt(noise[m][0] / noise_samples) * 1e3,
                std::sqrt(noise[m][1] / noise_samples) * 1e3, std::sqrt(noise[m][2] / noise_samples) * 1e3);
    std::printf("   | %.4f %.4f %.4f\n", std::sqrt(sigma_reported[m][0] / noise_samples) * 1e3,
                std::sqrt(sigma_reported[m][1] / noise_samples) * 1e3,
                std::sqrt(sigma_reported[m][2] / noise_samples) * 1e3);
  }
  // The saturation figure: robust (plane-area) vs Eq. 6 with 1-3 NaN pixels.
  const std::size_t robust = 3, eq6 = 0;
  std::printf("\nsaturation (28 mm disc, noise-free, median over poses):\n");
  for (int nan = 1; nan <= 3; ++nan) {
    const double rb = Median(bias[robust][nan]), eb = Median(bias[eq6][nan]);
    const double rmax = *std::max_element(bias[robust][nan].begin(), bias[robust][nan].end());
    std::printf("  %d NaN: plane-area bias %.4f mm (max %.4f, bar 0.3 mm: %s), Eq. 6 bias %.4f mm, "
                "Eq. 6 / plane-area = %.1fx\n",
                nan, rb, rmax, rmax <= 0.3 ? "pass" : "FAIL", eb, eb / rb);
  }
  return 0;
}
