#pragma once
/// Two averaged frames of the same static scene combined into the average of all their
/// frames: how an average is extended by more frames without keeping the first ones (the
/// calibration's adaptive averaging).

#include "tofarm/tof/frame.h"

namespace tofarm::tof {

/// The average of `frames_a` frames averaged into `a` and `frames_b` more averaged into `b`
/// (both AverageFrames' or a FrameAverager's results of the same camera): each pixel's mean
/// and standard deviation over all its valid samples (the pooled mean and the two sums of
/// squares with their means' difference: the pairwise update of Chan, Golub & LeVeque), as if
/// every frame had been averaged at once, up to rounding. Amplitude, offset and confidence
/// are weighted by the frame counts; flags as AverageFrames. Throws std::invalid_argument
/// when a frame is not an average, the sizes differ or a count is < 1.
Frame CombineAverages(const Frame& a, int frames_a, const Frame& b, int frames_b);

}  // namespace tofarm::tof
