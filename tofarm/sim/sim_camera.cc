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

// Running per-pixel sums over frames, frame by frame (cache-friendly, unlike averaging a
// vector of frames pixel by pixel), with the definitions of tof::AverageFrames: amplitude and
// offset over their non-NaN samples; distance and x, y, z over the valid samples with finite
// values; the count of those; sample standard deviations (n − 1); valid when any sample was,
// saturated when any sample was; without a valid sample, the flags every sample agreed on.
// Sums are taken about each pixel's first sample so the variance does not cancel.
class FrameAverager {
 public:
  explicit FrameAverager(std::size_t n) : n_(n), q_(kQuantities * n), pix_(n) {}

  void Add(const tof::Frame& f) {
    t_sum_ += f.timestamp_s;
    ++frames_;
    const float* src[kQuantities] = {f.amplitude.data(), f.offset.data(), f.distance.data(),
                                     f.x.data(),         f.y.data(),      f.z.data()};
    for (std::size_t i = 0; i < n_; ++i) {
      Pixel& p = pix_[i];
      const std::uint8_t flags = f.flags[i];
      p.saturated |= flags & tof::kPixelSaturated;
      p.all_flags &= flags;
      AddSample(kAmplitude, i, src[kAmplitude][i]);
      if (std::isnan(src[kOffset][i])) {
        p.any_offset_nan = true;
      } else {
        AddSample(kOffset, i, src[kOffset][i]);
      }
      if ((flags & tof::kPixelValid) && std::isfinite(src[kDistance][i]) &&
          std::isfinite(src[kX][i]) && std::isfinite(src[kY][i]) && std::isfinite(src[kZ][i])) {
        for (int k = kDistance; k <= kZ; ++k) AddSample(k, i, src[k][i]);
      }
    }
  }

  tof::Frame Result(int width, int height) const {
    tof::Frame out;
    out.Resize(width, height);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    out.count.assign(n_, 0);
    for (auto* v : {&out.distance_std, &out.x_std, &out.y_std, &out.z_std, &out.amplitude_std}) {
      v->assign(n_, nan);
    }
    out.timestamp_s = frames_ > 0 ? t_sum_ / frames_ : 0;
    for (std::size_t i = 0; i < n_; ++i) {
      const Pixel& p = pix_[i];
      out.amplitude[i] = Mean(kAmplitude, i);
      out.amplitude_std[i] = Std(kAmplitude, i);
      const Sums& off = q_[kOffset * n_ + i];
      out.offset[i] = p.any_offset_nan && off.n == 0 ? nan : Mean(kOffset, i);
      const int valid = q_[kDistance * n_ + i].n;
      out.count[i] = static_cast<std::uint16_t>(std::min(valid, 65535));
      if (valid > 0) {
        out.flags[i] = static_cast<std::uint8_t>(tof::kPixelValid | p.saturated);
        out.distance[i] = Mean(kDistance, i);
        out.x[i] = Mean(kX, i);
        out.y[i] = Mean(kY, i);
        out.z[i] = Mean(kZ, i);
        out.distance_std[i] = Std(kDistance, i);
        out.x_std[i] = Std(kX, i);
        out.y_std[i] = Std(kY, i);
        out.z_std[i] = Std(kZ, i);
      } else {
        out.flags[i] = static_cast<std::uint8_t>((p.all_flags & ~tof::kPixelValid) | p.saturated);
      }
    }
    return out;
  }

 private:
  enum { kAmplitude = 0, kOffset, kDistance, kX, kY, kZ, kQuantities };
  struct Sums {
    double shift = 0, s1 = 0, s2 = 0;
    int n = 0;
  };
  struct Pixel {
    std::uint8_t saturated = 0;
    std::uint8_t all_flags = 0xFF;
    bool any_offset_nan = false;
  };
  void AddSample(int k, std::size_t i, float value) {
    if (std::isnan(value)) return;
    Sums& s = q_[static_cast<std::size_t>(k) * n_ + i];
    if (s.n == 0) s.shift = value;
    const double d = static_cast<double>(value) - s.shift;
    s.s1 += d;
    s.s2 += d * d;
    ++s.n;
  }
  float Mean(int k, std::size_t i) const {
    const Sums& s = q_[static_cast<std::size_t>(k) * n_ + i];
    return s.n > 0 ? static_cast<float>(s.shift + s.s1 / s.n)
                   : std::numeric_limits<float>::quiet_NaN();
  }
  float Std(int k, std::size_t i) const {
    const Sums& s = q_[static_cast<std::size_t>(k) * n_ + i];
    if (s.n < 2) return std::numeric_limits<float>::quiet_NaN();
    const double var = std::max(0.0, (s.s2 - s.s1 * s.s1 / s.n) / (s.n - 1));
    return static_cast<float>(std::sqrt(var));
  }

  std::size_t n_;
  std::vector<Sums> q_;
  std::vector<Pixel> pix_;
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

void SimCamera::CaptureInto(tof::Frame& frame) {
  const double t = clock_.now();
  Update();
  sensor_.Capture(raw_);
  tof::Demodulate(raw_, sensor_.camera(), frame);
  frame.timestamp_s = t;
  clock_.Advance(frame_period_s());
}

tof::Frame SimCamera::Capture() {
  tof::Frame frame;
  CaptureInto(frame);
  return frame;
}

tof::Frame SimCamera::CaptureAveraged(int n) {
  if (n < 1) throw std::invalid_argument("CaptureAveraged: the frame count must be >= 1");
  FrameAverager averager(static_cast<std::size_t>(model().pixel_count()));
  for (int k = 0; k < n; ++k) {
    CaptureInto(scratch_);
    averager.Add(scratch_);
  }
  return averager.Result(model().width(), model().height());
}

}  // namespace tofarm::sim
