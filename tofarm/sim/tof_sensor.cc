#include "tofarm/sim/tof_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tofarm/common/target_clones.h"
#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

using common::kPi;
using common::kSpeedOfLight;
using common::RigidTransform;
using common::Vector2;
using common::Vector3;

// Below this mean the shot noise is drawn exactly from a Poisson distribution; above it the
// Gaussian N(μ, μ) is used (its skewness 1/√μ < 0.2 there).
constexpr double kExactPoissonBelow = 30;
// Shortest P–Q distance in the multipath sum, m: keeps the 1/L² of neighbouring blocks finite.
constexpr double kMinMultipathDistance = 0.03;

std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// e^{iθ} for θ >= 0 by table lookup with linear interpolation between 4096 steps per turn:
// magnitude error < 3e-7, phase error < 1e-9 rad; about 5× faster than std::cos + std::sin.
struct PhasorTable {
  static constexpr int kSteps = 4096;
  double cos[kSteps + 1], sin[kSteps + 1];
  PhasorTable() {
    for (int i = 0; i <= kSteps; ++i) {
      cos[i] = std::cos(2 * kPi * i / kSteps);
      sin[i] = std::sin(2 * kPi * i / kSteps);
    }
  }
};

inline void UnitPhasor(double phase, double& c, double& s) {
  static const PhasorTable table;
  const double x = phase * (PhasorTable::kSteps / (2 * kPi));
  const auto whole = static_cast<std::int64_t>(x);
  const double t = x - static_cast<double>(whole);
  const int i = static_cast<int>(whole & (PhasorTable::kSteps - 1));
  c = table.cos[i] + t * (table.cos[i + 1] - table.cos[i]);
  s = table.sin[i] + t * (table.sin[i + 1] - table.sin[i]);
}

// Marsaglia & Tsang's ziggurat for the standard normal (J. Stat. Softw. 5(8), 2000), 128
// layers, fed from 64-bit words so the layer index and the value use different bits.
struct ZigguratTables {
  std::uint32_t k[128];
  double w[128], f[128];
  ZigguratTables() {
    const double m = 2147483648.0;  // 2^31
    const double v = 9.91256303526217e-3;
    double d = 3.442619855899, t = d;
    const double q = v / std::exp(-0.5 * d * d);
    k[0] = static_cast<std::uint32_t>((d / q) * m);
    k[1] = 0;
    w[0] = q / m;
    w[127] = d / m;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * d * d);
    for (int i = 126; i >= 1; --i) {
      d = std::sqrt(-2 * std::log(v / d + std::exp(-0.5 * d * d)));
      k[i + 1] = static_cast<std::uint32_t>((d / t) * m);
      t = d;
      f[i] = std::exp(-0.5 * d * d);
      w[i] = d / m;
    }
  }
};
constexpr double kZigguratR = 3.442619855899;

// The four noisy taps of pixels on the Gaussian path: mean m_k = dc ± (re', im') with
// (re', im') the phasor turned by the frame's jitter (cos_j, sin_j); electrons m_k + √(m_k +
// read²)·z_k (shot and read noise, one variate); counts = black + gain·electrons, rounded and
// clipped to [0, 65535]. z holds 4·n variates, tap k's at z[k·n + i]. Built with
// -ffp-contract=off, so every clone rounds alike.
TOFARM_TARGET_CLONES
void GaussianTaps(const float* __restrict dc, const float* __restrict re,
                  const float* __restrict im, const float* __restrict z, std::size_t n,
                  float cos_j, float sin_j, float read2, float black, float gain,
                  std::uint16_t* __restrict c0, std::uint16_t* __restrict c1,
                  std::uint16_t* __restrict c2, std::uint16_t* __restrict c3) {
  const float* z0 = z;
  const float* z1 = z + n;
  const float* z2 = z + 2 * n;
  const float* z3 = z + 3 * n;
  auto counts = [&](float mean, float zk) {
    const float e = mean + std::sqrt(mean + read2) * zk;
    // Rounded by truncation after adding 0.5: the value is clipped to [0, 65535.5) first.
    float v = black + gain * e + 0.5f;
    v = v > 0.0f ? v : 0.0f;
    v = v < 65535.0f ? v : 65535.0f;
    return static_cast<std::uint16_t>(static_cast<std::int32_t>(v));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const float r = re[i] * cos_j - im[i] * sin_j;
    const float m = re[i] * sin_j + im[i] * cos_j;
    // C_k = B + A·sin(φ + k·π/2): sin φ ↔ Im, cos φ ↔ Re.
    c0[i] = counts(dc[i] + m, z0[i]);
    c1[i] = counts(dc[i] + r, z1[i]);
    c2[i] = counts(dc[i] - m, z2[i]);
    c3[i] = counts(dc[i] - r, z3[i]);
  }
}

// Adds the light of one sub-ray that hit `hit` along the unit direction `dir_W` to `px`
// (`signal_scale`, `ambient_scale`: the sub-ray's share of the pixel's light; `phase_per_m`:
// the round-trip phase per metre of range) and returns the hit surface's diffuse albedo.
double AddSubRay(const SensorConfig& config, const RayHit& hit, const Vector3& dir_W, double signal_scale,
                 double ambient_scale, double phase_per_m, PixelSignal& px) {
  const double r = hit.distance;
  const double cos_theta = std::clamp(-dir_W.dot(hit.normal_W), 0.0, 1.0);
  double electrons, diffuse;
  if (hit.material.kind == Material::Kind::kRetroReflective) {
    electrons = signal_scale * hit.material.reflectivity * config.RetroFalloff(std::acos(cos_theta)) / (r * r);
    diffuse = config.retro_diffuse_reflectivity;
  } else {
    diffuse = hit.material.reflectivity;
    electrons = signal_scale * diffuse * cos_theta / (r * r);
  }
  double c, s_phase;
  UnitPhasor(phase_per_m * r, c, s_phase);
  px.active += electrons;
  px.ambient += ambient_scale * diffuse;
  px.re += electrons * c;
  px.im += electrons * s_phase;
  return diffuse;
}

// A range step within a pixel that makes it an edge pixel, m. With n >= 3 sub-rays a side
// the step is found in the second differences of 1/z along the sub-ray rows and columns
// (z = the depth in C): zero on any plane, however oblique (1/z is affine in the image
// coordinates), about Δz / z² across a step Δz, and a few µm on the arm's rounded parts.
constexpr double kEdgeStepM = 0.005;
// With n <= 2 (no second differences), the spread of the sub-rays' ranges instead: on a plane
// at θ from the view it is ≈ 4 mm · tan θ · (n − 1)/n at 1 m (the SR4000's pixel there), below
// this up to θ ≈ 84° for n = 2.
constexpr double kEdgeRangeSpreadM = 0.02;

}  // namespace

// What the n × n pass of Render saw of one pixel, for the edge refinement: whether its
// sub-rays all hit (or all missed) one material without a range step.
struct TofSensor::EdgeKey {
  int count = 0;
  bool mixed = false;  // hit and missed, or two materials
  bool step = false;   // a range step (CheckStep)
  bool hit = false;
  Material material;
  double r_min = 0, r_max = 0;
  void Add(const RayHit* h) {
    if (count++ == 0) {
      hit = h != nullptr;
      if (hit) {
        material = h->material;
        r_min = r_max = h->distance;
      }
      return;
    }
    if ((h != nullptr) != hit) {
      mixed = true;
      return;
    }
    if (h == nullptr) return;
    if (h->material.kind != material.kind || h->material.reflectivity != material.reflectivity) mixed = true;
    r_min = std::min(r_min, h->distance);
    r_max = std::max(r_max, h->distance);
  }
  // After the pixel's n × n sub-rays, `inverse_depth` holding their 1/z row by row.
  void CheckStep(const double* inverse_depth, int n) {
    if (mixed || !hit) return;
    if (n <= 2) {
      step = r_max - r_min > kEdgeRangeSpreadM;
      return;
    }
    const double centre = inverse_depth[(n / 2) * n + n / 2];
    const double limit = kEdgeStepM * centre * centre;
    for (int j = 0; j < n && !step; ++j) {
      for (int k = 1; k + 1 < n && !step; ++k) {
        const double* row = inverse_depth + j * n;
        step = std::abs(row[k - 1] - 2 * row[k] + row[k + 1]) > limit ||
               std::abs(inverse_depth[(k - 1) * n + j] - 2 * inverse_depth[k * n + j] + inverse_depth[(k + 1) * n + j]) > limit;
      }
    }
  }
  bool Mixed() const { return mixed || step; }
  // Two unmixed pixels see the same surface: both missed, or both hit one material (a range
  // step between them that hides from both pixels' grids is left as it is).
  bool SameSurface(const EdgeKey& o) const {
    if (hit != o.hit) return false;
    return !hit || (material.kind == o.material.kind && material.reflectivity == o.material.reflectivity);
  }
};

struct TofSensor::Hit {
  bool hit = false;
  Vector3 p_W = Vector3::Zero();  // hit point
  Vector3 n_W = Vector3::Zero();  // unit normal facing the camera
  double distance = 0;            // from the camera, m
  double diffuse = 0;             // diffuse albedo (retro sheeting: its diffuse reflectivity)
  double solid_angle = 0;         // of the pixel, sr
};

TofSensor::TofSensor(tof::CameraModel camera, SensorConfig config, std::uint64_t seed)
    : camera_(std::move(camera)), config_(std::move(config)) {
  config_.Validate();
  const int n = config_.supersampling;
  const int w = camera_.width(), h = camera_.height();
  sub_rays_C_.reserve(static_cast<std::size_t>(w) * h * n * n);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const Vector2 pixel(u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n);
          sub_rays_C_.push_back(n == 1 ? camera_.ray(v * w + u) : camera_.Unproject(pixel));
        }
      }
    }
  }
  if (config_.edge_supersampling > 0) {
    // The pixel corners' rays scaled to z = 1, for the edge refinement's sub-rays.
    corner_rays_C_.reserve(static_cast<std::size_t>(w + 1) * (h + 1));
    for (int v = 0; v <= h; ++v) {
      for (int u = 0; u <= w; ++u) {
        const Vector3 ray = camera_.Unproject(Vector2(u - 0.5, v - 0.5));
        corner_rays_C_.push_back(ray / ray.z());
      }
    }
  }
  Reseed(seed);
}

void TofSensor::Reseed(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& s : rng_) s = SplitMix64(x);
  normal_batch_.Reseed(seed);
  has_time_ = false;
}

// xoshiro256++ (Blackman & Vigna): fast, and the same sequence on every platform.
std::uint64_t TofSensor::NextBits() {
  const std::uint64_t result = Rotl(rng_[0] + rng_[3], 23) + rng_[0];
  const std::uint64_t t = rng_[1] << 17;
  rng_[2] ^= rng_[0];
  rng_[3] ^= rng_[1];
  rng_[1] ^= rng_[2];
  rng_[0] ^= rng_[3];
  rng_[2] ^= t;
  rng_[3] = Rotl(rng_[3], 45);
  return result;
}

double TofSensor::NextUniform() {
  return (static_cast<double>(NextBits() >> 11) + 0.5) * 0x1.0p-53;
}

double TofSensor::NextNormal() {
  static const ZigguratTables z;
  for (;;) {
    const std::uint64_t bits = NextBits();
    const int layer = static_cast<int>(bits & 127);
    const auto h = static_cast<std::int32_t>(bits >> 32);
    const double x = h * z.w[layer];
    const std::uint32_t magnitude =
        h < 0 ? 0u - static_cast<std::uint32_t>(h) : static_cast<std::uint32_t>(h);
    if (magnitude < z.k[layer]) return x;  // inside the layer's rectangle: ~99% of draws
    if (layer == 0) {                      // the tail beyond r
      double tx, ty;
      do {
        tx = -std::log(NextUniform()) / kZigguratR;
        ty = -std::log(NextUniform());
      } while (ty + ty < tx * tx);
      return h > 0 ? kZigguratR + tx : -kZigguratR - tx;
    }
    if (z.f[layer] + NextUniform() * (z.f[layer - 1] - z.f[layer]) < std::exp(-0.5 * x * x)) {
      return x;
    }
  }
}

void TofSensor::Render(const RayCaster& world, const RigidTransform& X_WC) {
  const int w = camera_.width(), h = camera_.height();
  const int n = config_.supersampling;
  const int per_pixel = n * n;
  const double t_ms = config_.integration_time_ms;
  // Per sub-ray share of the pixel's light.
  const double signal_scale = config_.signal_electrons_per_ms * t_ms / per_pixel;
  const double ambient_scale = config_.ambient_electrons_per_ms * t_ms / per_pixel;
  const double phase_per_m = 4 * kPi * camera_.config().modulation_frequency_hz / kSpeedOfLight;
  const Eigen::Matrix3d R_WC = X_WC.linear();
  const Vector3 p_WC = X_WC.translation();
  const auto& intrinsics = camera_.intrinsics();
  // The representative sub-ray of a pixel (for multipath): the one nearest its centre.
  const int centre_sub = (n / 2) * n + n / 2;

  signals_.assign(static_cast<std::size_t>(w) * h, PixelSignal{});
  std::vector<Hit> hits;
  if (config_.multipath) hits.assign(signals_.size(), Hit{});
  const bool refine = config_.edge_supersampling > 0;
  std::vector<EdgeKey> keys;
  std::vector<double> inverse_depth;
  if (refine) {
    keys.assign(signals_.size(), EdgeKey{});
    inverse_depth.assign(static_cast<std::size_t>(per_pixel), 0.0);
  }
  rays_cast_ = 0;
  refined_pixels_ = 0;
  for (int i = 0; i < w * h; ++i) {
    PixelSignal& px = signals_[static_cast<std::size_t>(i)];
    const Vector3* rays = &sub_rays_C_[static_cast<std::size_t>(i) * per_pixel];
    for (int s = 0; s < per_pixel; ++s) {
      const Vector3 dir_W = R_WC * rays[s];
      const std::optional<RayHit> hit = world.Cast(p_WC, dir_W);
      ++rays_cast_;
      const bool valid = hit && hit->distance > 0;
      if (refine) {
        keys[static_cast<std::size_t>(i)].Add(valid ? &*hit : nullptr);
        inverse_depth[static_cast<std::size_t>(s)] = valid ? 1 / (hit->distance * rays[s].z()) : 0.0;
      }
      if (!valid) continue;
      const double r = hit->distance;
      const double diffuse = AddSubRay(config_, *hit, dir_W, signal_scale, ambient_scale, phase_per_m, px);
      if (config_.multipath && s == centre_sub) {
        Hit& m = hits[static_cast<std::size_t>(i)];
        m.hit = true;
        m.p_W = p_WC + r * dir_W;
        m.n_W = hit->normal_W;
        m.distance = r;
        m.diffuse = diffuse;
        const double z = rays[s].z();
        m.solid_angle = z * z * z / (intrinsics.fx * intrinsics.fy);
      }
    }
    if (refine) keys[static_cast<std::size_t>(i)].CheckStep(inverse_depth.data(), n);
  }
  if (refine) RefineEdges(world, X_WC, keys);
  if (config_.multipath) AddMultipath(hits);
  PrepareCapture();
}

void TofSensor::RefineEdges(const RayCaster& world, const RigidTransform& X_WC, const std::vector<EdgeKey>& keys) {
  const int w = camera_.width(), h = camera_.height();
  const int m = config_.edge_supersampling;
  const double t_ms = config_.integration_time_ms;
  const double signal_scale = config_.signal_electrons_per_ms * t_ms / (m * m);
  const double ambient_scale = config_.ambient_electrons_per_ms * t_ms / (m * m);
  const double phase_per_m = 4 * kPi * camera_.config().modulation_frequency_hz / kSpeedOfLight;
  const Eigen::Matrix3d R_WC = X_WC.linear();
  const Vector3 p_WC = X_WC.translation();
  // Flag first (from the n × n keys alone), then cast: a pixel is refined when its sub-rays
  // saw more than one surface, or when it saw one surface and an unmixed 8-neighbour another
  // (an edge between its outer sub-rays and its border).
  std::vector<std::uint32_t> flagged;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const EdgeKey& key = keys[static_cast<std::size_t>(v * w + u)];
      bool refine = key.Mixed();
      for (int dv = -1; dv <= 1 && !refine; ++dv) {
        for (int du = -1; du <= 1 && !refine; ++du) {
          const int uu = u + du, vv = v + dv;
          if ((du == 0 && dv == 0) || uu < 0 || uu >= w || vv < 0 || vv >= h) continue;
          const EdgeKey& other = keys[static_cast<std::size_t>(vv * w + uu)];
          refine = !other.Mixed() && !key.SameSurface(other);
        }
      }
      if (refine) flagged.push_back(static_cast<std::uint32_t>(v * w + u));
    }
  }
  // A sub-ray's direction: the bilinear blend of its pixel's corner rays in the plane z = 1,
  // normalised. Exact for the pinhole (x/z, y/z are affine in u, v); with lens distortion it
  // leaves out the distortion's curvature within one pixel (CameraModel::Unproject per sub-ray
  // took about twice a cast of the default scene: sim_bench).
  for (const std::uint32_t i : flagged) {
    const int u = static_cast<int>(i) % w, v = static_cast<int>(i) / w;
    const std::size_t c00 = static_cast<std::size_t>(v) * (w + 1) + u;
    const Vector3 &r00 = corner_rays_C_[c00], &r10 = corner_rays_C_[c00 + 1];
    const Vector3 &r01 = corner_rays_C_[c00 + w + 1], &r11 = corner_rays_C_[c00 + w + 2];
    PixelSignal px;
    for (int j = 0; j < m; ++j) {
      const double t = (j + 0.5) / m;
      const Vector3 left = (1 - t) * r00 + t * r01, right = (1 - t) * r10 + t * r11;
      for (int k = 0; k < m; ++k) {
        const double s = (k + 0.5) / m;
        const Vector3 dir_W = R_WC * ((1 - s) * left + s * right).normalized();
        const std::optional<RayHit> hit = world.Cast(p_WC, dir_W);
        ++rays_cast_;
        if (hit && hit->distance > 0) AddSubRay(config_, *hit, dir_W, signal_scale, ambient_scale, phase_per_m, px);
      }
    }
    signals_[i] = px;
  }
  refined_pixels_ = flagged.size();
}

void TofSensor::SetIntegrationTime(double integration_time_ms) {
  SensorConfig changed = config_;
  changed.integration_time_ms = integration_time_ms;
  changed.Validate();
  const double scale = integration_time_ms / config_.integration_time_ms;
  config_ = changed;
  if (signals_.empty()) return;
  for (PixelSignal& px : signals_) {
    px.active *= scale;
    px.ambient *= scale;
    px.re *= scale;
    px.im *= scale;
  }
  PrepareCapture();
}

// Scattering inside the camera (Mure-Dubois & Hügli 2007; Kavli et al. 2008): a fraction ε of
// every pixel's light, complex signal and offset alike, is spread by a normalised separable
// two-sided exponential PSF, a^|k| per pixel step along each axis (a = e^{−1/ℓ}), by one
// forward and one backward first-order recursion per row and column (light that would land
// outside the image is lost). Then each pixel's phasor is turned by the range error of its
// measured range and amplitude (SensorConfig::RangeError).
void TofSensor::ApplyRenderErrors() {
  if (!config_.has_render_errors()) {
    effective_.clear();
    return;
  }
  effective_ = signals_;
  const int w = camera_.width(), h = camera_.height();
  if (config_.scattering_fraction > 0) {
    const double eps = config_.scattering_fraction;
    const double a = std::exp(-1.0 / config_.scattering_length_px);
    const double norm = (1 - a) / (1 + a);  // Σ_k a^|k| = (1 + a)/(1 − a)
    std::vector<double> line, fwd;
    auto blur = [&](std::vector<double>& f) {
      // Rows, then columns: each line becomes norm · Σ_k a^|k| f[i+k].
      auto pass = [&](int count, int length, auto index) {
        line.resize(static_cast<std::size_t>(length));
        fwd.resize(static_cast<std::size_t>(length));
        for (int l = 0; l < count; ++l) {
          double acc = 0;
          for (int i = 0; i < length; ++i) {
            acc = f[index(l, i)] + a * acc;
            fwd[static_cast<std::size_t>(i)] = acc;
          }
          acc = 0;
          for (int i = length - 1; i >= 0; --i) {
            const double x = f[index(l, i)];
            line[static_cast<std::size_t>(i)] = fwd[static_cast<std::size_t>(i)] + a * acc;
            acc = x + a * acc;
          }
          for (int i = 0; i < length; ++i) f[index(l, i)] = norm * line[static_cast<std::size_t>(i)];
        }
      };
      pass(h, w, [w](int v, int u) { return static_cast<std::size_t>(v * w + u); });
      pass(w, h, [w](int u, int v) { return static_cast<std::size_t>(v * w + u); });
    };
    const std::size_t n = signals_.size();
    std::vector<double> channel[4];
    for (auto& c : channel) c.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      channel[0][i] = signals_[i].active;
      channel[1][i] = signals_[i].ambient;
      channel[2][i] = signals_[i].re;
      channel[3][i] = signals_[i].im;
    }
    for (auto& c : channel) blur(c);
    for (std::size_t i = 0; i < n; ++i) {
      PixelSignal& px = effective_[i];
      px.active = (1 - eps) * px.active + eps * channel[0][i];
      px.ambient = (1 - eps) * px.ambient + eps * channel[1][i];
      px.re = (1 - eps) * px.re + eps * channel[2][i];
      px.im = (1 - eps) * px.im + eps * channel[3][i];
    }
  }
  const double phase_per_m = 4 * kPi * camera_.config().modulation_frequency_hz / kSpeedOfLight;
  const double contrast = config_.demodulation_contrast;
  for (PixelSignal& px : effective_) {
    const double magnitude = std::hypot(px.re, px.im);
    if (!(magnitude > 0)) continue;
    double phase = std::atan2(px.im, px.re);
    if (phase < 0) phase += 2 * kPi;
    const double error = config_.RangeError(phase / phase_per_m, contrast * magnitude);
    const double c = std::cos(phase_per_m * error), s = std::sin(phase_per_m * error);
    const double re = px.re * c - px.im * s;
    px.im = px.re * s + px.im * c;
    px.re = re;
  }
}

void TofSensor::PrepareCapture() {
  ApplyRenderErrors();
  const std::vector<PixelSignal>& signals = effective_signals();
  const std::size_t n = signals.size();
  const double contrast = config_.demodulation_contrast;
  const double full_well = config_.full_well_electrons;
  tap_dc_.resize(n);
  tap_re_.resize(n);
  tap_im_.resize(n);
  exact_pixels_.clear();
  std::vector<std::uint8_t> exact;
  const bool wander = config_.has_mount_wander();
  if (wander) exact.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const PixelSignal& px = signals[i];
    const double dc = px.active + px.ambient;
    const double re = contrast * px.re, im = contrast * px.im;
    tap_dc_[i] = static_cast<float>(dc);
    tap_re_[i] = static_cast<float>(re);
    tap_im_[i] = static_cast<float>(im);
    // Every tap's mean lies in [dc − |a|, dc + |a|] whatever the jitter turns the phasor a
    // by; Tap() uses one Gaussian variate exactly when the mean is at least
    // kExactPoissonBelow and 8σ below the full well.
    const double a = std::hypot(re, im);
    const double lo = dc - a, hi = dc + a;
    if (!config_.shot_noise || lo < kExactPoissonBelow || hi + 8 * std::sqrt(hi) >= full_well) {
      if (wander) {
        exact[i] = 1;
      } else {
        exact_pixels_.push_back(static_cast<std::uint32_t>(i));
      }
    }
  }
  if (wander) {
    // A shifted pixel mixes its neighbours' means: it needs the exact model when any pixel of
    // its 3 × 3 neighbourhood does (the wander stays below a pixel, ShiftTaps).
    const int w = camera_.width(), h = camera_.height();
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        bool any = false;
        for (int dv = -1; dv <= 1 && !any; ++dv) {
          for (int du = -1; du <= 1 && !any; ++du) {
            const int uu = std::clamp(u + du, 0, w - 1), vv = std::clamp(v + dv, 0, h - 1);
            any = exact[static_cast<std::size_t>(vv * w + uu)] != 0;
          }
        }
        if (any) exact_pixels_.push_back(static_cast<std::uint32_t>(v * w + u));
      }
    }
    base_dc_ = tap_dc_;
    base_re_ = tap_re_;
    base_im_ = tap_im_;
    ShiftTaps();
  }
}

// The Ornstein–Uhlenbeck angles at `time_s`: exact update over the time since the last frame
// (the first frame draws them from the stationary distribution).
void TofSensor::AdvanceWander(double time_s) {
  const double sp = config_.mount_wander_pan_urad * 1e-6, st = config_.mount_wander_tilt_urad * 1e-6;
  if (!has_time_) {
    wander_pan_ = sp * NextNormal();
    wander_tilt_ = st * NextNormal();
  } else {
    const double dt = std::max(time_s - last_time_s_, 0.0);
    const double rho = std::exp(-dt / config_.mount_wander_correlation_time_s);
    const double keep = std::sqrt(std::max(1 - rho * rho, 0.0));
    wander_pan_ = rho * wander_pan_ + keep * sp * NextNormal();
    wander_tilt_ = rho * wander_tilt_ + keep * st * NextNormal();
  }
  // A small pan β about y_C moves the image by f_x·β pixels, a tilt α about x_C by f_y·α;
  // kept below a pixel (the exact-pixel set is dilated by one).
  const auto& k = camera_.intrinsics();
  wander_shift_px_ = common::Vector2(std::clamp(k.fx * wander_pan_, -0.99, 0.99),
                                     std::clamp(k.fy * wander_tilt_, -0.99, 0.99));
}

// The tap means of the image shifted by wander_shift_px_: out(u, v) = base(u − s_u, v − s_v),
// bilinear, edge pixels repeated.
void TofSensor::ShiftTaps() {
  const int w = camera_.width(), h = camera_.height();
  const double su = wander_shift_px_.x(), sv = wander_shift_px_.y();
  // Source offsets: the sample at u − s_u lies between u0 = u − (s_u > 0) and u0 + 1.
  const int du = su > 0 ? -1 : 0, dv = sv > 0 ? -1 : 0;
  const float fu = static_cast<float>(su > 0 ? 1 - su : -su);  // weight of u0 + 1
  const float fv = static_cast<float>(sv > 0 ? 1 - sv : -sv);
  const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
  auto shift = [&](const std::vector<float>& in, std::vector<float>& out) {
    out.resize(in.size());
    for (int v = 0; v < h; ++v) {
      const int v0 = std::clamp(v + dv, 0, h - 1), v1 = std::clamp(v + dv + 1, 0, h - 1);
      const float* r0 = &in[static_cast<std::size_t>(v0 * w)];
      const float* r1 = &in[static_cast<std::size_t>(v1 * w)];
      float* o = &out[static_cast<std::size_t>(v * w)];
      for (int u = 0; u < w; ++u) {
        const int u0 = std::clamp(u + du, 0, w - 1), u1 = std::clamp(u + du + 1, 0, w - 1);
        o[u] = w00 * r0[u0] + w10 * r0[u1] + w01 * r1[u0] + w11 * r1[u1];
      }
    }
  };
  shift(base_dc_, tap_dc_);
  shift(base_re_, tap_re_);
  shift(base_im_, tap_im_);
}

void TofSensor::CapturePixelExact(std::size_t i, double c, double s, tof::RawCaptures& out) {
  double dc, re, im;
  if (config_.has_mount_wander()) {  // the shifted tap means (contrast applied)
    dc = tap_dc_[i];
    re = tap_re_[i] * c - tap_im_[i] * s;
    im = tap_re_[i] * s + tap_im_[i] * c;
  } else {
    const PixelSignal& px = effective_signals()[i];
    const double contrast = config_.demodulation_contrast;
    dc = px.active + px.ambient;
    re = contrast * (px.re * c - px.im * s);
    im = contrast * (px.re * s + px.im * c);
  }
  // C_k = B + A·sin(φ + k·π/2): sin φ ↔ Im, cos φ ↔ Re.
  out.c[0][i] = ToCounts(Tap(dc + im));
  out.c[1][i] = ToCounts(Tap(dc + re));
  out.c[2][i] = ToCounts(Tap(dc - im));
  out.c[3][i] = ToCounts(Tap(dc - re));
}

// Single-bounce multipath by virtual point lights (as CamSim's reflective shadow maps):
// the pixels of each source block B×B form one Lambertian light at their flux-weighted hit
// point, carrying the source flux it intercepts (I·ρ·Ω per pixel); each receiver block gets
//   E/I = Σ_Q ρ_Q·Ω_Q·cos θ_Q·cos θ_P / (π·|PQ|²)
// with the phase of the path r_Q + |PQ|; every pixel of the block then returns
// signal·t·ρ_P·E/I with the extra phase of its own leg r_P. No visibility test between P and
// Q, so light is also taken through occluders (an over-estimate, documented).
void TofSensor::AddMultipath(const std::vector<Hit>& hits) {
  const int w = camera_.width(), h = camera_.height();
  const double f = camera_.config().modulation_frequency_hz;
  const double phase_per_path_m = 2 * kPi * f / kSpeedOfLight;  // one-way path length
  const double signal_per_pixel = config_.signal_electrons_per_ms * config_.integration_time_ms;

  struct Source {
    Vector3 p_W, n_W;
    double flux, distance;
  };
  std::vector<Source> sources;
  const int sb = config_.multipath_source_block_px;
  for (int v0 = 0; v0 < h; v0 += sb) {
    for (int u0 = 0; u0 < w; u0 += sb) {
      Source src{Vector3::Zero(), Vector3::Zero(), 0, 0};
      for (int v = v0; v < std::min(h, v0 + sb); ++v) {
        for (int u = u0; u < std::min(w, u0 + sb); ++u) {
          const Hit& q = hits[static_cast<std::size_t>(v * w + u)];
          if (!q.hit) continue;
          const double flux = q.diffuse * q.solid_angle;
          src.p_W += flux * q.p_W;
          src.n_W += flux * q.n_W;
          src.distance += flux * q.distance;
          src.flux += flux;
        }
      }
      if (!(src.flux > 0) || !(src.n_W.norm() > 1e-9 * src.flux)) continue;
      src.p_W /= src.flux;
      src.distance /= src.flux;
      src.n_W.normalize();
      sources.push_back(src);
    }
  }

  const int rb = config_.multipath_receiver_block_px;
  for (int v0 = 0; v0 < h; v0 += rb) {
    for (int u0 = 0; u0 < w; u0 += rb) {
      Vector3 p_W = Vector3::Zero(), n_W = Vector3::Zero();
      int count = 0;
      for (int v = v0; v < std::min(h, v0 + rb); ++v) {
        for (int u = u0; u < std::min(w, u0 + rb); ++u) {
          const Hit& q = hits[static_cast<std::size_t>(v * w + u)];
          if (!q.hit) continue;
          p_W += q.p_W;
          n_W += q.n_W;
          ++count;
        }
      }
      if (count == 0 || !(n_W.norm() > 1e-9)) continue;
      p_W /= count;
      n_W.normalize();
      double e_sum = 0, m_re = 0, m_im = 0;
      for (const Source& src : sources) {
        const Vector3 d = src.p_W - p_W;
        const double length = std::max(d.norm(), kMinMultipathDistance);
        const double cos_p = n_W.dot(d) / length;
        const double cos_q = -src.n_W.dot(d) / length;
        if (cos_p <= 0 || cos_q <= 0) continue;
        const double e = src.flux * cos_p * cos_q / (kPi * length * length);
        double c, s;
        UnitPhasor(phase_per_path_m * (src.distance + length), c, s);
        e_sum += e;
        m_re += e * c;
        m_im += e * s;
      }
      if (!(e_sum > 0)) continue;
      for (int v = v0; v < std::min(h, v0 + rb); ++v) {
        for (int u = u0; u < std::min(w, u0 + rb); ++u) {
          const std::size_t i = static_cast<std::size_t>(v * w + u);
          const Hit& q = hits[i];
          if (!q.hit) continue;
          const double scale = signal_per_pixel * q.diffuse;
          double c, s;
          UnitPhasor(phase_per_path_m * q.distance, c, s);
          PixelSignal& px = signals_[i];
          px.active += scale * e_sum;
          px.re += scale * (m_re * c - m_im * s);
          px.im += scale * (m_re * s + m_im * c);
        }
      }
    }
  }
}

std::uint16_t TofSensor::ToCounts(double electrons) const {
  const double counts =
      config_.black_level_counts + config_.conversion_gain_counts_per_electron * electrons;
  return static_cast<std::uint16_t>(std::clamp(std::floor(counts + 0.5), 0.0, 65535.0));
}

// One tap: shot noise, full-well clip, read noise. Electrons (may be < 0 from read noise).
double TofSensor::Tap(double mean) {
  const double full_well = config_.full_well_electrons;
  const double read = config_.read_noise_electrons;
  if (!config_.shot_noise) return std::min(mean, full_well) + read * NextNormal();
  if (mean >= kExactPoissonBelow) {
    const double sd = std::sqrt(mean);
    if (mean + 8 * sd < full_well) {  // the clip cannot act: one variate for shot + read
      return mean + std::sqrt(mean + read * read) * NextNormal();
    }
    return std::min(mean + sd * NextNormal(), full_well) + read * NextNormal();
  }
  // Exact Poisson by multiplying uniforms (Knuth), for small means only.
  const double limit = std::exp(-mean);
  int k = 0;
  double p = NextUniform();
  while (p > limit) {
    ++k;
    p *= NextUniform();
  }
  return std::min(static_cast<double>(k), full_well) + read * NextNormal();
}

void TofSensor::Capture(tof::RawCaptures& out) {
  Capture(out, has_time_ ? last_time_s_ + 0.02 : 0.0);
}

void TofSensor::Capture(tof::RawCaptures& out, double time_s) {
  if (!has_render()) throw std::logic_error("TofSensor::Capture: Render() was not called");
  const int w = camera_.width(), h = camera_.height();
  if (out.width != w || out.height != h) out.Resize(w, h);
  double c = 1, s = 0;
  const double phase_per_m = 4 * kPi * camera_.config().modulation_frequency_hz / kSpeedOfLight;
  // The frame's common range offset: the jitter, plus the warm-up drift when it is on.
  double phase = 0;
  if (config_.range_jitter_mm > 0) phase = phase_per_m * config_.range_jitter_mm * 1e-3 * NextNormal();
  if (config_.warm_up_drift_mm != 0) phase += phase_per_m * config_.WarmUpDrift(time_s);
  if (phase != 0) {
    c = std::cos(phase);
    s = std::sin(phase);
  }
  if (config_.has_mount_wander()) {
    AdvanceWander(time_s);
    ShiftTaps();
  }
  last_time_s_ = time_s;
  has_time_ = true;
  // Every pixel through the vectorised Gaussian path, then the few that need the exact
  // per-tap model (dark pixels, pixels near saturation) again through it.
  const std::size_t n = signals_.size();
  normals_.resize(4 * n);
  normal_batch_.Fill(normals_.data(), normals_.size());
  GaussianTaps(tap_dc_.data(), tap_re_.data(), tap_im_.data(), normals_.data(), n,
               static_cast<float>(c), static_cast<float>(s),
               static_cast<float>(config_.read_noise_electrons * config_.read_noise_electrons),
               static_cast<float>(config_.black_level_counts),
               static_cast<float>(config_.conversion_gain_counts_per_electron), out.c[0].data(),
               out.c[1].data(), out.c[2].data(), out.c[3].data());
  for (const std::uint32_t i : exact_pixels_) CapturePixelExact(i, c, s, out);
}

tof::RawCaptures TofSensor::Capture() {
  tof::RawCaptures out;
  Capture(out);
  return out;
}

tof::RawCaptures TofSensor::ExpectedCaptures() const {
  if (!has_render()) {
    throw std::logic_error("TofSensor::ExpectedCaptures: Render() was not called");
  }
  tof::RawCaptures out;
  out.Resize(camera_.width(), camera_.height());
  const double contrast = config_.demodulation_contrast;
  const double full_well = config_.full_well_electrons;
  const std::vector<PixelSignal>& signals = effective_signals();
  for (std::size_t i = 0; i < signals.size(); ++i) {
    const PixelSignal& px = signals[i];
    const double dc = px.active + px.ambient;
    const double re = contrast * px.re, im = contrast * px.im;
    out.c[0][i] = ToCounts(std::min(dc + im, full_well));
    out.c[1][i] = ToCounts(std::min(dc + re, full_well));
    out.c[2][i] = ToCounts(std::min(dc - im, full_well));
    out.c[3][i] = ToCounts(std::min(dc - re, full_well));
  }
  return out;
}

}  // namespace tofarm::sim
