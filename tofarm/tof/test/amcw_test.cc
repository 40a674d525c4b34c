#include "tofarm/tof/amcw.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "tofarm/common/units.h"

namespace tofarm::tof {
namespace {

constexpr double kTwoPi = 2 * common::kPi;

/// |a − b| on the circle.
double PhaseError(double a, double b) {
  const double d = std::fabs(a - b);
  return std::min(d, kTwoPi - d);
}

/// Captures C_k = B + A·sin(φ + k·π/2) in double (the capture convention).
std::array<double, 4> Synthesize(double a, double b, double phi) {
  std::array<double, 4> c{};
  for (int k = 0; k < 4; ++k) c[k] = b + a * std::sin(phi + k * common::kPi / 2);
  return c;
}

/// A dense grid over [0, 2π) with extra points hugging 0 and 2π.
std::vector<double> PhaseGrid() {
  std::vector<double> phis;
  const int n = 100000;
  for (int i = 0; i < n; ++i) phis.push_back(kTwoPi * i / n);
  for (double eps : {1e-15, 1e-13, 1e-11, 1e-9, 1e-7, 1e-5, 1e-3}) {
    phis.push_back(eps);
    phis.push_back(kTwoPi - eps);
    for (int q = 1; q < 8; ++q) {  // both sides of every octant boundary
      phis.push_back(q * common::kPi / 4 - eps);
      phis.push_back(q * common::kPi / 4 + eps);
    }
  }
  return phis;
}

TEST(AmcwTest, RoundTripRecoversAmplitudeOffsetAndPhase) {
  const std::vector<double> phis = PhaseGrid();
  double worst_exact = 0, worst_fast = 0;
  for (double a : {1.0, 37.5, 1000.0, 20000.0}) {
    for (double b : {a, 3 * a + 100, 40000.0}) {
      for (double phi : phis) {
        const auto c = Synthesize(a, b, phi);
        const Demodulated d = DemodulatePixel(c[0], c[1], c[2], c[3], 30e6);
        ASSERT_GE(d.phase, 0.0);
        ASSERT_LT(d.phase, kTwoPi);
        EXPECT_NEAR(d.amplitude, a, 1e-9 * b);
        EXPECT_NEAR(d.offset, b, 1e-12 * b);
        worst_exact = std::max(worst_exact, PhaseError(d.phase, phi));
        const double fast = FastPhase(c[0] - c[2], c[1] - c[3]);
        ASSERT_GE(fast, 0.0);
        ASSERT_LT(fast, kTwoPi);
        worst_fast = std::max(worst_fast, PhaseError(fast, phi));
      }
    }
  }
  EXPECT_LT(worst_exact, 1e-9);
  EXPECT_LT(worst_fast, 1e-9);
}

TEST(AmcwTest, FastPhaseMatchesAtan2EverywhereIncludingAxes) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-common::kPi, common::kPi);
  std::uniform_real_distribution<double> log_r(-3, 5);
  double worst = 0;
  auto check = [&](double s, double c) {
    double ref = std::atan2(s, c);
    if (ref < 0) ref += kTwoPi;
    if (ref >= kTwoPi) ref = 0;
    const double fast = FastPhase(s, c);
    EXPECT_GE(fast, 0.0) << s << " " << c;
    EXPECT_LT(fast, kTwoPi) << s << " " << c;
    worst = std::max(worst, PhaseError(fast, ref));
  };
  for (int i = 0; i < 1000000; ++i) {
    const double t = angle(rng), r = std::pow(10.0, log_r(rng));
    check(r * std::sin(t), r * std::cos(t));
  }
  // Integer differences as the frame path sees them, axes and diagonals included.
  for (int s = -300; s <= 300; ++s) {
    for (int c = -300; c <= 300; ++c) check(s, c);
  }
  for (double v : {1.0, 65535.0}) {
    for (auto [s, c] : std::vector<std::pair<double, double>>{
             {0, v}, {v, 0}, {0, -v}, {-v, 0}, {v, v}, {-v, v}, {v, -v}, {-v, -v}}) {
      check(s, c);
    }
  }
  EXPECT_EQ(FastPhase(0, 0), 0.0);
  EXPECT_EQ(FastPhase(0, 5), 0.0);
  EXPECT_NEAR(FastPhase(0, -5), common::kPi, 1e-15);
  EXPECT_LT(worst, 1e-14);
}

TEST(AmcwTest, DistanceIsPhaseOverFourPiTimesWavelength) {
  // Eq. 4: φ = π/2 at 30 MHz is a quarter of the unambiguous range c / (2 f).
  const auto c = Synthesize(1000, 2000, common::kPi / 2);
  const Demodulated d = DemodulatePixel(c[0], c[1], c[2], c[3], 30e6);
  EXPECT_NEAR(d.distance, common::kSpeedOfLight / (2 * 30e6) / 4, 1e-12);
}

/// Random 16-bit captures with some saturated and some low-amplitude pixels.
RawCaptures RandomCaptures(const CameraModel& cam, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phi(0, kTwoPi), amp(0, 15000), off(16000, 30000);
  std::uniform_int_distribution<int> kind(0, 19);
  RawCaptures raw;
  raw.Resize(cam.width(), cam.height());
  for (int i = 0; i < raw.pixel_count(); ++i) {
    const int k = kind(rng);
    const double a = k == 0 ? 1.5 : amp(rng);  // k == 0: below the 5-count threshold
    const auto c = Synthesize(a, off(rng), phi(rng));
    for (int j = 0; j < 4; ++j) {
      raw.c[j][i] = static_cast<std::uint16_t>(std::lround(std::clamp(c[j], 0.0, 65535.0)));
    }
    if (k == 1) raw.c[static_cast<std::size_t>(i % 4)][i] = 65535;  // saturated
  }
  return raw;
}

// Within `ulps` float ulps, or `abs_tol` (for values near 0, where a fixed absolute error is
// many ulps).
bool FloatClose(float a, float b, int ulps, float abs_tol = 0) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  const float tol =
      ulps * std::numeric_limits<float>::epsilon() * std::max(std::fabs(a), std::fabs(b));
  return std::fabs(a - b) <= tol + abs_tol;
}

TEST(AmcwTest, FramePathEqualsExactPath) {
  CameraConfig cfg = Sr4000Config();
  cfg.intrinsics.k1 = -0.2;
  cfg.intrinsics.p2 = 0.001;
  const CameraModel cam(cfg);
  const RawCaptures raw = RandomCaptures(cam, 3);
  Frame fast, exact;
  Demodulate(raw, cam, fast);
  DemodulateExact(raw, cam, exact);
  int saturated = 0, low = 0, valid = 0;
  for (int i = 0; i < raw.pixel_count(); ++i) {
    ASSERT_EQ(fast.flags[i], exact.flags[i]) << "pixel " << i;
    saturated += (fast.flags[i] & kPixelSaturated) != 0;
    low += (fast.flags[i] & kPixelLowAmplitude) != 0;
    valid += fast.valid(i);
    EXPECT_TRUE(FloatClose(fast.amplitude[i], exact.amplitude[i], 1)) << i;
    EXPECT_EQ(fast.offset[i], exact.offset[i]) << i;
    // The frame path's phase is single precision: within 2 ulps of the exact distance (4 for
    // x, y, z, the ray's rounding added), or 5 nm near 0 (the polynomial's 3.5e-9 rad).
    EXPECT_TRUE(FloatClose(fast.distance[i], exact.distance[i], 2, 5e-9f)) << i;
    EXPECT_TRUE(FloatClose(fast.x[i], exact.x[i], 4, 5e-9f)) << i;
    EXPECT_TRUE(FloatClose(fast.y[i], exact.y[i], 4, 5e-9f)) << i;
    EXPECT_TRUE(FloatClose(fast.z[i], exact.z[i], 4, 5e-9f)) << i;
  }
  // The random mix really exercises every flag.
  EXPECT_GT(saturated, 500);
  EXPECT_GT(low, 500);
  EXPECT_GT(valid, 20000);
}

TEST(AmcwTest, RangeOnlyOutputEqualsTheFullOneAndLeavesXyzAlone) {
  const CameraModel cam(Sr4000Config());
  const RawCaptures raw = RandomCaptures(cam, 4);
  Frame full, range;
  Demodulate(raw, cam, full);
  range.Resize(cam.width(), cam.height());
  std::fill(range.x.begin(), range.x.end(), 7.0f);
  Demodulate(raw, cam, range, DemodulateOutput::kNoCartesian);
  for (int i = 0; i < raw.pixel_count(); ++i) {
    ASSERT_EQ(range.flags[i], full.flags[i]) << i;
    ASSERT_EQ(range.amplitude[i], full.amplitude[i]) << i;
    ASSERT_EQ(range.offset[i], full.offset[i]) << i;
    ASSERT_TRUE(range.distance[i] == full.distance[i] ||
                (std::isnan(range.distance[i]) && std::isnan(full.distance[i])))
        << i;
    ASSERT_EQ(range.x[i], 7.0f) << i;
  }
}

TEST(AmcwTest, SaturatedAndLowAmplitudePixelsAreNanAndKeepAmplitude) {
  CameraConfig cfg = Sr4000Config();
  cfg.intrinsics.width = 4;
  cfg.intrinsics.height = 1;
  cfg.saturation_level_counts = 60000;
  cfg.min_amplitude_counts = 10;
  const CameraModel cam(cfg);
  RawCaptures raw;
  raw.Resize(4, 1);
  // Pixel 0: valid. 1: one capture at the level (saturated). 2: just below it (valid).
  // 3: amplitude 5 < 10 (low).
  const std::uint16_t px[4][4] = {{30000, 31000, 29000, 28000},
                                  {60000, 31000, 29000, 28000},
                                  {59999, 31000, 29000, 28000},
                                  {30005, 30000, 29995, 30000}};
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) raw.c[k][i] = px[i][k];
  }
  for (int path = 0; path < 2; ++path) {
    Frame f;
    if (path == 0)
      Demodulate(raw, cam, f);
    else
      DemodulateExact(raw, cam, f);
    EXPECT_EQ(f.flags[0], kPixelValid);
    EXPECT_EQ(f.flags[1], kPixelSaturated);
    EXPECT_EQ(f.flags[2], kPixelValid);
    EXPECT_EQ(f.flags[3], kPixelLowAmplitude);
    for (int i : {1, 3}) {
      EXPECT_TRUE(std::isnan(f.distance[i]));
      EXPECT_TRUE(std::isnan(f.x[i]));
      EXPECT_TRUE(std::isnan(f.y[i]));
      EXPECT_TRUE(std::isnan(f.z[i]));
    }
    EXPECT_FLOAT_EQ(f.amplitude[1], 0.5f * std::sqrt(31000.0f * 31000.0f + 3000.0f * 3000.0f));
    EXPECT_FLOAT_EQ(f.amplitude[3], 5.0f);
    EXPECT_FLOAT_EQ(f.offset[3], 30000.0f);
    EXPECT_TRUE(std::isfinite(f.distance[0]) && std::isfinite(f.z[2]));
  }
}

TEST(AmcwTest, CartesianPointsKeepTheRadialDistanceAlongTheRay) {
  const CameraModel cam(Sr4000Config());
  const RawCaptures raw = RandomCaptures(cam, 5);
  const Frame f = Demodulate(raw, cam);
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (!f.valid(i) || f.distance[i] < 1e-3f) continue;  // φ = 0 has no direction
    const double r =
        std::sqrt(double(f.x[i]) * f.x[i] + double(f.y[i]) * f.y[i] + double(f.z[i]) * f.z[i]);
    ASSERT_NEAR(r, f.distance[i], 4e-7 * f.distance[i]) << i;
    const common::Vector3 p(f.x[i], f.y[i], f.z[i]);
    ASSERT_NEAR(p.normalized().dot(cam.ray(i)), 1.0, 1e-12 + 1e-6) << i;
    ASSERT_GT(f.z[i], 0.0f);
  }
}

TEST(AmcwTest, PhaseNearTwoPiFromIntegerCapturesStaysBelowTheUnambiguousRange) {
  CameraConfig cfg = Sr4000Config();
  cfg.intrinsics.width = 2;
  cfg.intrinsics.height = 1;
  const CameraModel cam(cfg);
  RawCaptures raw;
  raw.Resize(2, 1);
  // s = C0 − C2 = −1, c = C1 − C3 = 30000: φ = 2π − 3.3e-5. Pixel 1: s = 0, φ = 0.
  const std::uint16_t px[2][4] = {{20000, 50000, 20001, 20000}, {20000, 50000, 20000, 20000}};
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 4; ++k) raw.c[k][i] = px[i][k];
  }
  const Frame f = Demodulate(raw, cam);
  const double range = cfg.UnambiguousRange();
  const double expected = (kTwoPi - std::atan2(1.0, 30000.0)) / kTwoPi * range;
  EXPECT_NEAR(f.distance[0], expected, 1e-6);
  EXPECT_LT(f.distance[0], range);
  EXPECT_EQ(f.distance[1], 0.0f);
}

TEST(AmcwTest, WrongSizeThrowsAndBuffersAreReused) {
  const CameraModel cam(Sr4000Config());
  RawCaptures raw;
  raw.Resize(10, 10);
  Frame f;
  EXPECT_THROW(Demodulate(raw, cam, f), std::invalid_argument);
  EXPECT_THROW(DemodulateExact(raw, cam, f), std::invalid_argument);
  raw = RandomCaptures(cam, 9);
  Demodulate(raw, cam, f);
  const float* before = f.x.data();
  Demodulate(raw, cam, f);
  EXPECT_EQ(before, f.x.data());
}

}  // namespace
}  // namespace tofarm::tof
