#pragma once
/// One capture of a session on disk: a folder of .npy images (tof/npy_file.h), one per image
/// of the averaged tof::Frame, each (height, width) in row-major order:
///   x.npy y.npy z.npy distance.npy (float32, m, frame C; NaN where invalid)
///   amplitude.npy offset.npy (float32, counts), flags.npy (uint8, tof::PixelFlag bits)
///   confidence.npy (float32) when the camera reports one
///   count.npy (uint16, valid samples) and x_std.npy y_std.npy z_std.npy distance_std.npy
///   amplitude_std.npy (float32, the σ of the average) for an averaged frame.
/// The bits are the frame's own, so reading a folder back gives the frame bit for bit.

#include <filesystem>
#include <string>
#include <vector>

#include "tofarm/tof/frame.h"

namespace tofarm::session {

/// Writes every image `frame` holds into `folder` (which must exist), each file atomically,
/// and returns the names of the images written (without ".npy"). Throws std::runtime_error
/// naming the file on a write failure.
std::vector<std::string> WriteCaptureImages(const std::filesystem::path& folder, const tof::Frame& frame);

/// Reads the images `images` of a width × height capture from `folder` into a frame (images
/// not named stay empty; `timestamp_s` is the caller's). Throws std::runtime_error naming the
/// file when one is missing or unreadable, std::invalid_argument naming it when its type or
/// shape is wrong, and for an image name tofarm does not know or a frame without x, y, z,
/// amplitude and flags.
tof::Frame ReadCaptureImages(const std::filesystem::path& folder, const std::vector<std::string>& images,
                             int width, int height);

}  // namespace tofarm::session
