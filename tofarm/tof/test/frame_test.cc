#include "tofarm/tof/frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace tofarm::tof {
namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();

Frame MakeFrame(int w, int h) {
  Frame f;
  f.Resize(w, h);
  return f;
}

void SetValid(Frame& f, int i, float d, float amp) {
  f.distance[i] = d;
  f.x[i] = 0.1f * d;
  f.y[i] = -0.2f * d;
  f.z[i] = 0.9f * d;
  f.amplitude[i] = amp;
  f.flags[i] = kPixelValid;
}

TEST(FrameTest, ResizeFillsNanAndZero) {
  Frame f = MakeFrame(3, 2);
  EXPECT_EQ(f.pixel_count(), 6);
  EXPECT_EQ(f.amplitude.size(), 6u);
  EXPECT_TRUE(std::isnan(f.distance[5]) && std::isnan(f.x[0]));
  EXPECT_EQ(f.flags[2], 0);
  EXPECT_FALSE(f.averaged());
  EXPECT_TRUE(f.confidence.empty());
}

TEST(FrameTest, AverageIgnoresNanSamplesAndKeepsCountAndStd) {
  std::mt19937 rng(4);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const int n_frames = 50;
  std::vector<Frame> frames;
  std::vector<std::vector<double>> samples(4);  // valid distances of pixels 0..3
  for (int k = 0; k < n_frames; ++k) {
    Frame f = MakeFrame(2, 2);
    // Pixel 0: always valid. Pixel 1: valid in every third frame. Pixel 2: never valid
    // (saturated). Pixel 3: valid but NaN amplitude in odd frames.
    for (int i = 0; i < 4; ++i) {
      const bool valid = i == 0 || i == 3 || (i == 1 && k % 3 == 0);
      if (valid) {
        const float d = 1.5f + i + noise(rng);
        SetValid(f, i, d, 100.0f + k);
        samples[i].push_back(d);
      } else {
        f.amplitude[i] = 7.0f;
        f.flags[i] = i == 2 ? kPixelSaturated : kPixelLowAmplitude;
      }
    }
    if (k % 2 == 1) f.amplitude[3] = kNan;
    f.timestamp_s = k;
    frames.push_back(f);
  }
  const Frame avg = AverageFrames(frames);
  ASSERT_TRUE(avg.averaged());
  EXPECT_DOUBLE_EQ(avg.timestamp_s, (n_frames - 1) / 2.0);
  for (int i : {0, 1, 3}) {
    const auto& s = samples[i];
    double mean = 0;
    for (double v : s) mean += v;
    mean /= s.size();
    double var = 0;
    for (double v : s) var += (v - mean) * (v - mean);
    const double sd = std::sqrt(var / (s.size() - 1));
    EXPECT_EQ(avg.count[i], s.size());
    EXPECT_TRUE(avg.valid(i));
    EXPECT_NEAR(avg.distance[i], mean, 1e-6);
    EXPECT_NEAR(avg.distance_std[i], sd, 1e-6);
    EXPECT_NEAR(avg.z[i], 0.9 * mean, 1e-6);
    EXPECT_NEAR(avg.z_std[i], 0.9 * sd, 1e-6);
    EXPECT_NEAR(avg.y_std[i], 0.2 * sd, 1e-6);
  }
  EXPECT_EQ(avg.count[1], 17);
  // Pixel 2 had no valid sample: invalid, NaN, count 0, saturated kept.
  EXPECT_EQ(avg.count[2], 0);
  EXPECT_FALSE(avg.valid(2));
  EXPECT_TRUE(avg.flags[2] & kPixelSaturated);
  EXPECT_TRUE(std::isnan(avg.distance[2]) && std::isnan(avg.x[2]) &&
              std::isnan(avg.distance_std[2]));
  EXPECT_FLOAT_EQ(avg.amplitude[2], 7.0f);
  // Pixel 3's amplitude: mean of the even frames' 100 + k only (NaN ignored).
  EXPECT_FLOAT_EQ(avg.amplitude[3], 100.0f + 24.0f);
  EXPECT_FLOAT_EQ(avg.amplitude[0], 100.0f + 24.5f);
}

TEST(FrameTest, OneSampleGivesNanStd) {
  Frame f = MakeFrame(1, 1);
  SetValid(f, 0, 2.0f, 5.0f);
  const Frame avg = AverageFrames({f});
  EXPECT_EQ(avg.count[0], 1);
  EXPECT_FLOAT_EQ(avg.distance[0], 2.0f);
  EXPECT_TRUE(std::isnan(avg.distance_std[0]));
}

TEST(FrameTest, ConfidenceIsAveragedOnlyWhenEveryFrameHasIt) {
  Frame a = MakeFrame(1, 1), b = MakeFrame(1, 1);
  a.confidence = {4.0f};
  b.confidence = {6.0f};
  EXPECT_FLOAT_EQ(AverageFrames({a, b}).confidence.at(0), 5.0f);
  b.confidence.clear();
  EXPECT_TRUE(AverageFrames({a, b}).confidence.empty());
}

TEST(FrameTest, AverageRejectsEmptyAndMismatchedFrames) {
  EXPECT_THROW(AverageFrames({}), std::invalid_argument);
  EXPECT_THROW(AverageFrames({MakeFrame(2, 2), MakeFrame(2, 3)}), std::invalid_argument);
  Frame broken = MakeFrame(2, 2);
  broken.x.resize(3);
  EXPECT_THROW(AverageFrames({MakeFrame(2, 2), broken}), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
