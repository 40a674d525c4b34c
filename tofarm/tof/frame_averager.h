#pragma once
/// Streaming per-pixel average of frames (the paper averages 50 captures): frames are added
/// one at a time and not kept, with the definitions of AverageFrames (frame.h). For cameras
/// whose x, y, z are the pixel's ray times its radial distance (tof::Demodulate's output,
/// and the simulator's), the averager can derive their means and standard deviations from
/// the distance's, so the frames need no x, y, z (DemodulateOutput::kNoCartesian).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::tof {

class FrameAverager {
 public:
  /// Averages all six quantities of frames of `pixels` pixels.
  explicit FrameAverager(std::size_t pixels);
  /// Averages amplitude, offset and distance; x, y, z and their σ follow from the distance
  /// along `camera`'s rays (frames must come from it). `camera` must outlive the averager.
  explicit FrameAverager(const CameraModel& camera);

  /// Starts over, keeping the memory.
  void Reset();
  /// Adds one frame (its size must match; std::invalid_argument otherwise).
  void Add(const Frame& frame);
  /// The frames added so far.
  int frames() const { return frames_; }
  std::size_t pixel_count() const { return n_; }
  /// The average, as AverageFrames gives it (counts, standard deviations, flags).
  Frame Result(int width, int height) const;

 private:
  struct QuantitySums {
    std::vector<float> shift, s1, s2;
  };
  int quantities() const;
  const std::vector<float>& count(int k) const;
  double MeanD(int k, std::size_t i) const;
  float Mean(int k, std::size_t i) const { return static_cast<float>(MeanD(k, i)); }
  float Std(int k, std::size_t i) const;

  std::size_t n_;
  const CameraModel* rays_ = nullptr;  // x, y, z from the distance when set
  std::vector<QuantitySums> sums_;
  std::vector<float> amp_n_, off_n_, xyz_n_;  // samples taken, per pixel
  std::vector<std::uint8_t> saturated_, all_flags_, offset_nan_;
  std::vector<std::uint8_t> amp_ok_, off_ok_, xyz_ok_;  // scratch, per frame
  double t_sum_ = 0;
  int frames_ = 0;
};

}  // namespace tofarm::tof
