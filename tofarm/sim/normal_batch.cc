#include "tofarm/sim/normal_batch.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "tofarm/common/target_clones.h"

// FillBlocks is compiled for several instruction sets (TOFARM_TARGET_CLONES); the file is
// built with -ffp-contract=off so every clone rounds alike.

namespace tofarm::sim {
namespace {

constexpr int kLanes = NormalBatch::kLanes;
constexpr int kPerBlock = 2 * kLanes;  // variates per step of the 16 streams

inline std::uint32_t Rotl32(std::uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }

// One xoshiro128++ step (Blackman & Vigna) of one lane.
inline std::uint32_t Next(std::uint32_t& s0, std::uint32_t& s1, std::uint32_t& s2,
                          std::uint32_t& s3) {
  const std::uint32_t result = Rotl32(s0 + s3, 7) + s0;
  const std::uint32_t t = s1 << 9;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = Rotl32(s3, 11);
  return result;
}

// ln u for u in [2^-24, 1]: u = m·2^e with m in [√½, √2), ln m = 2·atanh(s) with
// s = (m − 1)/(m + 1), |s| ≤ 0.1716, by its series to s⁹ (next term below 1e-9).
inline float Log(float u) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(u);
  // Mantissa in [√½, √2): compare the mantissa bits with those of √2 (0x3FB504F3).
  const std::int32_t high = (bits & 0x007FFFFFu) > 0x003504F3u ? 1 : 0;
  const std::int32_t e = static_cast<std::int32_t>(bits >> 23) - 127 + high;
  // m = u / 2^e, by putting the exponent of 2^0 (or 2^-1 when high) in place of u's.
  const float m = std::bit_cast<float>((bits & 0x007FFFFFu) |
                                       (static_cast<std::uint32_t>(127 - high) << 23));
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float series =
      1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9))));
  return 2.0f * s * series + static_cast<float>(e) * 0.693147180559945f;
}

// Box–Muller for `blocks` steps of the 16 streams: 32 variates per step.
TOFARM_TARGET_CLONES
void FillBlocks(std::uint32_t* __restrict s0, std::uint32_t* __restrict s1,
                std::uint32_t* __restrict s2, std::uint32_t* __restrict s3,
                float* __restrict out, std::size_t blocks) {
  constexpr float kTwoPow24 = 1.0f / 16777216.0f;
  constexpr float kHalfPi = 1.57079632679489662f;
  for (std::size_t b = 0; b < blocks; ++b) {
    float* o = out + b * kPerBlock;
    for (int j = 0; j < kLanes; ++j) {
      const std::uint32_t a = Next(s0[j], s1[j], s2[j], s3[j]);
      const std::uint32_t c = Next(s0[j], s1[j], s2[j], s3[j]);
      // Radius from 24 bits of a: u in [2^-24, 1], so |z| ≤ √(48 ln 2) = 5.77.
      // (Converted through int32: the values fit, and signed conversion vectorises everywhere.)
      const float u = static_cast<float>(static_cast<std::int32_t>((a >> 8) + 1u)) * kTwoPow24;
      const float r = std::sqrt(-2.0f * Log(u));
      // Angle: a quadrant from the top two bits of c, then x in [−π/4, π/4) from 24 more.
      const float f = static_cast<float>(static_cast<std::int32_t>((c >> 6) & 0x00FFFFFFu));
      const float x = (f * kTwoPow24 - 0.5f) * kHalfPi;
      const float x2 = x * x;
      // sin x to x⁷ and cos x to x⁸ (errors below 3e-7 and 3e-8 on |x| ≤ π/4).
      const float sx = x * (1.0f + x2 * (-1.0f / 6 + x2 * (1.0f / 120 + x2 * (-1.0f / 5040))));
      const float cx =
          1.0f + x2 * (-0.5f + x2 * (1.0f / 24 + x2 * (-1.0f / 720 + x2 * (1.0f / 40320))));
      const std::uint32_t q = c >> 30;
      // Turn (cos, sin) by q quarter turns: (c, s), (−s, c), (−c, −s), (s, −c).
      const bool odd = (q & 1u) != 0;
      const bool flip = (q & 2u) != 0;
      float zc = odd ? -sx : cx;
      float zs = odd ? cx : sx;
      zc = flip ? -zc : zc;
      zs = flip ? -zs : zs;
      o[j] = r * zc;
      o[kLanes + j] = r * zs;
    }
  }
}

}  // namespace

void NormalBatch::Reseed(std::uint64_t seed) {
  std::uint64_t x = seed ^ 0x6a09e667f3bcc909ull;  // a stream apart from TofSensor's own
  for (int j = 0; j < kLanes; ++j) {
    const std::uint64_t w0 = SplitMix64(x), w1 = SplitMix64(x);
    s0_[j] = static_cast<std::uint32_t>(w0);
    s1_[j] = static_cast<std::uint32_t>(w0 >> 32);
    s2_[j] = static_cast<std::uint32_t>(w1);
    s3_[j] = static_cast<std::uint32_t>(w1 >> 32) | 1u;  // never the all-zero state
  }
}

void NormalBatch::Fill(float* out, std::size_t n) {
  const std::size_t whole = n / kPerBlock;
  FillBlocks(s0_.data(), s1_.data(), s2_.data(), s3_.data(), out, whole);
  const std::size_t rest = n - whole * kPerBlock;
  if (rest > 0) {
    alignas(64) float tail[kPerBlock];
    FillBlocks(s0_.data(), s1_.data(), s2_.data(), s3_.data(), tail, 1);
    std::copy(tail, tail + rest, out + whole * kPerBlock);
  }
}

}  // namespace tofarm::sim
