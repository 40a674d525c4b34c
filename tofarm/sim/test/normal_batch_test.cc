#include "tofarm/sim/normal_batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace tofarm::sim {
namespace {

// Fraction of a standard normal beyond ±k: erfc(k/√2).
double TwoSidedTail(double k) { return std::erfc(k / std::sqrt(2.0)); }

TEST(NormalBatchTest, MomentsAndTailsAreThoseOfAStandardNormal) {
  constexpr std::size_t kN = 1 << 21;
  std::vector<float> z(kN);
  NormalBatch gen(42);
  gen.Fill(z.data(), z.size());
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0, lag = 0;
  std::size_t beyond[4] = {0, 0, 0, 0};
  float largest = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    const double v = z[i];
    s1 += v;
    s2 += v * v;
    s3 += v * v * v;
    s4 += v * v * v * v;
    if (i > 0) lag += v * z[i - 1];
    for (int k = 1; k <= 4; ++k) beyond[k - 1] += std::abs(v) > k;
    largest = std::max(largest, std::abs(z[i]));
  }
  const double n = kN;
  const double mean = s1 / n, var = s2 / n - mean * mean;
  // Standard errors for N = 2^21: mean 7e-4, variance 1e-3, skewness 1.7e-3, kurtosis 3.4e-3.
  EXPECT_NEAR(mean, 0, 4e-3);
  EXPECT_NEAR(var, 1, 5e-3);
  EXPECT_NEAR(s3 / n, 0, 1e-2);
  EXPECT_NEAR(s4 / n, 3, 2.5e-2);
  EXPECT_NEAR(lag / n, 0, 4e-3);
  for (int k = 1; k <= 4; ++k) {
    const double p = TwoSidedTail(k);
    const double se = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(beyond[k - 1] / n, p, 5 * se + 1e-7) << "beyond " << k << " sigma";
  }
  EXPECT_LT(largest, 5.8f);
  EXPECT_GT(largest, 4.5f);
}

TEST(NormalBatchTest, PairsFromOneDrawAreUncorrelated) {
  // Variates i and i + 16 of a block come from the same two uniforms (cos and sin).
  constexpr std::size_t kN = 32 * 40000;
  std::vector<float> z(kN);
  NormalBatch gen(7);
  gen.Fill(z.data(), z.size());
  double c = 0, c2 = 0;
  for (std::size_t b = 0; b < kN; b += 32) {
    for (int j = 0; j < 16; ++j) {
      const double a = z[b + j], s = z[b + 16 + j];
      c += a * s;
      c2 += (a * a - 1) * (s * s - 1);  // dependence beyond correlation
    }
  }
  EXPECT_NEAR(c / (kN / 2), 0, 1e-2);
  EXPECT_NEAR(c2 / (kN / 2), 0, 3e-2);
}

TEST(NormalBatchTest, SameSeedSameVariatesAndAnyLength) {
  NormalBatch a(5), b(5), c(6);
  std::vector<float> za(1000), zb(1000), zc(1000);
  a.Fill(za.data(), 37);  // a length that is not a multiple of a block
  a.Fill(za.data() + 37, 963);
  b.Fill(zb.data(), 37);
  b.Fill(zb.data() + 37, 963);
  c.Fill(zc.data(), 1000);
  EXPECT_EQ(za, zb);
  EXPECT_NE(za, zc);
  for (float v : za) EXPECT_TRUE(std::isfinite(v));
  a.Reseed(5);
  std::vector<float> again(37);
  a.Fill(again.data(), 37);
  EXPECT_TRUE(std::equal(again.begin(), again.end(), za.begin()));
}

}  // namespace
}  // namespace tofarm::sim
