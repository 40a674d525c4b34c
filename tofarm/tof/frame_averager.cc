#include "tofarm/tof/frame_averager.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tofarm/common/target_clones.h"

namespace tofarm::tof {
namespace {

enum { kAmplitude = 0, kOffset, kDistance, kX, kY, kZ };

// One quantity's running sums over frames, per pixel, taken about each pixel's first sample
// (`shift`) so the variance does not cancel; structure of arrays, so the update vectorises.
// Single precision: the sums are of deviations from the first sample, a few σ each, so their
// rounding (relative 6e-8 per frame) stays far below the statistics' own scatter, and the
// state of a 176 × 144 frame's six quantities stays small enough to stream fast (1.8 MB).

// Adds the samples of one quantity where ok[i], with n[i] the samples taken so far (before
// this one; the caller counts). Branch-free: a rejected sample, NaN or not, adds zero. Built
// with -ffp-contract=off, so every clone rounds alike.
TOFARM_TARGET_CLONES
void AddSamples(const float* __restrict v, const std::uint8_t* __restrict ok,
                const float* __restrict n, std::size_t size, float* __restrict shift,
                float* __restrict s1, float* __restrict s2) {
  for (std::size_t i = 0; i < size; ++i) {
    const float use = ok[i];  // 0 or 1
    const float x = v[i];
    const float sh = use - n[i] == 1.0f ? x : shift[i];  // the first sample: use 1, n 0
    const float d = use != 0.0f ? x - sh : 0.0f;
    shift[i] = sh;
    s1[i] += d;
    s2[i] += d * d;
  }
}

// n[i] += ok[i].
TOFARM_TARGET_CLONES
void Count(const std::uint8_t* __restrict ok, std::size_t size, float* __restrict n) {
  for (std::size_t i = 0; i < size; ++i) n[i] += ok[i];
}

// Which samples of a frame count: amplitude and offset where not NaN, the distance (and x, y,
// z) where the pixel is valid and they are finite; and the flags' running OR / AND. Without
// x, y, z (x == nullptr) they are the finite ray times d. Two loops, so each vectorises.
template <bool kWithXyz>
[[gnu::always_inline]] inline void ClassifyImpl(
    const float* __restrict a, const float* __restrict o, const float* __restrict d,
    const float* __restrict x, const float* __restrict y, const float* __restrict z,
    const std::uint8_t* __restrict fl, std::size_t size, std::uint8_t* __restrict amp_ok,
    std::uint8_t* __restrict off_ok, std::uint8_t* __restrict xyz_ok,
    std::uint8_t* __restrict saturated, std::uint8_t* __restrict all_flags,
    std::uint8_t* __restrict offset_nan) {
  constexpr float kMax = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t flags = fl[i];
    saturated[i] |= flags & kPixelSaturated;
    all_flags[i] &= flags;
    const std::uint8_t off = o[i] == o[i] ? 1 : 0;
    amp_ok[i] = a[i] == a[i] ? 1 : 0;
    off_ok[i] = off;
    offset_nan[i] |= off ^ 1;
    // |v| <= max is false for NaN and ±inf: finite.
    std::uint8_t finite = std::abs(d[i]) <= kMax ? 1 : 0;
    if constexpr (kWithXyz) {
      finite &= (std::abs(x[i]) <= kMax ? 1 : 0) & (std::abs(y[i]) <= kMax ? 1 : 0) &
                (std::abs(z[i]) <= kMax ? 1 : 0);
    }
    xyz_ok[i] = ((flags & kPixelValid) != 0 ? 1 : 0) & finite;
  }
}

TOFARM_TARGET_CLONES
void Classify(const Frame& f, bool with_xyz, std::size_t size, std::uint8_t* amp_ok,
              std::uint8_t* off_ok, std::uint8_t* xyz_ok, std::uint8_t* saturated,
              std::uint8_t* all_flags, std::uint8_t* offset_nan) {
  if (with_xyz) {
    ClassifyImpl<true>(f.amplitude.data(), f.offset.data(), f.distance.data(), f.x.data(),
                       f.y.data(), f.z.data(), f.flags.data(), size, amp_ok, off_ok, xyz_ok,
                       saturated, all_flags, offset_nan);
  } else {
    ClassifyImpl<false>(f.amplitude.data(), f.offset.data(), f.distance.data(), nullptr,
                        nullptr, nullptr, f.flags.data(), size, amp_ok, off_ok, xyz_ok,
                        saturated, all_flags, offset_nan);
  }
}

}  // namespace

// Running per-pixel sums over frames, frame by frame (cache-friendly, unlike averaging a
// vector of frames pixel by pixel), with the definitions of AverageFrames. Per pixel and
// quantity: the first sample (`shift`) and the sums of the deviations from it and of their
// squares, in single precision: the deviations are a few σ each, so the sums' rounding
// (relative 6e-8 per frame) stays far below the statistics' own scatter, and the state stays
// small enough to stream fast.
FrameAverager::FrameAverager(std::size_t pixels)
    : n_(pixels),
      sums_(6, QuantitySums{std::vector<float>(pixels, 0), std::vector<float>(pixels, 0),
                            std::vector<float>(pixels, 0)}),
      amp_n_(pixels, 0),
      off_n_(pixels, 0),
      xyz_n_(pixels, 0),
      saturated_(pixels, 0),
      all_flags_(pixels, 0xFF),
      offset_nan_(pixels, 0),
      amp_ok_(pixels),
      off_ok_(pixels),
      xyz_ok_(pixels) {}

FrameAverager::FrameAverager(const CameraModel& camera)
    : FrameAverager(static_cast<std::size_t>(camera.pixel_count())) {
  rays_ = &camera;
  sums_.resize(3);
}

int FrameAverager::quantities() const { return static_cast<int>(sums_.size()); }

void FrameAverager::Reset() {
  for (QuantitySums& q : sums_) {
    std::fill(q.shift.begin(), q.shift.end(), 0.0f);
    std::fill(q.s1.begin(), q.s1.end(), 0.0f);
    std::fill(q.s2.begin(), q.s2.end(), 0.0f);
  }
  for (auto* v : {&amp_n_, &off_n_, &xyz_n_}) std::fill(v->begin(), v->end(), 0.0f);
  std::fill(saturated_.begin(), saturated_.end(), 0);
  std::fill(all_flags_.begin(), all_flags_.end(), 0xFF);
  std::fill(offset_nan_.begin(), offset_nan_.end(), 0);
  t_sum_ = 0;
  frames_ = 0;
}

void FrameAverager::Add(const Frame& f) {
  const bool with_xyz = rays_ == nullptr;
  if (static_cast<std::size_t>(f.pixel_count()) != n_ || f.amplitude.size() != n_ ||
      f.offset.size() != n_ || f.distance.size() != n_ || f.flags.size() != n_ ||
      (with_xyz && (f.x.size() != n_ || f.y.size() != n_ || f.z.size() != n_))) {
    throw std::invalid_argument("FrameAverager: a frame of " + std::to_string(f.pixel_count()) +
                                " pixels, expected " + std::to_string(n_));
  }
  t_sum_ += f.timestamp_s;
  ++frames_;
  Classify(f, with_xyz, n_, amp_ok_.data(), off_ok_.data(), xyz_ok_.data(), saturated_.data(),
           all_flags_.data(), offset_nan_.data());
  const float* src[6] = {f.amplitude.data(), f.offset.data(), f.distance.data(),
                         with_xyz ? f.x.data() : nullptr, with_xyz ? f.y.data() : nullptr,
                         with_xyz ? f.z.data() : nullptr};
  for (int k = 0; k < quantities(); ++k) {
    QuantitySums& q = sums_[static_cast<std::size_t>(k)];
    const std::uint8_t* ok =
        k == kAmplitude ? amp_ok_.data() : k == kOffset ? off_ok_.data() : xyz_ok_.data();
    AddSamples(src[k], ok, count(k).data(), n_, q.shift.data(), q.s1.data(), q.s2.data());
  }
  Count(amp_ok_.data(), n_, amp_n_.data());
  Count(off_ok_.data(), n_, off_n_.data());
  Count(xyz_ok_.data(), n_, xyz_n_.data());
}

const std::vector<float>& FrameAverager::count(int k) const {
  return k == kAmplitude ? amp_n_ : k == kOffset ? off_n_ : xyz_n_;
}

double FrameAverager::MeanD(int k, std::size_t i) const {
  const QuantitySums& q = sums_[static_cast<std::size_t>(k)];
  const double n = count(k)[i];
  return n > 0 ? q.shift[i] + static_cast<double>(q.s1[i]) / n
               : std::numeric_limits<double>::quiet_NaN();
}

float FrameAverager::Std(int k, std::size_t i) const {
  const QuantitySums& q = sums_[static_cast<std::size_t>(k)];
  const double n = count(k)[i];
  if (n < 2) return std::numeric_limits<float>::quiet_NaN();
  const double s1 = q.s1[i], s2 = q.s2[i];
  const double var = std::max(0.0, (s2 - s1 * s1 / n) / (n - 1));
  return static_cast<float>(std::sqrt(var));
}

Frame FrameAverager::Result(int width, int height) const {
  if (static_cast<std::size_t>(width) * static_cast<std::size_t>(height) != n_) {
    throw std::invalid_argument("FrameAverager::Result: " + std::to_string(width) + "x" +
                                std::to_string(height) + " is not " + std::to_string(n_) +
                                " pixels");
  }
  Frame out;
  out.Resize(width, height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.count.assign(n_, 0);
  for (auto* v : {&out.distance_std, &out.x_std, &out.y_std, &out.z_std, &out.amplitude_std}) {
    v->assign(n_, nan);
  }
  out.timestamp_s = frames_ > 0 ? t_sum_ / frames_ : 0;
  for (std::size_t i = 0; i < n_; ++i) {
    out.amplitude[i] = Mean(kAmplitude, i);
    out.amplitude_std[i] = Std(kAmplitude, i);
    const auto offset_count = static_cast<int>(off_n_[i]);
    out.offset[i] = offset_nan_[i] && offset_count == 0 ? nan : Mean(kOffset, i);
    const auto valid = static_cast<int>(xyz_n_[i]);
    out.count[i] = static_cast<std::uint16_t>(std::min(valid, 65535));
    if (valid > 0) {
      out.flags[i] = static_cast<std::uint8_t>(kPixelValid | saturated_[i]);
      out.distance[i] = Mean(kDistance, i);
      out.distance_std[i] = Std(kDistance, i);
      if (rays_ != nullptr) {
        const double d = MeanD(kDistance, i), sd = out.distance_std[i];
        const common::Vector3 ray = rays_->ray(static_cast<int>(i));
        out.x[i] = static_cast<float>(ray.x() * d);
        out.y[i] = static_cast<float>(ray.y() * d);
        out.z[i] = static_cast<float>(ray.z() * d);
        out.x_std[i] = static_cast<float>(std::abs(ray.x()) * sd);
        out.y_std[i] = static_cast<float>(std::abs(ray.y()) * sd);
        out.z_std[i] = static_cast<float>(std::abs(ray.z()) * sd);
      } else {
        out.x[i] = Mean(kX, i);
        out.y[i] = Mean(kY, i);
        out.z[i] = Mean(kZ, i);
        out.x_std[i] = Std(kX, i);
        out.y_std[i] = Std(kY, i);
        out.z_std[i] = Std(kZ, i);
      }
    } else {
      out.flags[i] = static_cast<std::uint8_t>((all_flags_[i] & ~kPixelValid) | saturated_[i]);
    }
  }
  return out;
}

}  // namespace tofarm::tof
