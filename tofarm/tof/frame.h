#pragma once
/// Images a range camera produces, stored row-major (index = v * width + u).
///
/// `RawCaptures` are the four phase-stepped captures C0..C3 of one AMCW frame
/// (capture convention in docs/tof_model.md: C_k = B + A·sin(φ + k·π/2)).
/// `Frame` is a processed frame: amplitude, offset, radial distance and the
/// calibrated Cartesian x, y, z in camera frame C (metres), with per-pixel flags.
/// An invalid pixel has NaN distance and NaN x, y, z but keeps its amplitude, as
/// the SR4000 does for saturated pixels.

#include <array>
#include <cstdint>
#include <vector>

namespace tofarm::tof {

/// Per-pixel flag bits.
enum PixelFlag : std::uint8_t {
  kPixelValid = 1u << 0,         ///< distance and x, y, z are finite and usable
  kPixelSaturated = 1u << 1,     ///< some capture reached the saturation level
  kPixelLowAmplitude = 1u << 2,  ///< amplitude below the camera's threshold
};

/// Four raw captures, in counts.
struct RawCaptures {
  int width = 0;
  int height = 0;
  std::array<std::vector<std::uint16_t>, 4> c;

  int pixel_count() const { return width * height; }
  /// Allocates four zeroed images.
  void Resize(int w, int h);
};

struct Frame {
  int width = 0;
  int height = 0;
  std::vector<float> amplitude;  ///< A, counts (or the file's units for camera files)
  std::vector<float> offset;     ///< B, counts; NaN where unknown (e.g. SR4000 files)
  std::vector<float> distance;   ///< radial distance, m; NaN when invalid
  std::vector<float> x, y, z;    ///< calibrated coordinates in frame C, m; NaN when invalid
  std::vector<std::uint8_t> flags;  ///< PixelFlag bits
  /// The camera's per-pixel confidence where it reports one (SR4000 files: 0–7, higher is
  /// better); empty when unknown.
  std::vector<float> confidence;
  /// Averaged frames only (empty otherwise): valid samples per pixel and their standard
  /// deviations (sample standard deviation, n − 1; NaN where fewer than two samples).
  std::vector<std::uint16_t> count;
  std::vector<float> distance_std, x_std, y_std, z_std, amplitude_std;
  double timestamp_s = 0;  ///< capture time (camera clock or simulated clock), s

  int pixel_count() const { return width * height; }
  bool valid(int i) const { return (flags[static_cast<std::size_t>(i)] & kPixelValid) != 0; }
  bool averaged() const { return !count.empty(); }
  /// Allocates every image (not the averaging ones nor confidence, which are cleared):
  /// amplitude/offset 0, others NaN, flags 0.
  void Resize(int w, int h);
};

/// Averages frames pixel by pixel, ignoring NaN samples (the paper averages 50 captures).
/// A pixel is valid in the result when at least one sample was valid; the result keeps
/// each pixel's valid-sample count and standard deviations, and the OR of the saturated
/// flags. Amplitude and offset are averaged over all samples (NaN ones ignored); confidence
/// is averaged when every frame has one. Throws std::invalid_argument when `frames` is empty or sizes differ.
Frame AverageFrames(const std::vector<Frame>& frames);

}  // namespace tofarm::tof
