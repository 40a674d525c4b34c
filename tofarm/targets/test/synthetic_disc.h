#pragma once
/// Analytic frames of flat discs in front of a background plane, for the targets tests and
/// the centroid studies in bench/. Each pixel is supersampled: every sub-ray hits the nearest
/// disc or the background, and the pixel's amplitude and range come from the sum of the
/// sub-rays' returns as phasors (so edge pixels mix disc and background as a real AMCW pixel
/// does: flying pixels). x, y, z lie along the camera model's pixel rays.

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/common/units.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::targets::testing {

struct SyntheticDisc {
  common::Vector3 center_C{0, 0, 0.9};
  common::Vector3 normal_C{0, 0, -1};  ///< facing the camera
  double radius = 0.014;
  double amplitude_at_1m = 2000;  ///< amplitude of a fully covered pixel at 1 m
};

struct SyntheticScene {
  std::vector<SyntheticDisc> discs;
  common::Vector3 background_point_C{0, 0, 1.2};
  common::Vector3 background_normal_C{0, 0, -1};
  double background_amplitude_at_1m = 60;
  /// For NoisyFrame: range noise of one frame's pixel whose amplitude is
  /// `reference_amplitude`; σ_d ∝ 1 / A, and the amplitude noise is A·σ_d / (c / 4πf).
  double range_sigma = 0;
  double reference_amplitude = 2000;
  int supersample = 8;  ///< sub-rays per pixel side
  double modulation_frequency_hz = 30e6;
};

/// The ray–plane distance along unit `ray`, or +inf when parallel or behind.
inline double RayPlane(const common::Vector3& ray, const common::Vector3& point,
                       const common::Vector3& normal) {
  const double nr = normal.dot(ray);
  if (std::abs(nr) < 1e-12) return std::numeric_limits<double>::infinity();
  const double t = normal.dot(point) / nr;
  return t > 0 ? t : std::numeric_limits<double>::infinity();
}

/// The SR4000's camera model, shared by the tests.
inline const tof::CameraModel& Sr4000Model() {
  static const tof::CameraModel camera(tof::Sr4000Config());
  return camera;
}

/// Renders the scene without noise.
inline tof::Frame RenderSyntheticFrame(const tof::CameraModel& camera, const SyntheticScene& scene) {
  using common::Vector2;
  using common::Vector3;
  tof::Frame f;
  f.Resize(camera.width(), camera.height());
  const double k_phase = 4 * common::kPi * scene.modulation_frequency_hz / common::kSpeedOfLight;
  const int w = camera.width(), h = camera.height();
  // Pixels near a disc are supersampled; others take one ray.
  std::vector<std::uint8_t> near(static_cast<std::size_t>(w) * h, 0);
  for (const SyntheticDisc& d : scene.discs) {
    const auto c = camera.Project(d.center_C);
    if (!c) continue;
    const double r_px = d.radius / d.center_C.z() * camera.intrinsics().fx / std::abs(d.normal_C.z()) + 3;
    for (int v = std::max(0, int(c->y() - r_px)); v <= std::min(h - 1, int(c->y() + r_px)); ++v) {
      for (int u = std::max(0, int(c->x() - r_px)); u <= std::min(w - 1, int(c->x() + r_px)); ++u) {
        near[static_cast<std::size_t>(v) * w + u] = 1;
      }
    }
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      const int s = near[i] ? scene.supersample : 1;
      std::complex<double> sum = 0;
      for (int a = 0; a < s; ++a) {
        for (int b = 0; b < s; ++b) {
          const Vector2 px(u + (b + 0.5) / s - 0.5, v + (a + 0.5) / s - 0.5);
          const Vector3 ray = s == 1 ? camera.ray(i) : camera.Unproject(px);
          double t = RayPlane(ray, scene.background_point_C, scene.background_normal_C);
          double amp = std::isfinite(t) ? scene.background_amplitude_at_1m *
                                              std::abs(scene.background_normal_C.dot(ray)) / (t * t)
                                        : 0.0;
          for (const SyntheticDisc& d : scene.discs) {
            const double td = RayPlane(ray, d.center_C, d.normal_C);
            if (td <= t && (ray * td - d.center_C).norm() <= d.radius) {
              t = td;
              amp = d.amplitude_at_1m / (td * td);
            }
          }
          if (std::isfinite(t)) sum += amp * std::polar(1.0, k_phase * t);
        }
      }
      sum /= static_cast<double>(s * s);
      double amplitude = std::abs(sum);
      double range = std::arg(sum);
      if (range < 0) range += 2 * common::kPi;
      range /= k_phase;
      f.amplitude[i] = static_cast<float>(amplitude);
      f.offset[i] = 0;
      f.distance[i] = static_cast<float>(range);
      const Vector3 p = camera.ray(i) * range;
      f.x[i] = static_cast<float>(p.x());
      f.y[i] = static_cast<float>(p.y());
      f.z[i] = static_cast<float>(p.z());
      f.flags[i] = tof::kPixelValid;
    }
  }
  return f;
}

/// A noisy copy of a clean frame: what averaging `average` frames with the scene's noise
/// gives (noise σ/√n), with the averaging statistics filled in as AverageFrames does
/// (count = n and the per-sample standard deviations) when `average` > 1.
inline tof::Frame NoisyFrame(const tof::Frame& clean, const tof::CameraModel& camera,
                             const SyntheticScene& scene, std::mt19937_64& rng, int average = 1) {
  tof::Frame f = clean;
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double range_per_radian =
      common::kSpeedOfLight / (4 * common::kPi * scene.modulation_frequency_hz);
  const int n = clean.pixel_count();
  const double root_n = std::sqrt(static_cast<double>(average));
  if (average > 1) {
    f.count.assign(static_cast<std::size_t>(n), static_cast<std::uint16_t>(average));
    f.distance_std.assign(static_cast<std::size_t>(n), 0.0f);
    f.x_std = f.y_std = f.z_std = f.amplitude_std = f.distance_std;
  }
  for (int i = 0; i < n; ++i) {
    const double amplitude = clean.amplitude[i];
    if (!(amplitude > 0) || !std::isfinite(clean.distance[i])) continue;
    const double sd = scene.range_sigma * scene.reference_amplitude / amplitude;
    const double sa = amplitude * sd / range_per_radian;
    const double range = clean.distance[i] + sd / root_n * gauss(rng);
    f.amplitude[i] = static_cast<float>(amplitude + sa / root_n * gauss(rng));
    f.distance[i] = static_cast<float>(range);
    const common::Vector3& r = camera.ray(i);
    f.x[i] = static_cast<float>(r.x() * range);
    f.y[i] = static_cast<float>(r.y() * range);
    f.z[i] = static_cast<float>(r.z() * range);
    if (average > 1) {
      f.distance_std[i] = static_cast<float>(sd);
      f.amplitude_std[i] = static_cast<float>(sa);
      f.x_std[i] = static_cast<float>(std::abs(r.x()) * sd);
      f.y_std[i] = static_cast<float>(std::abs(r.y()) * sd);
      f.z_std[i] = static_cast<float>(std::abs(r.z()) * sd);
    }
  }
  return f;
}

/// Marks pixel (u, v) saturated the way tof::Demodulate does: NaN distance and x, y, z.
inline void Saturate(tof::Frame& f, int u, int v, float reported_amplitude) {
  const int i = v * f.width + u;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  f.distance[i] = f.x[i] = f.y[i] = f.z[i] = nan;
  f.flags[i] = tof::kPixelSaturated;
  f.amplitude[i] = reported_amplitude;
}

/// A unit normal facing the camera, tilted from −z by `tilt` rad about an axis in the
/// image plane at angle `azimuth` rad.
inline common::Vector3 TiltedNormal(double tilt, double azimuth) {
  return common::Vector3(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth),
                         -std::cos(tilt));
}

}  // namespace tofarm::targets::testing
