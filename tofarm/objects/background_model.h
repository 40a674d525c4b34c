#pragma once
/// The range background of a scene: per pixel, the mean radial distance, its single-frame
/// standard deviation, the mean amplitude and the mean calibrated x, y, z, taken from an
/// average of N frames with the arm parked at its rest pose. New objects are what is nearer
/// than this background (change_detection.h); the table plane under an object is fitted to
/// the background's x, y, z (object_location.h).
///
/// File format (docs/formats.md, "Range background"): a text header, then the six images as
/// raw little-endian IEEE-754 float32, so a save → load round trip is bit for bit.
///
/// Frame C: camera frame (x right, y down, z forward). Lengths in metres.

#include <filesystem>
#include <vector>

#include "tofarm/tof/frame.h"

namespace tofarm::objects {

struct BackgroundModel {
  int width = 0;
  int height = 0;
  int frames = 0;                   ///< frames averaged
  std::vector<float> distance;      ///< mean radial distance, m; NaN where never valid
  std::vector<float> distance_std;  ///< single-frame standard deviation of the distance, m; NaN where unknown
  std::vector<float> amplitude;     ///< mean amplitude, the camera's units
  std::vector<float> x, y, z;       ///< mean calibrated coordinates in C, m; NaN where invalid

  int pixel_count() const { return width * height; }
  bool valid(int i) const { return distance[static_cast<std::size_t>(i)] == distance[static_cast<std::size_t>(i)]; }
};

/// The background from an averaged frame (tof::Camera::CaptureAveraged: its distance_std is
/// used; a frame of one capture has none, so σ is NaN and the detection's floor applies).
/// Throws std::invalid_argument when the frame is empty or `frames` < 1.
BackgroundModel BackgroundFromFrame(const tof::Frame& averaged, int frames);

/// Writes the model (atomically). Throws std::runtime_error naming the file on failure.
void SaveBackground(const BackgroundModel& model, const std::filesystem::path& path);
/// Reads a model written by SaveBackground. Throws std::runtime_error naming the file and
/// what is wrong (missing, not a background file, wrong version, truncated).
BackgroundModel LoadBackground(const std::filesystem::path& path);

}  // namespace tofarm::objects
