#include "tofarm/sim/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"
#include "tofarm/tof/amcw.h"

namespace tofarm::sim {
namespace {

using common::Vector2;
using common::Vector3;

struct Blob {
  int pixels = 0;
  Vector2 centroid{0, 0};
};

// Connected (4-neighbour) regions of pixels whose amplitude is at least `threshold`.
std::vector<Blob> BrightBlobs(const tof::Frame& f, double threshold) {
  const int w = f.width, h = f.height;
  std::vector<int> label(static_cast<std::size_t>(w * h), -1);
  std::vector<Blob> blobs;
  for (int start = 0; start < w * h; ++start) {
    if (label[static_cast<std::size_t>(start)] >= 0 ||
        !(f.amplitude[static_cast<std::size_t>(start)] >= threshold))
      continue;
    Blob b;
    std::vector<int> stack{start};
    label[static_cast<std::size_t>(start)] = static_cast<int>(blobs.size());
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++b.pixels;
      b.centroid += Vector2(i % w, i / w);
      const int u = i % w, v = i / w;
      const int nb[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[1] < 0 || q[0] >= w || q[1] >= h) continue;
        const int j = q[1] * w + q[0];
        if (label[static_cast<std::size_t>(j)] >= 0 ||
            !(f.amplitude[static_cast<std::size_t>(j)] >= threshold))
          continue;
        label[static_cast<std::size_t>(j)] = static_cast<int>(blobs.size());
        stack.push_back(j);
      }
    }
    b.centroid /= b.pixels;
    blobs.push_back(b);
  }
  return blobs;
}

// The default scene's discs are plainly the brightest things: thresholding at a quarter of
// the brightest amplitude leaves exactly one blob per disc, where the disc projects, and
// everything else (wall, table, dark arm) is far below that threshold.
void ExpectDiscsAreTheBrightestBlobs(const Scene& scene, std::size_t discs) {
  Simulation s(scene);
  const tof::Frame f = s.camera().Capture();
  const SimTruth truth = s.Truth();
  ASSERT_EQ(truth.targets_C.size(), discs);
  const float a_max = *std::max_element(f.amplitude.begin(), f.amplitude.end());
  const std::vector<Blob> blobs = BrightBlobs(f, 0.25 * a_max);
  ASSERT_EQ(blobs.size(), discs);
  for (const TargetPoint& t : truth.targets_C) {
    const auto uv = s.camera().model().Project(t.p_C);
    ASSERT_TRUE(uv.has_value());
    double nearest = 1e9;
    for (const Blob& b : blobs) nearest = std::min(nearest, (b.centroid - *uv).norm());
    EXPECT_LT(nearest, 1.0) << arm::TargetName(t.target);
  }
  for (const Blob& b : blobs) EXPECT_GE(b.pixels, 12);  // 28 mm at ~0.85 m: ~7 px across
  // Not saturated at the paper's low integration time.
  for (int i = 0; i < f.pixel_count(); ++i) {
    EXPECT_FALSE(f.flags[static_cast<std::size_t>(i)] & tof::kPixelSaturated);
  }
  // Outside the discs, nothing reaches a tenth of the brightest disc pixel.
  const std::vector<Blob> dim = BrightBlobs(f, 0.1 * a_max);
  EXPECT_EQ(dim.size(), discs);
}

TEST(SimulationTest, DefaultSceneShowsFourDiscsAsTheBrightestBlobs) {
  ExpectDiscsAreTheBrightestBlobs(DefaultScene(), 4);
}

TEST(SimulationTest, WithoutToolTargetThreeDiscs) {
  Scene s = DefaultScene();
  s.arm.model.geometry.tool_target = std::nullopt;
  ExpectDiscsAreTheBrightestBlobs(s, 3);
}

TEST(SimulationTest, LongIntegrationSaturatesTheDiscs) {
  Scene s = DefaultScene();
  s.camera.sensor.integration_time_ms = kPaperHighIntegrationTimeMs;
  Simulation sim(s);
  const tof::Frame f = sim.camera().Capture();
  int saturated = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (f.flags[static_cast<std::size_t>(i)] & tof::kPixelSaturated) {
      ++saturated;
      EXPECT_TRUE(std::isnan(f.distance[static_cast<std::size_t>(i)]));
    }
  }
  EXPECT_GT(saturated, 20);
}

TEST(SimulationTest, TheIntegrationTimeSetOnTheCameraIsHonoured) {
  Scene s = DefaultScene();
  s.camera.sensor.integration_time_ms = kPaperHighIntegrationTimeMs;
  Simulation sim(s);
  SimCamera& camera = sim.camera();
  EXPECT_DOUBLE_EQ(*camera.integration_time_ms(), kPaperHighIntegrationTimeMs);
  auto saturated = [](const tof::Frame& f) {
    int n = 0;
    for (int i = 0; i < f.pixel_count(); ++i) n += (f.flags[static_cast<std::size_t>(i)] & tof::kPixelSaturated) != 0;
    return n;
  };
  EXPECT_GT(saturated(camera.Capture()), 20);
  // The SR4000's steps: 0.3 ms + n x 0.1 ms.
  EXPECT_NEAR(camera.SetIntegrationTime(0.52), 0.5, 1e-12);
  EXPECT_NEAR(*camera.integration_time_ms(), 0.5, 1e-12);
  const tof::Frame low = camera.Capture();
  EXPECT_EQ(saturated(low), 0);
  // The same frame as a scene set to 0.5 ms gives, up to the noise: the brightest pixel
  // agrees within 2 %.
  Scene s05 = DefaultScene();
  Simulation sim05(s05);
  const tof::Frame ref = sim05.camera().Capture();
  const float peak = *std::max_element(low.amplitude.begin(), low.amplitude.end());
  const float ref_peak = *std::max_element(ref.amplitude.begin(), ref.amplitude.end());
  EXPECT_NEAR(peak / ref_peak, 1.0, 0.02);
  EXPECT_THROW(camera.SetIntegrationTime(0.2), std::invalid_argument);
  EXPECT_THROW(camera.SetIntegrationTime(30), std::invalid_argument);
  // The frame period follows the integration time (4 captures + 4 ms read-out).
  camera.SetIntegrationTime(8.0);
  EXPECT_NEAR(camera.frame_period_s(), 4 * 8e-3 + 4e-3, 1e-12);
}

TEST(SimulationTest, SameSeedSameFramesOtherSeedOtherFrames) {
  Scene s = DefaultScene();
  Simulation a(s), b(s);
  const tof::RawCaptures ra = a.camera().CaptureRaw(), rb = b.camera().CaptureRaw();
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(ra.c[static_cast<std::size_t>(k)], rb.c[static_cast<std::size_t>(k)]);
  const tof::Frame fa = a.camera().Capture(), fb = b.camera().Capture();
  EXPECT_EQ(0, std::memcmp(fa.amplitude.data(), fb.amplitude.data(),
                           fa.amplitude.size() * sizeof(float)));
  s.seed = 2;
  Simulation c(s);
  const tof::RawCaptures rc = c.camera().CaptureRaw();
  EXPECT_NE(ra.c[0], rc.c[0]);
}

TEST(SimulationTest, AverageEqualsAverageFramesAndCastsOnce) {
  const Scene s = DefaultScene();
  Simulation a(s), b(s);
  const tof::Frame mean = a.camera().CaptureAveraged(6);
  EXPECT_EQ(a.camera().render_count(), 1);
  std::vector<tof::Frame> frames;
  for (int k = 0; k < 6; ++k) frames.push_back(b.camera().Capture());
  const tof::Frame expected = tof::AverageFrames(frames);
  ASSERT_EQ(mean.pixel_count(), expected.pixel_count());
  EXPECT_NEAR(mean.timestamp_s, expected.timestamp_s, 1e-12);
  auto close = [](float x, float y) {
    if (std::isnan(x) || std::isnan(y)) return std::isnan(x) && std::isnan(y);
    return std::abs(x - y) <= 1e-5f * std::max(1.0f, std::abs(y));
  };
  for (int i = 0; i < mean.pixel_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_EQ(mean.flags[k], expected.flags[k]) << i;
    ASSERT_EQ(mean.count[k], expected.count[k]) << i;
    ASSERT_TRUE(close(mean.amplitude[k], expected.amplitude[k])) << i;
    ASSERT_TRUE(close(mean.offset[k], expected.offset[k])) << i;
    ASSERT_TRUE(close(mean.distance[k], expected.distance[k])) << i;
    ASSERT_TRUE(close(mean.x[k], expected.x[k])) << i;
    ASSERT_TRUE(close(mean.y[k], expected.y[k])) << i;
    ASSERT_TRUE(close(mean.z[k], expected.z[k])) << i;
    ASSERT_TRUE(close(mean.amplitude_std[k], expected.amplitude_std[k])) << i;
    ASSERT_NEAR(mean.distance_std[k], expected.distance_std[k], 1e-7) << i;
    ASSERT_NEAR(mean.x_std[k], expected.x_std[k], 1e-7) << i;
    ASSERT_NEAR(mean.z_std[k], expected.z_std[k], 1e-7) << i;
  }
}

TEST(SimulationTest, CameraFollowsTheServosOnTheSimulatedClock) {
  Simulation s(DefaultScene());
  SimCamera& cam = s.camera();
  const double period = cam.frame_period_s();
  const tof::Frame f0 = cam.Capture();
  EXPECT_EQ(f0.timestamp_s, 0);
  EXPECT_NEAR(s.clock().now(), period, 1e-15);
  EXPECT_EQ(cam.render_count(), 1);
  cam.Capture();
  EXPECT_EQ(cam.render_count(), 1);  // still: the cast is reused
  // Move the elbow (channel 2) by 200 µs = 18° at 210°/s: about 86 ms of motion.
  s.controller().Move({{2, 1700}}, 0);
  const double t_move = s.clock().now();
  cam.Capture();  // at the instant of the command: not moved yet
  EXPECT_EQ(cam.render_count(), 1);
  cam.Capture();
  EXPECT_EQ(cam.render_count(), 2);  // moving: a new pose per frame
  EXPECT_TRUE(s.controller().WaitUntilDone(1.0));
  EXPECT_NEAR(s.clock().now(), t_move + 18.0 / 210.0, 1e-9);
  const double backlash_deg = s.scene().arm.dynamics[2].backlash_deg;
  // At the servo's arrival the physical elbow still lags its set-point a little.
  const SimTruth arriving = s.Truth();
  EXPECT_NEAR(common::RadToDeg(arriving.joints.elbow), -90 + 18 - backlash_deg / 2, 0.1);
  // Settled: exactly the servo model's angle.
  s.controller().Sleep(PhysicalCell::kSettleS);
  const SimTruth truth = s.Truth();
  const int renders = cam.render_count();
  cam.Capture();
  cam.Capture();
  EXPECT_EQ(cam.render_count(), renders + 1);
  // Truth: joints from the servo model, targets by forward kinematics through X_CB.
  EXPECT_NEAR(common::RadToDeg(truth.joints.elbow), -90 + 18 - backlash_deg / 2, 1e-9);
  const arm::ArmPoints p_C = arm::TransformPoints(
      truth.X_CB(), arm::ForwardKinematics(s.scene().arm.model.geometry, truth.joints));
  EXPECT_LT((*truth.Target(arm::Target::kElbow) - p_C.elbow_target).norm(), 1e-9);
  EXPECT_LT((*truth.Target(arm::Target::kWrist) - p_C.wrist_target).norm(), 1e-9);
  EXPECT_LT((*truth.Target(arm::Target::kTool) - *p_C.tool_target).norm(), 1e-9);
  EXPECT_LT((*truth.tcp_C - p_C.tcp).norm(), 1e-9);
  EXPECT_EQ(truth.targets_C.size(), 4u);
}

TEST(SimulationTest, SceneWithoutArm) {
  Scene scene = DefaultScene();
  scene.arm.present = false;
  Simulation s(scene);
  const tof::Frame f = s.camera().Capture();
  const SimTruth t = s.Truth();
  EXPECT_FALSE(t.has_arm);
  EXPECT_TRUE(t.targets_C.empty());
  int valid = 0;
  for (int i = 0; i < f.pixel_count(); ++i) valid += f.valid(i);
  EXPECT_GT(valid, f.pixel_count() / 2);
}

// A fixed retro disc facing the camera 0.9 m away in the arm-less default scene, vibrating
// with `sigma_um` and correlation time `tau_s` (SceneObject::vibration_um).
Scene VibratingDiscScene(double sigma_um, double tau_s) {
  Scene scene = DefaultScene();
  scene.arm.present = false;
  scene.camera.sensor.range_jitter_mm = 0;
  const common::RigidTransform X_WC = scene.camera.X_WC();
  SceneObject o;
  o.name = "disc";
  o.shape = SceneObject::Shape::kCylinder;
  o.size = Vector3(0.028, 0.001, 0);
  o.R_WO = X_WC.linear();  // axis along the view
  o.position_W = X_WC.translation() + 0.9 * X_WC.linear().col(2);
  o.material.kind = Material::Kind::kRetroReflective;
  o.material.reflectivity = kBlackSheetingGain;
  o.vibration_um = sigma_um;
  o.vibration_correlation_time_s = tau_s;
  scene.objects.push_back(o);
  scene.camera.sensor.integration_time_ms = 0.5;
  return scene;
}

// The amplitude centroid of the pixels within 7 px of `near` (the disc is 8 px across) above
// a tenth of their brightest.
Vector2 AmplitudeCentroid(const tof::Frame& f, const Vector2& near) {
  auto inside = [&](int i) { return (Vector2(i % f.width, i / f.width) - near).norm() <= 7; };
  float peak = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (inside(i)) peak = std::max(peak, f.amplitude[static_cast<std::size_t>(i)]);
  }
  Vector2 c(0, 0);
  double sum = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    const double a = f.amplitude[static_cast<std::size_t>(i)];
    if (!inside(i) || a < 0.1 * peak) continue;
    c += a * Vector2(i % f.width, i / f.width);
    sum += a;
  }
  return c / sum;
}

TEST(SimulationTest, StillObjectsNeverMoveNorRecast) {
  Simulation s(VibratingDiscScene(0, 2));
  for (int k = 0; k < 3; ++k) s.camera().Capture();
  s.camera().CaptureAveraged(4);
  EXPECT_EQ(s.camera().render_count(), 1);
  EXPECT_EQ(s.camera().object_offsets_W()[0], Vector3::Zero());
}

// The rendered disc is where its vibration puts it: the amplitude centroid follows the
// projected displacement (the blob itself is a biased centroid, so differences are compared).
TEST(SimulationTest, VibratingObjectIsRenderedWhereItsVibrationPutsIt) {
  const Scene scene = VibratingDiscScene(2000, 2);
  Simulation s(scene);
  const common::RigidTransform X_CW = scene.camera.X_WC().inverse();
  const tof::CameraModel& model = s.camera().model();
  const Vector3 centre_W = scene.objects[0].position_W;
  std::vector<Vector2> measured, predicted;
  for (int k = 0; k < 4; ++k) {
    // Far apart in time, so that the positions differ by ~2 mm (≈ 0.5 px).
    s.controller().Sleep(3.0);
    const tof::Frame f = s.camera().CaptureAveraged(3);
    predicted.push_back(*model.Project(X_CW * (centre_W + s.camera().object_offsets_W()[0])));
    measured.push_back(AmplitudeCentroid(f, predicted.back()));
  }
  EXPECT_EQ(s.camera().render_count(), 4);
  for (int k = 1; k < 4; ++k) {
    const Vector2 dm = measured[k] - measured[0], dp = predicted[k] - predicted[0];
    EXPECT_GT(dp.norm(), 0.05) << k;
    EXPECT_LT((dm - dp).norm(), 0.05 + 0.1 * dp.norm()) << k;
  }
}

// The displacement is an Ornstein–Uhlenbeck process of the stationary σ and correlation time
// asked for: nearly independent frames at a short correlation time, slow increments at a long
// one.
TEST(SimulationTest, VibrationHasItsSigmaAndCorrelationTime) {
  const double sigma = 500e-6;
  for (const double tau : {0.005, 20.0}) {
    Simulation s(VibratingDiscScene(sigma * 1e6, tau));
    const double dt = s.camera().frame_period_s();
    std::vector<Vector3> x;
    for (int k = 0; k < 30; ++k) {
      s.camera().Capture();
      x.push_back(s.camera().object_offsets_W()[0]);
    }
    double ss = 0, inc = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      ss += x[k].squaredNorm();
      if (k > 0) inc += (x[k] - x[k - 1]).squaredNorm();
    }
    const double sd = std::sqrt(ss / (3.0 * x.size()));
    const double inc_sd = std::sqrt(inc / (3.0 * (x.size() - 1)));
    const double rho = std::exp(-dt / tau);
    EXPECT_NEAR(inc_sd / (sigma * std::sqrt(2 * (1 - rho))), 1.0, 0.25) << tau;
    // At 20 s the 30 frames (0.6 s) sample one slow excursion: its σ is not checked.
    if (tau < 1) {
      EXPECT_NEAR(sd / sigma, 1.0, 0.25) << tau;
    }
  }
}

// A plane at a known distance comes back at that distance (the whole chain: MuJoCo ray
// casting, the sensor model, demodulation), averaged over frames.
TEST(SimulationTest, WallComesBackAtItsDistance) {
  Scene scene = DefaultScene();
  scene.arm.present = false;
  scene.table.present = false;
  scene.camera.position_W = Vector3(0, 1.0, 0.5);
  scene.camera.look_at_W = Vector3(0, 0, 0.5);
  scene.wall.position_W = Vector3(0, -0.2, 0.5);
  scene.camera.sensor.integration_time_ms = 4;
  scene.camera.sensor.range_jitter_mm = 0;
  Simulation s(scene);
  const tof::Frame f = s.camera().CaptureAveraged(20);
  const int centre = f.height / 2 * f.width + f.width / 2;
  // The centre pixel's ray is along z_C, perpendicular to the wall 1.2 m away.
  double sum = 0;
  int n = 0;
  for (int dv = -3; dv <= 3; ++dv) {
    for (int du = -3; du <= 3; ++du) {
      const int i = centre + dv * f.width + du;
      ASSERT_TRUE(f.valid(i));
      sum += f.z[static_cast<std::size_t>(i)];
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 1.2, 0.5e-3);
}

}  // namespace
}  // namespace tofarm::sim
