#include "tofarm/tof/combine_averages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace tofarm::tof {
namespace {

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

// Two averages combined are the average of all their frames: means, standard deviations,
// counts and flags, with pixels valid in some frames only, in one part only or in none.
TEST(CombineAveragesTest, CombinedAveragesEqualTheAverageOfAllFrames) {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<Frame> frames;
  for (int k = 0; k < 7; ++k) {
    Frame f = MakeFrame(4, 1);
    for (int i = 0; i < 4; ++i) {
      const bool valid = i == 0 || (i == 1 && k % 2 == 0) || (i == 2 && k < 3);
      if (valid) SetValid(f, i, 1.0f + noise(rng), 100.0f + 100 * noise(rng));
      else f.amplitude[i] = 5.0f + k;
      f.offset[i] = 10.0f + k;
    }
    if (k == 4) f.flags[0] |= kPixelSaturated;
    f.timestamp_s = k;
    frames.push_back(f);
  }
  const Frame all = AverageFrames(frames);
  const Frame a = AverageFrames({frames.begin(), frames.begin() + 3});
  const Frame b = AverageFrames({frames.begin() + 3, frames.end()});
  const Frame c = CombineAverages(a, 3, b, 4);
  EXPECT_NEAR(c.timestamp_s, all.timestamp_s, 1e-12);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(c.count[i], all.count[i]) << i;
    EXPECT_EQ(c.flags[i], all.flags[i]) << i;
    EXPECT_NEAR(c.amplitude[i], all.amplitude[i], 1e-4) << i;
    EXPECT_NEAR(c.offset[i], all.offset[i], 1e-5) << i;
    for (const auto& [mine, theirs] : {std::pair{&c.distance, &all.distance}, {&c.x, &all.x}, {&c.y, &all.y},
                                       {&c.z, &all.z}, {&c.distance_std, &all.distance_std},
                                       {&c.z_std, &all.z_std}, {&c.amplitude_std, &all.amplitude_std}}) {
      if (std::isnan((*theirs)[i])) {
        EXPECT_TRUE(std::isnan((*mine)[i])) << i;
      } else {
        EXPECT_NEAR((*mine)[i], (*theirs)[i], 1e-6 + 1e-5 * std::abs((*theirs)[i])) << i;
      }
    }
  }
  EXPECT_THROW(CombineAverages(a, 0, b, 4), std::invalid_argument);
  EXPECT_THROW(CombineAverages(frames[0], 1, b, 4), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::tof
