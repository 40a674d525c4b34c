#include "tofarm/sim/tof_sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "tofarm/common/units.h"
#include "tofarm/sim/analytic_caster.h"
#include "tofarm/tof/amcw.h"

namespace tofarm::sim {
namespace {

using common::RigidTransform;
using common::Vector3;

Material Lambertian(double albedo) { return {Material::Kind::kLambertian, albedo}; }
Material Retro(double gain) { return {Material::Kind::kRetroReflective, gain}; }

// The camera at W's origin looking along W's +z (so C = W): a fronto-parallel plane at depth z
// is the plane z = const.
const RigidTransform kIdentity = RigidTransform::Identity();

tof::CameraModel Sr4000() { return tof::CameraModel(tof::Sr4000Config()); }

// A small camera for the slower Monte Carlo tests: the SR4000's focal length, 64 × 48 pixels.
tof::CameraModel SmallCamera() {
  tof::CameraConfig c = tof::Sr4000Config();
  c.intrinsics.width = 64;
  c.intrinsics.height = 48;
  c.intrinsics.cx = 31.5;
  c.intrinsics.cy = 23.5;
  return tof::CameraModel(c);
}

AnalyticCaster FrontoParallelWall(double depth, double albedo) {
  AnalyticCaster world;
  world.AddPlane({0, 0, depth}, {0, 0, 1}, Lambertian(albedo));
  return world;
}

double Modulation(const TofSensor& sensor) {
  return sensor.camera().config().modulation_frequency_hz;
}

// The noise-free expectation of pixel i in electrons.
PixelExpectation Expected(const TofSensor& sensor, int i) {
  const PixelSignal& p = sensor.signals()[static_cast<std::size_t>(i)];
  return {sensor.config().demodulation_contrast * std::hypot(p.re, p.im), p.active + p.ambient};
}

// Per-pixel temporal statistics of the demodulated distance over `frames` noisy frames.
struct TemporalStats {
  std::vector<double> mean, variance;  // variance with n − 1
  int saturated_pixels = 0;
};

TemporalStats Collect(TofSensor& sensor, int frames) {
  const int n = sensor.camera().pixel_count();
  std::vector<double> sum(n, 0), sum2(n, 0), ref(n, 0);
  tof::RawCaptures raw;
  tof::Frame frame;
  TemporalStats stats;
  std::vector<bool> saturated(n, false);
  for (int f = 0; f < frames; ++f) {
    sensor.Capture(raw);
    tof::Demodulate(raw, sensor.camera(), frame);
    for (int i = 0; i < n; ++i) {
      if (frame.flags[i] & tof::kPixelSaturated) saturated[i] = true;
      if (f == 0) ref[i] = frame.distance[i];
      const double d = frame.distance[i] - ref[i];  // shifted for numerical accuracy
      sum[i] += d;
      sum2[i] += d * d;
    }
  }
  stats.mean.resize(n);
  stats.variance.resize(n);
  for (int i = 0; i < n; ++i) {
    const double m = sum[i] / frames;
    stats.mean[i] = ref[i] + m;
    stats.variance[i] = (sum2[i] - frames * m * m) / (frames - 1);
    stats.saturated_pixels += saturated[i];
  }
  return stats;
}

// Ratio of the measured per-pixel noise to PredictedRangeSigma, pooled over all pixels.
double NoiseRatio(const SensorConfig& config, double depth, double albedo, int frames) {
  TofSensor sensor(SmallCamera(), config, 7);
  const AnalyticCaster world = FrontoParallelWall(depth, albedo);
  sensor.Render(world, kIdentity);
  const TemporalStats stats = Collect(sensor, frames);
  EXPECT_EQ(stats.saturated_pixels, 0);
  double sum = 0;
  const int n = sensor.camera().pixel_count();
  for (int i = 0; i < n; ++i) {
    const PixelExpectation e = Expected(sensor, i);
    const double sigma = PredictedRangeSigma(config, e, Modulation(sensor));
    sum += stats.variance[i] / (sigma * sigma);
  }
  return std::sqrt(sum / n);
}

TEST(TofSensorTest, PerPixelNoiseMatchesTheFormula) {
  // Three regimes: shot-noise limited, read-noise limited, and with range jitter on top.
  SensorConfig config;
  config.range_jitter_mm = 0;
  config.supersampling = 1;
  const double shot = NoiseRatio(config, 1.5, 0.5, 40);
  config.integration_time_ms = 1.0;
  const double read = NoiseRatio(config, 2.0, 0.2, 40);
  config.integration_time_ms = 8.0;
  config.range_jitter_mm = 2.0;
  const double jitter = NoiseRatio(config, 1.5, 0.5, 40);
  std::printf("measured / predicted sigma: shot-limited %.4f, read-limited %.4f, jitter %.4f\n",
              shot, read, jitter);
  EXPECT_NEAR(shot, 1.0, 0.05);
  EXPECT_NEAR(read, 1.0, 0.05);
  // The jitter is common to all pixels of a frame: 40 frames give it to about ±11%, so its
  // share (2 mm of ≈ 4.5 mm in quadrature) is checked more loosely.
  EXPECT_NEAR(jitter, 1.0, 0.10);
}

TEST(TofSensorTest, DatasheetPointWhiteWallAt2m) {
  // SR4000 datasheet: 1σ ≈ 4 mm for a white (100%) target at 2 m at 30 fps.
  SensorConfig config;
  TofSensor sensor(Sr4000(), config, 3);
  const AnalyticCaster world = FrontoParallelWall(2.0, 1.0);
  sensor.Render(world, kIdentity);
  const TemporalStats stats = Collect(sensor, 30);
  EXPECT_EQ(stats.saturated_pixels, 0);
  // The central 21 × 21 pixels (within 2.7° of the axis, so at 2.00–2.002 m).
  double sum = 0;
  int count = 0;
  for (int v = 72 - 10; v <= 71 + 10; ++v) {
    for (int u = 88 - 10; u <= 87 + 10; ++u) {
      sum += stats.variance[v * 176 + u];
      ++count;
    }
  }
  const double sigma = std::sqrt(sum / count);
  const double predicted = PredictedRangeSigma(
      config, ExpectedLambertianPixel(config, 1.0, 1.0, 2.0), Modulation(sensor));
  std::printf("white wall at 2 m, %.1f ms: simulated sigma %.2f mm, predicted %.2f mm\n",
              config.integration_time_ms, sigma * 1e3, predicted * 1e3);
  EXPECT_NEAR(sigma, 0.004, 0.004 * 0.15);
  EXPECT_NEAR(predicted, 0.004, 0.004 * 0.05);
}

// Noise-free settings: the captures are the rounded means.
SensorConfig NoiseFree() {
  SensorConfig c;
  c.shot_noise = false;
  c.read_noise_electrons = 0;
  c.range_jitter_mm = 0;
  return c;
}

void ExpectPlaneDistances(const tof::CameraModel& camera, const RigidTransform& X_WC) {
  // A tilted plane: 1.2 m in front of the camera along its axis, tilted 30° about x_C.
  const Vector3 n_C = Vector3(0, std::sin(0.5), -std::cos(0.5)).normalized();
  const Vector3 p_C(0, 0, 1.2);
  AnalyticCaster world;
  world.AddPlane(X_WC * p_C, X_WC.linear() * n_C, Lambertian(0.3));
  SensorConfig config = NoiseFree();
  config.supersampling = 2;  // sub-pixel rays through the distortion, at a quarter of the cost
  TofSensor sensor(camera, config, 1);
  sensor.Render(world, X_WC);
  const tof::Frame frame = tof::Demodulate(sensor.ExpectedCaptures(), sensor.camera());
  double worst = 0;
  for (int i = 0; i < camera.pixel_count(); ++i) {
    ASSERT_TRUE(frame.valid(i)) << "pixel " << i;
    const Vector3& ray = camera.ray(i);
    const double truth = n_C.dot(p_C) / n_C.dot(ray);
    worst = std::max(worst, std::abs(frame.distance[i] - truth));
  }
  EXPECT_LT(worst, 0.5e-3);
}

TEST(TofSensorTest, PlaneComesBackAtItsDistanceNoiseFree) {
  // A camera away from W's origin, with and without lens distortion.
  const RigidTransform X_WC = common::MakeTransform(
      Eigen::AngleAxisd(0.4, Vector3(1, 2, 3).normalized()).toRotationMatrix(),
      Vector3(0.3, -0.2, 0.5));
  ExpectPlaneDistances(Sr4000(), X_WC);
  tof::CameraConfig distorted = tof::Sr4000Config();
  distorted.intrinsics.k1 = -0.25;
  distorted.intrinsics.k2 = 0.08;
  distorted.intrinsics.p1 = 0.002;
  ExpectPlaneDistances(tof::CameraModel(distorted), X_WC);
}

TEST(TofSensorTest, PlaneComesBackAtItsDistanceAveraged) {
  // Noisy frames averaged: the mean error over the image is well under 0.5 mm.
  SensorConfig config;
  config.supersampling = 2;
  TofSensor sensor(SmallCamera(), config, 11);
  const AnalyticCaster world = FrontoParallelWall(1.2, 0.3);
  sensor.Render(world, kIdentity);
  const TemporalStats stats = Collect(sensor, 50);
  EXPECT_EQ(stats.saturated_pixels, 0);
  double sum = 0, sum2 = 0;
  const int n = sensor.camera().pixel_count();
  for (int i = 0; i < n; ++i) {
    const double error = stats.mean[i] - 1.2 / sensor.camera().ray(i).z();
    sum += error;
    sum2 += error * error;
  }
  const double bias = sum / n, rms = std::sqrt(sum2 / n);
  std::printf("averaged plane at 1.2 m: bias %.3f mm, per-pixel rms %.3f mm\n", bias * 1e3,
              rms * 1e3);
  EXPECT_LT(std::abs(bias), 0.5e-3);
  // 50 frames of ≈ 4 mm noise: about 0.6 mm per pixel.
  EXPECT_LT(rms, 1.0e-3);
}

// A near rectangle covering the left part of the image (x_C < edge_x·z) at 1 m in front of a
// wall at 2 m.
AnalyticCaster DepthEdge(double edge_x) {
  AnalyticCaster world;
  world.AddRectangle({edge_x - 1.0, 0, 1.0}, {0, 0, 1}, {1, 0, 0}, 1.0, 1.0, Lambertian(0.2));
  world.AddPlane({0, 0, 2.0}, {0, 0, 1}, Lambertian(0.2));
  return world;
}

int MixedPixels(int supersampling, int& rows_with_mixed, int& far_from_edge) {
  SensorConfig config = NoiseFree();
  config.supersampling = supersampling;
  const tof::CameraModel camera = Sr4000();
  TofSensor sensor(camera, config, 1);
  // The edge at x = 0.0123 m on the near plane: column ≈ 87.5 + 220·0.0123 ≈ 90.2.
  sensor.Render(DepthEdge(0.0123), kIdentity);
  const tof::Frame frame = tof::Demodulate(sensor.ExpectedCaptures(), camera);
  int mixed = 0;
  rows_with_mixed = 0;
  far_from_edge = 0;
  for (int v = 0; v < camera.height(); ++v) {
    bool row = false;
    for (int u = 0; u < camera.width(); ++u) {
      const int i = v * camera.width() + u;
      // The pixel's range along its ray to either surface.
      const double near = 1.0 / camera.ray(i).z(), far = 2.0 / camera.ray(i).z();
      const double d = frame.distance[i];
      if (d > near + 0.02 && d < far - 0.02) {
        ++mixed;
        row = true;
        if (std::abs(u - 90) > 1) ++far_from_edge;
      }
    }
    rows_with_mixed += row;
  }
  return mixed;
}

TEST(TofSensorTest, MixedPixelsAppearOnDepthEdges) {
  int rows = 0, far = 0;
  const int mixed = MixedPixels(4, rows, far);
  EXPECT_EQ(rows, 144);  // every row has a flying pixel on the edge
  EXPECT_EQ(far, 0);     // and only there
  EXPECT_LE(mixed, 2 * 144);
  // One ray per pixel cannot mix.
  EXPECT_EQ(MixedPixels(1, rows, far), 0);
}

// A dark wall at 1.2 m with a retro-reflective disc (the paper's 28 mm) at 0.9 m facing the
// camera, slightly off-axis.
AnalyticCaster DiscScene(double disc_tilt) {
  AnalyticCaster world;
  world.AddPlane({0, 0, 1.2}, {0, 0, 1}, Lambertian(0.08));
  const Vector3 normal(0, std::sin(disc_tilt), -std::cos(disc_tilt));
  world.AddDisc({0.05, 0.02, 0.9}, normal, 0.014, Retro(kBlackSheetingGain));
  return world;
}

struct DiscFrame {
  int disc_pixels = 0, saturated = 0, saturated_outside = 0;
  double min_disc_amplitude = 1e9, max_other_amplitude = 0, centre_amplitude = 0;
};

DiscFrame RenderDisc(double integration_time_ms, double disc_tilt, bool with_disc = true) {
  SensorConfig config;
  config.integration_time_ms = integration_time_ms;
  if (!with_disc) config.supersampling = 1;  // a plane needs no sub-pixel sampling
  const tof::CameraModel camera = Sr4000();
  TofSensor sensor(camera, config, 5);
  AnalyticCaster world = DiscScene(disc_tilt);
  if (!with_disc) world = FrontoParallelWall(1.2, 0.08);
  sensor.Render(world, kIdentity);
  const tof::Frame frame = tof::Demodulate(sensor.Capture(), camera);
  const std::optional<common::Vector2> centre = camera.Project({0.05, 0.02, 0.9});
  DiscFrame out;
  for (int v = 0; v < camera.height(); ++v) {
    for (int u = 0; u < camera.width(); ++u) {
      const int i = v * camera.width() + u;
      // Pixels fully inside the disc's image (radius 14 mm at 0.9 m ≈ 3.4 px).
      const double r = std::hypot(u - centre->x(), v - centre->y());
      const bool saturated = frame.flags[i] & tof::kPixelSaturated;
      if (saturated) ++out.saturated;
      if (with_disc && r < 2.0) {
        ++out.disc_pixels;
        out.min_disc_amplitude = std::min<double>(out.min_disc_amplitude, frame.amplitude[i]);
        if (r < 0.5) out.centre_amplitude = frame.amplitude[i];
      } else if (r > 5.0) {
        out.max_other_amplitude = std::max<double>(out.max_other_amplitude, frame.amplitude[i]);
        if (saturated) ++out.saturated_outside;
      }
    }
  }
  return out;
}

TEST(TofSensorTest, Figure4RetroDiscsBrightestYetUnsaturatedAtLowIntegrationTime) {
  const DiscFrame low = RenderDisc(kPaperLowIntegrationTimeMs, 0.1);
  std::printf("%.1f ms: disc amplitude >= %.0f counts, rest <= %.0f, saturated %d\n",
              kPaperLowIntegrationTimeMs, low.min_disc_amplitude, low.max_other_amplitude,
              low.saturated);
  EXPECT_GE(low.disc_pixels, 9);
  EXPECT_EQ(low.saturated, 0);
  EXPECT_GT(low.min_disc_amplitude, 20 * low.max_other_amplitude);

  const DiscFrame high = RenderDisc(kPaperHighIntegrationTimeMs, 0.1);
  std::printf("%.1f ms: %d pixels saturated (%d fully inside the disc), %d far from it\n",
              kPaperHighIntegrationTimeMs, high.saturated, high.disc_pixels,
              high.saturated_outside);
  EXPECT_GE(high.saturated, high.disc_pixels);  // every disc pixel (and some edge pixels)
  EXPECT_EQ(high.saturated_outside, 0);         // the dark wall never saturates
}

TEST(TofSensorTest, DarkSceneNeverSaturates) {
  for (double t_ms : {kPaperLowIntegrationTimeMs, kPaperHighIntegrationTimeMs, 25.8}) {
    EXPECT_EQ(RenderDisc(t_ms, 0, /*with_disc=*/false).saturated, 0) << t_ms << " ms";
  }
}

TEST(TofSensorTest, RetroGainFallsOffWithEntranceAngle) {
  const SensorConfig config;
  const double tilt = common::DegToRad(45);
  const DiscFrame straight = RenderDisc(kPaperLowIntegrationTimeMs, 0);
  const DiscFrame tilted = RenderDisc(kPaperLowIntegrationTimeMs, tilt);
  // The centre ray meets the disc at an angle close to the tilt (the disc is 3.4° off-axis).
  const Vector3 ray = Vector3(0.05, 0.02, 0.9).normalized();
  const double a0 = std::acos(ray.dot(Vector3(0, 0, 1)));
  const double a1 = std::acos(ray.dot(Vector3(0, -std::sin(tilt), std::cos(tilt))));
  const double expected = config.RetroFalloff(a1) / config.RetroFalloff(a0);
  EXPECT_NEAR(tilted.centre_amplitude / straight.centre_amplitude, expected, 0.03);
}

TEST(TofSensorTest, ChangingTheIntegrationTimeEqualsRenderingAtIt) {
  // Rescaling the cache must give the captures a render at the new time gives (multipath
  // on, so that its light is rescaled too), within one count of float rounding.
  const AnalyticCaster world = DiscScene(0.2);
  SensorConfig config;
  config.multipath = true;
  for (double t_ms : {0.3, 2.0, 8.0}) {
    SensorConfig at = config;
    at.integration_time_ms = t_ms;
    TofSensor direct(Sr4000(), at, 1);
    direct.Render(world, kIdentity);
    TofSensor changed(Sr4000(), config, 1);
    changed.Render(world, kIdentity);
    changed.SetIntegrationTime(t_ms);
    EXPECT_DOUBLE_EQ(changed.config().integration_time_ms, t_ms);
    const tof::RawCaptures a = direct.ExpectedCaptures(), b = changed.ExpectedCaptures();
    int worst = 0;
    for (int k = 0; k < 4; ++k) {
      for (std::size_t i = 0; i < a.c[k].size(); ++i) worst = std::max(worst, std::abs(a.c[k][i] - b.c[k][i]));
    }
    EXPECT_LE(worst, 1) << t_ms << " ms";
  }
  TofSensor sensor(Sr4000(), config, 1);
  EXPECT_THROW(sensor.SetIntegrationTime(0), std::invalid_argument);
  EXPECT_THROW(sensor.SetIntegrationTime(2000), std::invalid_argument);
}

TEST(TofSensorTest, SameSeedSameFramesDifferentSeedDifferent) {
  const AnalyticCaster world = DiscScene(0.2);
  auto frames = [&](std::uint64_t seed) {
    TofSensor sensor(SmallCamera(), SensorConfig{}, seed);
    sensor.Render(world, kIdentity);
    std::vector<tof::RawCaptures> out;
    for (int f = 0; f < 3; ++f) out.push_back(sensor.Capture());
    return out;
  };
  const auto a = frames(42), b = frames(42), c = frames(43);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(a[f].c, b[f].c) << "frame " << f;
    EXPECT_NE(a[f].c, c[f].c) << "frame " << f;
  }
  EXPECT_NE(a[0].c, a[1].c);  // successive frames differ
  // Reseed restarts the sequence.
  TofSensor sensor(SmallCamera(), SensorConfig{}, 42);
  sensor.Render(world, kIdentity);
  sensor.Capture();
  sensor.Reseed(42);
  EXPECT_EQ(sensor.Capture().c, a[0].c);
}

// Counts the rays a RayCaster is asked for.
class CountingCaster : public RayCaster {
 public:
  explicit CountingCaster(const RayCaster& inner) : inner_(inner) {}
  std::optional<RayHit> Cast(const Vector3& o, const Vector3& d) const override {
    ++count;
    return inner_.Cast(o, d);
  }
  mutable long count = 0;

 private:
  const RayCaster& inner_;
};

TEST(TofSensorTest, FurtherFramesReuseTheCast) {
  const AnalyticCaster world = FrontoParallelWall(1.0, 0.5);
  const CountingCaster counting(world);
  TofSensor sensor(SmallCamera(), SensorConfig{}, 1);
  EXPECT_THROW(sensor.Capture(), std::logic_error);
  sensor.Render(counting, kIdentity);
  EXPECT_EQ(counting.count, 64 * 48 * 16);
  EXPECT_EQ(sensor.rays_cast(), counting.count);
  for (int f = 0; f < 5; ++f) sensor.Capture();
  EXPECT_EQ(counting.count, 64 * 48 * 16);
}

TEST(TofSensorTest, EscapingRaysGiveLowAmplitude) {
  AnalyticCaster empty;
  tof::CameraConfig cfg = tof::Sr4000Config();
  cfg.min_amplitude_counts = 200;  // far above the read-noise floor (A ≈ 25 counts rms)
  const tof::CameraModel camera(cfg);
  TofSensor sensor(camera, SensorConfig{}, 1);
  sensor.Render(empty, kIdentity);
  const tof::Frame frame = tof::Demodulate(sensor.Capture(), camera);
  for (int i = 0; i < camera.pixel_count(); ++i) {
    ASSERT_FALSE(frame.valid(i));
    ASSERT_TRUE(std::isnan(frame.distance[i]));
  }
}

// Multipath in a corner: two walls meeting 1.5 m in front of the camera, each at 45° to the
// view axis, so each lights the other. Light that bounces once more lengthens the measured
// ranges of the walls by centimetres; a retro-reflective disc on one wall is almost immune
// (its direct return dwarfs what it scatters: the paper's reason to use such targets).
TEST(TofSensorTest, MultipathLengthensLambertianRangesButNotRetroDiscs) {
  const Vector3 n_left = Vector3(1, 0, -1).normalized(), n_right = Vector3(-1, 0, -1).normalized();
  AnalyticCaster world;
  world.AddPlane({0, 0, 1.5}, n_left, Lambertian(0.6));
  world.AddPlane({0, 0, 1.5}, n_right, Lambertian(0.6));
  const Vector3 disc = Vector3(-0.25, 0.05, 1.25) + 0.002 * n_left;  // 2 mm proud of the wall
  world.AddDisc(disc, n_left, 0.03, Retro(kBlackSheetingGain));
  const tof::CameraModel camera = Sr4000();
  auto range_errors = [&](bool multipath, std::vector<Vector3> points) {
    SensorConfig config = NoiseFree();
    config.integration_time_ms = kPaperLowIntegrationTimeMs;  // the disc must not saturate
    config.multipath = multipath;
    TofSensor sensor(camera, config, 1);
    sensor.Render(world, kIdentity);
    const tof::Frame frame = tof::Demodulate(sensor.ExpectedCaptures(), camera);
    std::vector<double> errors;
    for (const Vector3& p_C : points) {
      const common::Vector2 px = *camera.Project(p_C);
      const int i = static_cast<int>(std::lround(px.y())) * camera.width() +
                    static_cast<int>(std::lround(px.x()));
      // The surface's range along the pixel's own ray (planes through p_C with n_left).
      const double truth = n_left.dot(p_C) / n_left.dot(camera.ray(i));
      errors.push_back(frame.distance[i] - truth);
    }
    return errors;
  };
  const Vector3 near_corner(-0.05, 0, 1.45), far_from_corner(-0.4, -0.1, 1.1);
  const auto off = range_errors(false, {near_corner, far_from_corner, disc});
  const auto on = range_errors(true, {near_corner, far_from_corner, disc});
  std::printf(
      "multipath range error: near the corner %.2f mm, 0.5 m from it %.2f mm, "
      "retro disc %.3f mm (without multipath: %.3f, %.3f, %.3f mm)\n",
      on[0] * 1e3, on[1] * 1e3, on[2] * 1e3, off[0] * 1e3, off[1] * 1e3, off[2] * 1e3);
  for (double e : off) EXPECT_LT(std::abs(e), 0.5e-3);
  EXPECT_GT(on[0], 5e-3);
  EXPECT_GT(on[1], 5e-3);
  EXPECT_LT(std::abs(on[2]), 0.1 * on[0]);
}


// ---- Issue #19: mount wander and systematic range errors (small images, noise-free) ----

namespace issue19 {

// Noise-free at 1 ms, where nothing in these scenes saturates.
SensorConfig Unsaturated() {
  SensorConfig c = NoiseFree();
  c.integration_time_ms = 1;
  return c;
}

// The amplitude-weighted centroid (u, v) of the pixels above half the peak amplitude.
common::Vector2 BrightCentroid(const tof::Frame& frame, int width) {
  float peak = 0;
  for (float a : frame.amplitude) peak = std::max(peak, a);
  double su = 0, sv = 0, sw = 0;
  for (int i = 0; i < frame.pixel_count(); ++i) {
    const double a = frame.amplitude[i];
    if (a < 0.02 * peak) continue;
    su += a * (i % width);
    sv += a * (i / width);
    sw += a;
  }
  return {su / sw, sv / sw};
}

// The mean demodulated range of the central 16 × 16 pixels of a noise-free capture of
// `world` (the mean keeps the ADC's rounding, up to 0.3 mm on one dim pixel, well below
// 0.05 mm).
double CentreRange(const SensorConfig& config, const AnalyticCaster& world, double time_s = 0) {
  TofSensor sensor(SmallCamera(), config, 3);
  sensor.Render(world, kIdentity);
  tof::RawCaptures raw;
  sensor.Capture(raw, time_s);
  const tof::Frame frame = tof::Demodulate(raw, sensor.camera());
  double sum = 0;
  for (int v = 16; v < 32; ++v) {
    for (int u = 24; u < 40; ++u) sum += frame.distance[static_cast<std::size_t>(v * 64 + u)];
  }
  return sum / 256;
}

}  // namespace issue19

TEST(TofSensorTest, MountWanderShiftsTheImageByItsAngle) {
  SensorConfig config = issue19::Unsaturated();
  config.mount_wander_pan_urad = 1000;  // ≈ 0.22 px at f = 220 px
  config.mount_wander_tilt_urad = 1000;
  config.mount_wander_correlation_time_s = 1e6;
  config.integration_time_ms = 0.3;  // the disc unsaturated
  TofSensor sensor(SmallCamera(), config, 5);
  AnalyticCaster world = FrontoParallelWall(1.5, 0.05);
  world.AddDisc({0.003, -0.002, 1.0}, {0, 0, -1}, 0.015, Retro(kBlackSheetingGain));
  sensor.Render(world, kIdentity);
  const int w = sensor.camera().width();
  const common::Vector2 still =
      issue19::BrightCentroid(tof::Demodulate(sensor.ExpectedCaptures(), sensor.camera()), w);
  tof::RawCaptures raw;
  sensor.Capture(raw, 0.0);
  const common::Vector2 moved = issue19::BrightCentroid(tof::Demodulate(raw, sensor.camera()), w);
  const common::Vector2 shift = sensor.wander_shift_px();
  std::printf("wander shift %.4f %.4f px, centroid moved %.4f %.4f px\n", shift.x(), shift.y(),
              moved.x() - still.x(), moved.y() - still.y());
  EXPECT_GT(shift.norm(), 0.01);
  EXPECT_NEAR(moved.x() - still.x(), shift.x(), 0.01);
  EXPECT_NEAR(moved.y() - still.y(), shift.y(), 0.01);
  // A frame at the same time keeps the shift (the process is a function of time).
  sensor.Capture(raw, 0.0);
  EXPECT_EQ(sensor.wander_shift_px(), shift);
}

TEST(TofSensorTest, MountWanderHasItsSigmaAndCorrelationTime) {
  SensorConfig config = issue19::Unsaturated();
  config.mount_wander_pan_urad = 100;
  config.mount_wander_tilt_urad = 50;
  config.mount_wander_correlation_time_s = 0.1;
  tof::CameraConfig c = tof::Sr4000Config();
  c.intrinsics.width = 8;
  c.intrinsics.height = 8;
  c.intrinsics.cx = 3.5;
  c.intrinsics.cy = 3.5;
  TofSensor sensor(tof::CameraModel(c), config, 9);
  sensor.Render(FrontoParallelWall(1.0, 0.5), kIdentity);
  const double fx = sensor.camera().intrinsics().fx, fy = sensor.camera().intrinsics().fy;
  tof::RawCaptures raw;
  double su = 0, sv = 0, lag = 0, prev = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    sensor.Capture(raw, 0.02 * k);
    const common::Vector2 s = sensor.wander_shift_px();
    su += s.x() * s.x();
    sv += s.y() * s.y();
    if (k > 0) lag += s.x() * prev;
    prev = s.x();
  }
  const double sigma_u = std::sqrt(su / n) / fx * 1e6, sigma_v = std::sqrt(sv / n) / fy * 1e6;
  const double rho = lag / su;
  std::printf("wander: pan %.1f urad, tilt %.1f urad, lag-one correlation %.3f (expected %.3f)\n",
              sigma_u, sigma_v, rho, std::exp(-0.2));
  // 4000 samples, correlation 0.82 per step: about 400 independent ones, ±4 %.
  EXPECT_NEAR(sigma_u, 100, 12);
  EXPECT_NEAR(sigma_v, 50, 6);
  EXPECT_NEAR(rho, std::exp(-0.2), 0.04);
}

TEST(TofSensorTest, WarmUpDriftDecaysExponentially) {
  SensorConfig config = issue19::Unsaturated();
  config.warm_up_drift_mm = 5;
  config.warm_up_time_constant_s = 720;
  const AnalyticCaster wall = FrontoParallelWall(1.2, 0.5);
  const double truth = issue19::CentreRange(issue19::Unsaturated(), wall);
  EXPECT_NEAR(issue19::CentreRange(config, wall, 0) - truth, 5e-3, 5e-5);
  EXPECT_NEAR(issue19::CentreRange(config, wall, 720) - truth, 5e-3 / std::exp(1.0), 5e-5);
  config.warm_up_start_s = 3600;  // an hour after power-on: settled
  EXPECT_NEAR(issue19::CentreRange(config, wall, 0) - truth, 5e-3 * std::exp(-5.0), 5e-5);
}

TEST(TofSensorTest, CyclicErrorFollowsTheSinusoid) {
  SensorConfig config = issue19::Unsaturated();
  config.cyclic_amplitude_mm = 5;
  config.cyclic_phase_deg = 40;
  config.cyclic_offset_mm = 1;
  for (double depth : {0.8, 1.1, 1.45, 2.0}) {
    const AnalyticCaster wall = FrontoParallelWall(depth, 0.5);
    const double truth = issue19::CentreRange(issue19::Unsaturated(), wall);
    const double expected =
        1e-3 * (1 + 5 * std::sin(2 * common::kPi * truth * 1e3 / 1249.1 + common::DegToRad(40)));
    EXPECT_NEAR(issue19::CentreRange(config, wall) - truth, expected, 5e-5) << depth;
  }
}

TEST(TofSensorTest, AmplitudeErrorMakesBrightSurfacesReadShorter) {
  SensorConfig config = issue19::Unsaturated();
  config.amplitude_offset_mm_per_decade = 5;
  const AnalyticCaster dim = FrontoParallelWall(1.2, 0.08), bright = FrontoParallelWall(1.2, 0.8);
  const double dim_error = issue19::CentreRange(config, dim) - issue19::CentreRange(issue19::Unsaturated(), dim);
  const double bright_error =
      issue19::CentreRange(config, bright) - issue19::CentreRange(issue19::Unsaturated(), bright);
  std::printf("amplitude error: albedo 0.08 %+.3f mm, 0.8 %+.3f mm\n", dim_error * 1e3,
              bright_error * 1e3);
  EXPECT_NEAR(dim_error - bright_error, 5e-3, 5e-5);  // one decade of amplitude
}

TEST(TofSensorTest, ScatteringPullsDimNeighboursTowardsABrightDisc) {
  SensorConfig config = issue19::Unsaturated();
  config.scattering_fraction = 0.02;
  config.scattering_length_px = 5;
  config.integration_time_ms = 0.3;  // the disc unsaturated
  AnalyticCaster world = FrontoParallelWall(1.5, 0.1);
  world.AddDisc({0, 0, 0.9}, {0, 0, -1}, 0.02, Retro(kBlackSheetingGain));
  auto ranges = [&](const SensorConfig& c) {
    TofSensor sensor(SmallCamera(), c, 3);
    sensor.SetIntegrationTime(0.3);
    sensor.Render(world, kIdentity);
    return tof::Demodulate(sensor.ExpectedCaptures(), sensor.camera()).distance;
  };
  const std::vector<float> clean = ranges(issue19::Unsaturated()), scattered = ranges(config);
  // The disc covers ≈ ±5 px about (31.5, 23.5): a wall pixel 4 px beyond its edge, one in
  // the far corner, and the disc's centre.
  const auto at = [](int u, int v) { return static_cast<std::size_t>(v * 64 + u); };
  const double near = scattered[at(41, 24)] - clean[at(41, 24)];
  const double far = scattered[at(2, 2)] - clean[at(2, 2)];
  const double disc = scattered[at(32, 24)] - clean[at(32, 24)];
  std::printf("scattering: wall near the disc %+.2f mm, far corner %+.2f mm, disc %+.3f mm\n",
              near * 1e3, far * 1e3, disc * 1e3);
  EXPECT_LT(near, -5e-3);  // pulled towards the disc, 0.6 m nearer
  EXPECT_LT(std::abs(far), std::abs(near) / 5);
  EXPECT_LT(std::abs(disc), 1e-3);
}

// Edge refinement (SensorConfig::edge_supersampling). The area of the pixel square
// [u − ½, u + ½] × [v − ½, v + ½] where a·x + b·y ≥ c: the square clipped by the half-plane.
double HalfPlaneCoverage(int u, int v, double a, double b, double c) {
  std::vector<std::array<double, 2>> poly = {{u - 0.5, v - 0.5}, {u + 0.5, v - 0.5}, {u + 0.5, v + 0.5}, {u - 0.5, v + 0.5}};
  std::vector<std::array<double, 2>> clipped;
  const auto side = [&](const std::array<double, 2>& p) { return a * p[0] + b * p[1] - c; };
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const auto& p = poly[k];
    const auto& q = poly[(k + 1) % poly.size()];
    const double sp = side(p), sq = side(q);
    if (sp >= 0) clipped.push_back(p);
    if ((sp >= 0) != (sq >= 0)) {
      const double t = sp / (sp - sq);
      clipped.push_back({p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])});
    }
  }
  double area2 = 0;
  for (std::size_t k = 0; k < clipped.size(); ++k) {
    const auto& p = clipped[k];
    const auto& q = clipped[(k + 1) % clipped.size()];
    area2 += p[0] * q[1] - q[0] * p[1];
  }
  return std::abs(area2) / 2;
}

// A fronto-parallel half-plane 1 m away whose straight edge crosses the small camera's image
// slanted by 0.3 rad (every sub-pixel offset of the edge occurs), nothing behind it: each
// pixel's active light over that of the full plane is its covered fraction, which the
// undistorted pinhole gives exactly. With 16 × 16 sub-rays on the edge pixels the coverage
// error falls well below that of the 4 × 4 grid.
TEST(TofSensorTest, EdgeRefinementBringsAnEdgeCoverageNearTheAnalyticOne) {
  const tof::CameraModel camera = SmallCamera();
  const auto& k = camera.intrinsics();
  const double alpha = 0.3, offset = 0.0123;  // the edge's direction and its distance from the axis, m
  const Vector3 along(std::cos(alpha), std::sin(alpha), 0), across(-std::sin(alpha), std::cos(alpha), 0);
  AnalyticCaster half;
  half.AddRectangle(Vector3(0, 0, 1) + (offset + 10) * across, {0, 0, 1}, along, 10, 10, Lambertian(0.5));
  const AnalyticCaster full = FrontoParallelWall(1.0, 0.5);
  // Covered where across · (x, y) ≥ offset at z = 1 m, x = (u − cx)/fx, y = (v − cy)/fy.
  const double a = across.x() / k.fx, b = across.y() / k.fy, c = offset + a * k.cx + b * k.cy;
  struct Errors {
    double mean = 0, max = 0;
    int edge_pixels = 0;
    std::size_t refined = 0;
  };
  auto errors = [&](int edge_supersampling) {
    SensorConfig config;
    config.edge_supersampling = edge_supersampling;
    TofSensor sensor(camera, config, 1), reference(camera, config, 1);
    sensor.Render(half, kIdentity);
    reference.Render(full, kIdentity);
    Errors e;
    e.refined = sensor.refined_pixel_count();
    for (int v = 0; v < camera.height(); ++v) {
      for (int u = 0; u < camera.width(); ++u) {
        const std::size_t i = static_cast<std::size_t>(v * camera.width() + u);
        const double truth = HalfPlaneCoverage(u, v, a, b, c);
        const double error = std::abs(sensor.signals()[i].active / reference.signals()[i].active - truth);
        if (truth > 1e-9 && truth < 1 - 1e-9) {
          ++e.edge_pixels;
          e.mean += error;
        } else {
          EXPECT_LT(error, 1e-5) << u << ", " << v << ": a pixel off the edge is fully in or out";
        }
        e.max = std::max(e.max, error);
      }
    }
    e.mean /= e.edge_pixels;
    return e;
  };
  const Errors off = errors(0), on = errors(16);
  std::printf("half-plane edge, coverage error over %d edge pixels: 4x4 mean %.4f max %.4f; with 16x16 on %zu "
              "refined pixels mean %.4f max %.4f\n",
              off.edge_pixels, off.mean, off.max, on.refined, on.mean, on.max);
  EXPECT_EQ(off.refined, 0u);
  EXPECT_GE(on.refined, static_cast<std::size_t>(on.edge_pixels));  // every edge pixel refined
  EXPECT_LE(on.refined, static_cast<std::size_t>(3 * on.edge_pixels));  // and few others
  EXPECT_LT(on.mean, off.mean / 3);
  EXPECT_LT(on.max, off.max / 2);
}

// Pixels away from every edge keep the n × n render bit for bit (the frames of a scene with
// the refinement off are those of before it existed; the seeded tests rely on them): a wall
// alone refines nothing; with a retro disc on it only the pixels about the disc's rim change.
TEST(TofSensorTest, EdgeRefinementLeavesPixelsAwayFromEdgesBitIdentical) {
  const tof::CameraModel camera = SmallCamera();
  SensorConfig on_config;
  on_config.edge_supersampling = 12;
  for (const bool with_disc : {false, true}) {
    AnalyticCaster world = FrontoParallelWall(1.2, 0.3);
    if (with_disc) world.AddDisc({0.01, 0.005, 0.9}, {0, 0.2, -1}, 0.014, Retro(kBlackSheetingGain));
    TofSensor off(camera, SensorConfig{}, 4), on(camera, on_config, 4);
    off.Render(world, kIdentity);
    on.Render(world, kIdentity);
    const std::optional<common::Vector2> centre = camera.Project({0.01, 0.005, 0.9});
    int changed = 0;
    for (std::size_t i = 0; i < off.signals().size(); ++i) {
      const PixelSignal &a = off.signals()[i], &b = on.signals()[i];
      const bool same = a.active == b.active && a.ambient == b.ambient && a.re == b.re && a.im == b.im;
      if (same) continue;
      ++changed;
      // The disc's image: radius 14 mm at 0.9 m ≈ 3.9 px (the small camera's fx ≈ 250 px).
      const int u = static_cast<int>(i) % camera.width(), v = static_cast<int>(i) / camera.width();
      const double r = std::hypot(u - centre->x(), v - centre->y());
      EXPECT_TRUE(with_disc && r > 2 && r < 6) << u << ", " << v << " changed at " << r << " px from the disc";
    }
    EXPECT_LE(changed, static_cast<int>(on.refined_pixel_count()));
    if (!with_disc) {
      EXPECT_EQ(on.refined_pixel_count(), 0u);
      EXPECT_EQ(on.rays_cast(), off.rays_cast());
    } else {
      EXPECT_GT(changed, 10);
      EXPECT_EQ(on.rays_cast(), off.rays_cast() + static_cast<std::int64_t>(on.refined_pixel_count()) * 144);
    }
    // The frames drawn from the two renders are the same wherever the signals are.
    const tof::Frame a = tof::Demodulate(off.Capture(), camera), b = tof::Demodulate(on.Capture(), camera);
    if (!with_disc) {
      EXPECT_EQ(a.distance, b.distance);
    }
  }
}

// The refinement's range-step test: a plane seen at 80° from its normal (ranges spreading
// ≈ 2 cm over a pixel) is no edge, while a step of the same material is: a rectangle of the
// wall's albedo 5 cm in front of it (its outline refined, nothing else).
TEST(TofSensorTest, EdgeRefinementFindsRangeStepsNotObliquePlanes) {
  const tof::CameraModel camera = SmallCamera();
  SensorConfig config;
  config.edge_supersampling = 8;
  AnalyticCaster oblique;
  const double tilt = common::DegToRad(80);
  oblique.AddPlane({0, 0, 1.0}, {0, std::sin(tilt), -std::cos(tilt)}, Lambertian(0.3));
  TofSensor sensor(camera, config, 2);
  sensor.Render(oblique, kIdentity);
  EXPECT_EQ(sensor.refined_pixel_count(), 0u);

  AnalyticCaster step = FrontoParallelWall(1.0, 0.3);
  step.AddRectangle({0.01, 0.0, 0.95}, {0, 0, 1}, {1, 0, 0}, 0.03, 0.02, Lambertian(0.3));
  sensor.Render(step, kIdentity);
  // The rectangle's image: ±0.03 / 0.95 · fx by ±0.02 / 0.95 · fy pixels, an outline of
  // about 47 pixels, about one refined pixel per pixel of outline (a step of one material
  // that passes between a pixel's outer sub-rays and its border is not seen: no neighbour
  // of another material tells of it).
  const auto& k = camera.intrinsics();
  const double outline = 2 * (2 * 0.03 / 0.95 * k.fx + 2 * 0.02 / 0.95 * k.fy);
  std::printf("range step: %zu pixels refined, outline %.0f pixels long\n", sensor.refined_pixel_count(), outline);
  EXPECT_GE(sensor.refined_pixel_count(), static_cast<std::size_t>(0.8 * outline));
  EXPECT_LE(sensor.refined_pixel_count(), static_cast<std::size_t>(3 * outline));
}

}  // namespace
}  // namespace tofarm::sim
