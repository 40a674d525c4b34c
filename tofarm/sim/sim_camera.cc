#include "tofarm/sim/sim_camera.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tofarm/tof/amcw.h"

namespace tofarm::sim {
namespace {

constexpr double kReadoutS = 0.004;
constexpr double kMinFramePeriodS = 1.0 / 50;

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define TOFARM_AVERAGE_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define TOFARM_AVERAGE_CLONES
#endif

// One quantity's running sums over frames, per pixel, taken about each pixel's first sample
// (`shift`) so the variance does not cancel; structure of arrays, so the update vectorises.
// Single precision: the sums are of deviations from the first sample, a few σ each, so their
// rounding (relative 6e-8 per frame) stays far below the statistics' own scatter, and the
// state of a 176 × 144 frame's six quantities stays small enough to stream fast (1.8 MB).
struct QuantitySums {
  std::vector<float> shift, s1, s2;
  explicit QuantitySums(std::size_t size) : shift(size, 0), s1(size, 0), s2(size, 0) {}
};

// Adds the samples of one quantity where ok[i], with n[i] the samples taken so far (before
// this one; the caller counts). Branch-free: a rejected sample, NaN or not, adds zero. Built
// with -ffp-contract=off, so every clone rounds alike.
TOFARM_AVERAGE_CLONES
void AddSamples(const float* __restrict v, const std::uint8_t* __restrict ok,
                const float* __restrict n, std::size_t size, float* __restrict shift,
                float* __restrict s1, float* __restrict s2) {
  for (std::size_t i = 0; i < size; ++i) {
    const float use = ok[i];  // 0 or 1
    const float x = v[i];
    const float sh = use + n[i] == 1.0f ? x : shift[i];  // the first sample: use 1, n 0
    const float d = use != 0.0f ? x - sh : 0.0f;
    shift[i] = sh;
    s1[i] += d;
    s2[i] += d * d;
  }
}

// n[i] += ok[i].
TOFARM_AVERAGE_CLONES
void Count(const std::uint8_t* __restrict ok, std::size_t size, float* __restrict n) {
  for (std::size_t i = 0; i < size; ++i) n[i] += ok[i];
}

// Which samples of a frame count: amplitude and offset where not NaN, the distance where the
// pixel is valid and it is finite; and the flags' running OR / AND.
TOFARM_AVERAGE_CLONES
void Classify(const tof::Frame& f, std::size_t size, std::uint8_t* __restrict amp_ok,
              std::uint8_t* __restrict off_ok, std::uint8_t* __restrict xyz_ok,
              std::uint8_t* __restrict saturated, std::uint8_t* __restrict all_flags,
              std::uint8_t* __restrict offset_nan) {
  const float* a = f.amplitude.data();
  const float* o = f.offset.data();
  const float* d = f.distance.data();
  const std::uint8_t* fl = f.flags.data();
  constexpr float kMax = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t flags = fl[i];
    saturated[i] |= flags & tof::kPixelSaturated;
    all_flags[i] &= flags;
    const std::uint8_t off = o[i] == o[i] ? 1 : 0;
    amp_ok[i] = a[i] == a[i] ? 1 : 0;
    off_ok[i] = off;
    offset_nan[i] |= off ^ 1;
    // |v| <= max is false for NaN and ±inf: finite. (x, y, z are the finite ray times d.)
    const std::uint8_t finite = std::abs(d[i]) <= kMax ? 1 : 0;
    xyz_ok[i] = ((flags & tof::kPixelValid) != 0 ? 1 : 0) & finite;
  }
}

// Running per-pixel sums over frames, frame by frame (cache-friendly, unlike averaging a
// vector of frames pixel by pixel), with the definitions of tof::AverageFrames: amplitude and
// offset over their non-NaN samples; distance over the valid samples with a finite value;
// the count of those; sample standard deviations (n − 1); valid when any sample was,
// saturated when any sample was; without a valid sample, the flags every sample agreed on.
// The frames' x, y, z are the pixel's ray times the distance, so their means and standard
// deviations are the ray times those of the distance (the frames need no x, y, z at all:
// tof::DemodulateOutput::kNoCartesian).
class FrameAverager {
 public:
  /// Starts over (keeping the memory).
  void Reset() {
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
  std::size_t size() const { return n_; }

  explicit FrameAverager(std::size_t n)
      : n_(n),
        sums_(kQuantities, QuantitySums(n)),
        amp_n_(n, 0),
        off_n_(n, 0),
        xyz_n_(n, 0),
        saturated_(n, 0),
        all_flags_(n, 0xFF),
        offset_nan_(n, 0),
        amp_ok_(n),
        off_ok_(n),
        xyz_ok_(n) {}

  void Add(const tof::Frame& f) {
    t_sum_ += f.timestamp_s;
    ++frames_;
    Classify(f, n_, amp_ok_.data(), off_ok_.data(), xyz_ok_.data(), saturated_.data(),
             all_flags_.data(), offset_nan_.data());
    const float* src[kQuantities] = {f.amplitude.data(), f.offset.data(), f.distance.data()};
    const std::uint8_t* ok[kQuantities] = {amp_ok_.data(), off_ok_.data(), xyz_ok_.data()};
    for (int k = 0; k < kQuantities; ++k) {
      QuantitySums& q = sums_[static_cast<std::size_t>(k)];
      AddSamples(src[k], ok[k], count(k).data(), n_, q.shift.data(), q.s1.data(), q.s2.data());
    }
    Count(amp_ok_.data(), n_, amp_n_.data());
    Count(off_ok_.data(), n_, off_n_.data());
    Count(xyz_ok_.data(), n_, xyz_n_.data());
  }

  tof::Frame Result(const tof::CameraModel& camera) const {
    const int width = camera.width(), height = camera.height();
    tof::Frame out;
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
        out.flags[i] = static_cast<std::uint8_t>(tof::kPixelValid | saturated_[i]);
        const double d = MeanD(kDistance, i), sd = Std(kDistance, i);
        const common::Vector3 ray = camera.ray(static_cast<int>(i));
        out.distance[i] = static_cast<float>(d);
        out.x[i] = static_cast<float>(ray.x() * d);
        out.y[i] = static_cast<float>(ray.y() * d);
        out.z[i] = static_cast<float>(ray.z() * d);
        out.distance_std[i] = static_cast<float>(sd);
        out.x_std[i] = static_cast<float>(std::abs(ray.x()) * sd);
        out.y_std[i] = static_cast<float>(std::abs(ray.y()) * sd);
        out.z_std[i] = static_cast<float>(std::abs(ray.z()) * sd);
      } else {
        out.flags[i] =
            static_cast<std::uint8_t>((all_flags_[i] & ~tof::kPixelValid) | saturated_[i]);
      }
    }
    return out;
  }

 private:
  enum { kAmplitude = 0, kOffset, kDistance, kQuantities };
  // The sample counts of quantity k (float: exact to 2^24 frames).
  const std::vector<float>& count(int k) const {
    return k == kAmplitude ? amp_n_ : k == kOffset ? off_n_ : xyz_n_;
  }
  double MeanD(int k, std::size_t i) const {
    const QuantitySums& q = sums_[static_cast<std::size_t>(k)];
    const double n = count(k)[i];
    return n > 0 ? q.shift[i] + static_cast<double>(q.s1[i]) / n
                 : std::numeric_limits<double>::quiet_NaN();
  }
  float Mean(int k, std::size_t i) const { return static_cast<float>(MeanD(k, i)); }
  float Std(int k, std::size_t i) const {
    const QuantitySums& q = sums_[static_cast<std::size_t>(k)];
    const double n = count(k)[i];
    if (n < 2) return std::numeric_limits<float>::quiet_NaN();
    const double s1 = q.s1[i], s2 = q.s2[i];
    const double var = std::max(0.0, (s2 - s1 * s1 / n) / (n - 1));
    return static_cast<float>(std::sqrt(var));
  }

  std::size_t n_;
  std::vector<QuantitySums> sums_;
  std::vector<float> amp_n_, off_n_, xyz_n_;  // samples taken, per pixel
  std::vector<std::uint8_t> saturated_, all_flags_, offset_nan_;
  std::vector<std::uint8_t> amp_ok_, off_ok_, xyz_ok_;  // scratch, per frame
  double t_sum_ = 0;
  int frames_ = 0;
};

bool SamePose(const arm::JointAngles& a, const arm::JointAngles& b) {
  return a.base == b.base && a.shoulder == b.shoulder && a.elbow == b.elbow && a.wrist == b.wrist;
}

}  // namespace

SimCamera::SimCamera(World& world, const SimServoController& servos, SimClock& clock,
                     const SceneCamera& camera, std::uint64_t seed)
    : world_(world),
      servos_(servos),
      clock_(clock),
      X_WC_(camera.X_WC()),
      sensor_(tof::CameraModel(camera.model), camera.sensor, seed) {
  world_.SetViewpoint(X_WC_, sensor_.camera());
}

double SimCamera::frame_period_s() const {
  return std::max(kMinFramePeriodS, 4 * sensor_.config().integration_time() + kReadoutS);
}

void SimCamera::Update() {
  const arm::JointAngles q = servos_.JointAnglesNow();
  const double gripper = servos_.GripperAngleNow();
  if (rendered_pose_ && SamePose(rendered_pose_->first, q) && rendered_pose_->second == gripper) {
    return;
  }
  world_.SetJoints(q, gripper);
  sensor_.Render(world_, X_WC_);
  rendered_pose_ = std::make_pair(q, gripper);
  ++render_count_;
}

tof::RawCaptures SimCamera::CaptureRaw() {
  Update();
  tof::RawCaptures raw;
  sensor_.Capture(raw);
  clock_.Advance(frame_period_s());
  return raw;
}

void SimCamera::CaptureInto(tof::Frame& frame, tof::DemodulateOutput what) {
  const double t = clock_.now();
  Update();
  sensor_.Capture(raw_);
  tof::Demodulate(raw_, sensor_.camera(), frame, what);
  frame.timestamp_s = t;
  clock_.Advance(frame_period_s());
}

tof::Frame SimCamera::Capture() {
  tof::Frame frame;
  CaptureInto(frame);
  return frame;
}

class SimCamera::Averager : public FrameAverager {
 public:
  using FrameAverager::FrameAverager;
};

void SimCamera::AveragerDeleter::operator()(Averager* a) const { delete a; }

tof::Frame SimCamera::CaptureAveraged(int n) {
  if (n < 1) throw std::invalid_argument("CaptureAveraged: the frame count must be >= 1");
  const auto pixels = static_cast<std::size_t>(model().pixel_count());
  if (!averager_ || averager_->size() != pixels) {
    averager_.reset(new Averager(pixels));
  } else {
    averager_->Reset();
  }
  for (int k = 0; k < n; ++k) {
    CaptureInto(scratch_, tof::DemodulateOutput::kNoCartesian);
    averager_->Add(scratch_);
  }
  return averager_->Result(sensor_.camera());
}

}  // namespace tofarm::sim
