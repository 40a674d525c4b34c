// CapturePrecise against a camera whose averages have the synthetic noise of n frames (σ/√n,
// with the averaging statistics): it must predict the frames from the probe's least precise
// target, reach the 1σ asked for, capture nothing more when the probe is enough, say when the
// cap stops it and when nothing is named.
#include "tofarm/targets/precise_capture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {
namespace {

using common::Vector3;

const tof::CameraModel& Model() { return testing::Sr4000Model(); }

// The four AL5D discs at their chain separations, 0.9 m away, the last one weaker in
// signal (the least precise); `discs` false: an empty scene.
class NoisyCamera final : public tof::Camera {
 public:
  explicit NoisyCamera(bool discs = true) {
    const double gaps[] = {0, 0.1465, 0.1865, 0.060};
    double x = -0.19;
    for (int k = 0; discs && k < 4; ++k) {
      x += gaps[k];
      testing::SyntheticDisc d;
      d.center_C = Vector3(x, 0.02 * k, 0.9);
      d.normal_C = testing::TiltedNormal(0.3, 0.5);
      d.amplitude_at_1m = k == 3 ? 1200 : 2000;
      scene_.discs.push_back(d);
    }
    scene_.range_sigma = 0.004;  // 4 mm a frame at the reference amplitude
    clean_ = testing::RenderSyntheticFrame(Model(), scene_);
  }
  const tof::CameraModel& model() const override { return Model(); }
  tof::Frame Capture() override { return CaptureAveraged(1); }
  tof::Frame CaptureAveraged(int n) override {
    frames_ += n;
    ++averages_;
    return testing::NoisyFrame(clean_, Model(), scene_, rng_, n);
  }
  int frames() const { return frames_; }
  int averages() const { return averages_; }

 private:
  testing::SyntheticScene scene_;
  tof::Frame clean_;
  std::mt19937_64 rng_{7};
  int frames_ = 0, averages_ = 0;
};

TargetFinderConfig Config() {
  TargetFinderConfig c;
  c.disc_diameter = 0.028;
  return c;
}

TEST(PreciseCaptureTest, AveragesWhatTheLeastPreciseTargetNeeds) {
  NoisyCamera camera;
  TargetFinder finder(camera.model(), Config());
  PreciseCaptureConfig config;
  config.probe_frames = 10;
  // Half the probe's worst 1σ: four times the frames.
  const PreciseCaptureResult probe_only = [&] {
    PreciseCaptureConfig c = config;
    c.target_sigma_mm = 50;
    NoisyCamera other;
    TargetFinder f(other.model(), Config());
    return CapturePrecise(other, f, c);
  }();
  ASSERT_TRUE(std::isfinite(probe_only.probe_sigma_mm));
  config.target_sigma_mm = 0.5 * probe_only.probe_sigma_mm;
  const PreciseCaptureResult r = CapturePrecise(camera, finder, config);
  EXPECT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_NEAR(r.frames, 40, 4);
  EXPECT_EQ(r.frames_captured, 10 + r.frames);
  EXPECT_EQ(camera.frames(), r.frames_captured);
  EXPECT_NEAR(r.sigma_mm, config.target_sigma_mm, 0.1 * config.target_sigma_mm);
  // The finder's last Find is of the returned frame.
  EXPECT_TRUE(finder.Find(r.frame).identification.identified());
  EXPECT_NEAR(1e3 * WorstSigmaAlongRay(finder.Find(r.frame)), r.sigma_mm, 1e-9);
}

TEST(PreciseCaptureTest, AProbePreciseEnoughIsTheCapture) {
  NoisyCamera camera;
  TargetFinder finder(camera.model(), Config());
  PreciseCaptureConfig config;
  config.target_sigma_mm = 50;
  const PreciseCaptureResult r = CapturePrecise(camera, finder, config);
  EXPECT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_EQ(r.frames, config.probe_frames);
  EXPECT_EQ(r.frames_captured, config.probe_frames);
  EXPECT_EQ(camera.averages(), 1);
  EXPECT_EQ(r.sigma_mm, r.probe_sigma_mm);
}

TEST(PreciseCaptureTest, TheCapIsSaidAndKept) {
  NoisyCamera camera;
  TargetFinder finder(camera.model(), Config());
  PreciseCaptureConfig config;
  config.probe_frames = 5;
  config.max_frames = 30;
  config.target_sigma_mm = 0.001;
  const PreciseCaptureResult r = CapturePrecise(camera, finder, config);
  EXPECT_EQ(r.frames, 30);
  EXPECT_EQ(r.frames_captured, 35);
  EXPECT_NE(r.problem.find("capped at 30"), std::string::npos) << r.problem;
  EXPECT_GT(r.sigma_mm, config.target_sigma_mm);
}

TEST(PreciseCaptureTest, NothingNamedIsSaid) {
  NoisyCamera camera(false);
  TargetFinder finder(camera.model(), Config());
  const PreciseCaptureResult r = CapturePrecise(camera, finder);
  EXPECT_NE(r.problem.find("no target named"), std::string::npos) << r.problem;
  EXPECT_EQ(r.frames_captured, PreciseCaptureConfig{}.probe_frames);
  EXPECT_TRUE(std::isnan(r.sigma_mm));
}

TEST(PreciseCaptureTest, BadSettingsAreRefusedByName) {
  PreciseCaptureConfig c;
  c.target_sigma_mm = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = {};
  c.probe_frames = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = {};
  c.max_frames = c.probe_frames - 1;
  try {
    c.Validate();
    FAIL() << "accepted max_frames below probe_frames";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_frames"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tofarm::targets
