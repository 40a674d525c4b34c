#include "tofarm/tof/frame_averager.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "tofarm/tof/amcw.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {
namespace {

bool Close(float a, float b, float rel) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= rel * std::max(1.0f, std::abs(b));
}

// Frames of the SR4000 camera from noisy captures: a range gradient, some saturated and some
// dark (low-amplitude) pixels that change from frame to frame.
std::vector<Frame> NoisyFrames(const CameraModel& cam, int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 30);
  std::vector<Frame> frames;
  for (int f = 0; f < count; ++f) {
    RawCaptures raw;
    raw.Resize(cam.width(), cam.height());
    for (int i = 0; i < raw.pixel_count(); ++i) {
      const double phi = 0.5 + 2.0 * i / raw.pixel_count();
      const double a = i % 97 == 0 ? 3 : 4000;  // a few dark pixels
      for (int k = 0; k < 4; ++k) {
        double c = 20000 + a * std::sin(phi + k * M_PI / 2) + noise(rng);
        if (i % 211 == 0 && (f + k) % 3 == 0) c = 65535;  // saturated in some frames
        raw.c[k][i] = static_cast<std::uint16_t>(std::clamp(c, 0.0, 65535.0));
      }
    }
    frames.push_back(Demodulate(raw, cam));
    frames.back().timestamp_s = 0.02 * f;
  }
  return frames;
}

void ExpectMatchesAverageFrames(const Frame& got, const Frame& want) {
  ASSERT_EQ(got.pixel_count(), want.pixel_count());
  EXPECT_NEAR(got.timestamp_s, want.timestamp_s, 1e-12);
  for (std::size_t i = 0; i < static_cast<std::size_t>(got.pixel_count()); ++i) {
    ASSERT_EQ(got.flags[i], want.flags[i]) << i;
    ASSERT_EQ(got.count[i], want.count[i]) << i;
    ASSERT_TRUE(Close(got.amplitude[i], want.amplitude[i], 1e-5f)) << i;
    ASSERT_TRUE(Close(got.offset[i], want.offset[i], 1e-5f)) << i;
    ASSERT_TRUE(Close(got.distance[i], want.distance[i], 1e-5f))
        << i << " " << got.distance[i] << " " << want.distance[i] << " n " << want.count[i];
    ASSERT_TRUE(Close(got.x[i], want.x[i], 1e-5f)) << i;
    ASSERT_TRUE(Close(got.z[i], want.z[i], 1e-5f)) << i;
    ASSERT_TRUE(Close(got.amplitude_std[i], want.amplitude_std[i], 1e-3f)) << i;
    if (std::isnan(want.distance_std[i])) {
      ASSERT_TRUE(std::isnan(got.distance_std[i])) << i;
    } else {
      // 0.1 µm, or 1e-5 of a large σ (dark pixels of random phase scatter by metres).
      auto tol = [](float v) { return std::max(1e-7, 1e-5 * std::abs(v)); };
      ASSERT_NEAR(got.distance_std[i], want.distance_std[i], tol(want.distance_std[i])) << i;
      ASSERT_NEAR(got.x_std[i], want.x_std[i], tol(want.x_std[i])) << i;
      ASSERT_NEAR(got.z_std[i], want.z_std[i], tol(want.z_std[i])) << i;
    }
  }
}

TEST(FrameAveragerTest, StreamingEqualsAverageFrames) {
  const CameraModel cam(Sr4000Config());
  const std::vector<Frame> frames = NoisyFrames(cam, 12, 3);
  FrameAverager all(static_cast<std::size_t>(cam.pixel_count()));
  for (const Frame& f : frames) all.Add(f);
  EXPECT_EQ(all.frames(), 12);
  const Frame want = AverageFrames(frames);
  ExpectMatchesAverageFrames(all.Result(cam.width(), cam.height()), want);

  // x, y, z from the rays: the same, from frames without x, y, z.
  FrameAverager rays(cam);
  for (Frame f : frames) {
    std::fill(f.x.begin(), f.x.end(), std::numeric_limits<float>::quiet_NaN());
    rays.Add(f);
  }
  ExpectMatchesAverageFrames(rays.Result(cam.width(), cam.height()), want);
}

TEST(FrameAveragerTest, ResetStartsOverAndSizesAreChecked) {
  const CameraModel cam(Sr4000Config());
  const std::vector<Frame> a = NoisyFrames(cam, 3, 1), b = NoisyFrames(cam, 4, 2);
  FrameAverager avg(static_cast<std::size_t>(cam.pixel_count()));
  for (const Frame& f : a) avg.Add(f);
  avg.Reset();
  for (const Frame& f : b) avg.Add(f);
  ExpectMatchesAverageFrames(avg.Result(cam.width(), cam.height()), AverageFrames(b));
  Frame small;
  small.Resize(10, 10);
  EXPECT_THROW(avg.Add(small), std::invalid_argument);
  EXPECT_THROW(avg.Result(10, 10), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
