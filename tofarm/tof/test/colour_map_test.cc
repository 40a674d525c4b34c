#include "tofarm/tof/colour_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace tofarm::tof {
namespace {

TEST(ColourMapTest, LightnessRisesAndStepsArePerceptuallyEqual) {
  double min_step = 1e9, max_step = 0;
  for (int k = 1; k < 256; ++k) {
    const auto a = RangeColourOklab(k - 1), b = RangeColourOklab(k);
    EXPECT_GT(b[0], a[0]) << k;  // monotonic lightness: reads as an order in grey too
    const double step = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    min_step = std::min(min_step, step);
    max_step = std::max(max_step, step);
  }
  EXPECT_LT(max_step / min_step, 1.02);  // equal Oklab distance between neighbours
  EXPECT_NEAR(RangeColourOklab(0)[0], 0.30, 1e-9);
  EXPECT_NEAR(RangeColourOklab(255)[0], 0.93, 1e-9);
}

TEST(ColourMapTest, EndsAreDarkBlueAndLightYellowAndNanIsMagenta) {
  const Rgb8 lo = RangeColour(0.0), hi = RangeColour(1.0);
  EXPECT_GT(lo[2], lo[0]);
  EXPECT_GT(lo[2], lo[1]);
  EXPECT_GT(hi[0], 200);
  EXPECT_GT(hi[1], 200);
  EXPECT_LT(hi[2], hi[0]);
  EXPECT_EQ(RangeColour(std::numeric_limits<double>::quiet_NaN()), kNanColour);
  EXPECT_EQ(RangeColour(-3.0), lo);
  EXPECT_EQ(RangeColour(7.0), hi);
  // No colour of the map is close to the NaN colour.
  int closest = 1 << 30;
  for (int k = 0; k < 256; ++k) {
    const Rgb8 c = RangeColour(k / 255.0);
    int d2 = 0;
    for (int j = 0; j < 3; ++j) d2 += (c[j] - kNanColour[j]) * (c[j] - kNanColour[j]);
    closest = std::min(closest, d2);
  }
  EXPECT_GT(closest, 150 * 150);
}

}  // namespace
}  // namespace tofarm::tof
