#pragma once
// A camera and a servo controller for the session tests: the camera returns seeded random
// averaged frames (NaNs, flags, counts and σ included), the controller logs what it is sent.

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tofarm/control/servo_controller.h"
#include "tofarm/tof/camera.h"

namespace tofarm::session::test {

inline tof::CameraConfig SmallCamera() {
  tof::CameraConfig c = tof::Sr4000Config();
  c.intrinsics.width = 8;
  c.intrinsics.height = 6;
  c.intrinsics.cx = 3.5;
  c.intrinsics.cy = 2.5;
  c.intrinsics.k1 = 0.012345678901234567;
  return c;
}

class FakeCamera final : public tof::Camera {
 public:
  explicit FakeCamera(std::uint32_t seed, tof::CameraConfig config = SmallCamera()) : model_(config), rng_(seed) {}
  const tof::CameraModel& model() const override { return model_; }
  tof::Frame Capture() override { return Make(false); }
  tof::Frame CaptureAveraged(int n) override {
    ++averaged_calls;
    last_n = n;
    return Make(true);
  }
  int averaged_calls = 0;
  int last_n = 0;

 private:
  tof::Frame Make(bool averaged) {
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    tof::Frame f;
    f.Resize(model_.width(), model_.height());
    for (int i = 0; i < f.pixel_count(); ++i) {
      const bool valid = (rng_() % 5) != 0;
      f.flags[i] = valid ? tof::kPixelValid : tof::kPixelLowAmplitude;
      f.amplitude[i] = std::abs(u(rng_)) * 1000;
      f.offset[i] = u(rng_);
      if (valid) {
        f.x[i] = u(rng_);
        f.y[i] = u(rng_);
        f.z[i] = std::abs(u(rng_));
        f.distance[i] = std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]);
      }
    }
    if (averaged) {
      const std::size_t n = static_cast<std::size_t>(f.pixel_count());
      f.count.assign(n, 0);
      f.x_std.assign(n, std::numeric_limits<float>::quiet_NaN());
      f.y_std = f.z_std = f.distance_std = f.amplitude_std = f.x_std;
      for (std::size_t i = 0; i < n; ++i) {
        f.count[i] = static_cast<std::uint16_t>(rng_() % 51);
        if (f.count[i] > 1) {
          f.x_std[i] = std::abs(u(rng_)) * 1e-3f;
          f.z_std[i] = std::abs(u(rng_)) * 1e-3f;
        }
      }
    }
    f.timestamp_s = 0.1 * ++frames_ + 1.0 / 3.0;
    return f;
  }
  tof::CameraModel model_;
  std::mt19937 rng_;
  int frames_ = 0;
};

class FakeController final : public control::ServoController {
 public:
  void Move(const std::vector<control::ChannelPulse>& pulses, double move_time_s) override {
    moves.push_back(pulses);
    move_times.push_back(move_time_s);
    now_ += move_time_s;
  }
  void Stop(const std::vector<int>& channels) override { stops.push_back(channels); }
  bool WaitUntilDone(double) override { return true; }
  void Sleep(double d) override { now_ += d; }
  double Now() const override { return now_; }
  std::vector<std::vector<control::ChannelPulse>> moves;
  std::vector<double> move_times;
  std::vector<std::vector<int>> stops;

 private:
  double now_ = 0.25;
};

/// A fresh folder under the test's temporary directory (removed first if present).
inline std::filesystem::path TempFolder(const std::string& name) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("tofarm_session_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p;
}

/// True when both frames hold the same images with the same bits.
inline bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}
inline bool SameFrame(const tof::Frame& a, const tof::Frame& b) {
  return a.width == b.width && a.height == b.height && SameBits(a.x, b.x) && SameBits(a.y, b.y) &&
         SameBits(a.z, b.z) && SameBits(a.distance, b.distance) && SameBits(a.amplitude, b.amplitude) &&
         SameBits(a.offset, b.offset) && SameBits(a.confidence, b.confidence) && SameBits(a.x_std, b.x_std) &&
         SameBits(a.y_std, b.y_std) && SameBits(a.z_std, b.z_std) && SameBits(a.distance_std, b.distance_std) &&
         SameBits(a.amplitude_std, b.amplitude_std) && a.flags == b.flags && a.count == b.count &&
         a.timestamp_s == b.timestamp_s;
}

}  // namespace tofarm::session::test
