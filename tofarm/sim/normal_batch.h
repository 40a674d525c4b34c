#pragma once
/// Standard normal variates in bulk for the sensor's per-frame noise: 16 independent
/// xoshiro128++ streams side by side (so the loop vectorises) and the Box–Muller transform in
/// single precision. About 30× cheaper per variate than one scalar ziggurat draw at a time,
/// which matters because every simulated frame needs four variates per pixel (101,376 for a
/// 176 × 144 frame). The same seed gives the same variates on every x86-64 (the code is
/// compiled without contracting multiply-adds, so the AVX2/AVX-512 clones round as the
/// baseline does). Accuracy and limits in docs/tof_model.md ("Noise generation").

#include <array>
#include <cstddef>
#include <cstdint>

namespace tofarm::sim {

/// SplitMix64 (Steele, Lea & Flood): the next 64-bit word of the sequence with state `x`;
/// the simulator seeds its generators' states with it.
inline std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

class NormalBatch {
 public:
  static constexpr int kLanes = 16;

  explicit NormalBatch(std::uint64_t seed = 0) { Reseed(seed); }
  void Reseed(std::uint64_t seed);

  /// Writes n standard normal variates (mean 0, variance 1) to out. The transform maps two
  /// 24-bit uniforms to two variates, so |z| < 5.9 (the tail beyond has probability 4e-9).
  void Fill(float* out, std::size_t n);

 private:
  // State of the 16 streams, one array per state word (structure of arrays).
  alignas(64) std::array<std::uint32_t, kLanes> s0_{}, s1_{}, s2_{}, s3_{};
};

}  // namespace tofarm::sim
