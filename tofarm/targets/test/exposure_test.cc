// ChooseIntegrationTime against a camera whose pixels follow the AMCW model exactly: every tap
// grows with the integration time, the highest tap is offset + amplitude, and a pixel whose
// highest tap reaches the saturation level has no range (NaN, flagged). From any start time it
// must land on the longest 0.1 ms step whose brightest disc pixel stays under the headroom,
// in a few frames, and leave a camera without the setting alone.
#include "tofarm/targets/exposure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {
namespace {

using common::Vector3;

const tof::CameraModel& Model() { return testing::Sr4000Model(); }

// Four discs at the AL5D's separations; `clean_` holds the frame at 1 ms.
class ExposureCamera final : public tof::Camera {
 public:
  ExposureCamera(double start_ms, bool settable) : t_ms_(start_ms), settable_(settable) {
    testing::SyntheticScene scene;
    const double gaps[] = {0, 0.1465, 0.1865, 0.060};
    double x = -0.19;
    for (int k = 0; k < 4; ++k) {
      x += gaps[k];
      testing::SyntheticDisc d;
      d.center_C = Vector3(x, 0.01 * k, 0.85);
      d.normal_C = testing::TiltedNormal(0.2 * k, 0.5);
      d.amplitude_at_1m = 9000;  // counts at 1 ms
      scene.discs.push_back(d);
    }
    scene.background_amplitude_at_1m = 300;
    clean_ = testing::RenderSyntheticFrame(Model(), scene);
  }
  const tof::CameraModel& model() const override { return Model(); }
  tof::Frame Capture() override {
    ++captures_;
    tof::Frame f = clean_;
    for (int i = 0; i < f.pixel_count(); ++i) {
      f.amplitude[i] *= static_cast<float>(t_ms_);
      f.offset[i] = static_cast<float>(kBlack + 0.8 * f.amplitude[i]);  // ambient + the active light's DC
      if (f.offset[i] + f.amplitude[i] >= Model().config().saturation_level_counts) {
        testing::Saturate(f, i % f.width, i / f.width, f.amplitude[i]);
      }
    }
    return f;
  }
  std::optional<double> integration_time_ms() const override {
    return settable_ ? std::optional<double>(t_ms_) : std::nullopt;
  }
  double SetIntegrationTime(double ms) override {
    if (!settable_) return tof::Camera::SetIntegrationTime(ms);
    t_ms_ = tof::Sr4000IntegrationTimeMs(tof::Sr4000IntegrationTimeByte(ms));
    return t_ms_;
  }
  // The brightest disc pixel's highest tap at `t_ms`, over the saturation level.
  double PeakFraction(double t_ms) const {
    double peak = 0;
    for (int i = 0; i < clean_.pixel_count(); ++i) peak = std::max<double>(peak, clean_.amplitude[i]);
    return (kBlack + 1.8 * peak * t_ms) / Model().config().saturation_level_counts;
  }
  int captures() const { return captures_; }

 private:
  static constexpr double kBlack = 100;
  tof::Frame clean_;
  double t_ms_;
  bool settable_;
  int captures_ = 0;
};

TargetFinderConfig FinderConfig() {
  TargetFinderConfig c;
  c.disc_diameter = 0.028;
  return c;
}

TEST(ExposureTest, FromAnyStartTheLongestStepUnderTheHeadroom) {
  const ExposureConfig config;
  double chosen = std::numeric_limits<double>::quiet_NaN();
  for (double start : {0.3, 0.5, 1.0, 2.0, 4.0, 8.0, 20.0}) {
    ExposureCamera camera(start, true);
    TargetFinder finder(Model(), FinderConfig());
    const ExposureResult r = ChooseIntegrationTime(camera, finder, config);
    EXPECT_TRUE(r.adjusted);
    EXPECT_TRUE(r.problem.empty()) << r.problem;
    EXPECT_LE(r.frames, 4) << r.log;
    EXPECT_EQ(r.frames, camera.captures());
    EXPECT_DOUBLE_EQ(*camera.integration_time_ms(), r.integration_time_ms);
    // The longest step at which the brightest pixel stays under the headroom, from anywhere.
    EXPECT_LE(camera.PeakFraction(r.integration_time_ms), config.headroom) << r.log;
    EXPECT_GT(camera.PeakFraction(r.integration_time_ms + tof::kSr4000IntegrationTimeStepMs), config.headroom * 0.97)
        << r.log;
    if (std::isfinite(chosen)) {
      EXPECT_DOUBLE_EQ(r.integration_time_ms, chosen) << "from " << start << " ms";
    }
    chosen = r.integration_time_ms;
    // And nothing saturates there: every disc is found and named.
    const FoundTargets& found = finder.Find(camera.Capture());
    EXPECT_TRUE(found.identification.identified()) << found.identification.reason;
    for (const FoundTarget& t : found.targets) EXPECT_EQ(t.observation.nan_pixels, 0);
  }
  EXPECT_GT(chosen, 0.6);  // well above the shortest time: the discs are not bright enough to need it
}

TEST(ExposureTest, ACameraWithoutTheSettingIsLeftAlone) {
  ExposureCamera camera(8.0, false);
  TargetFinder finder(Model(), FinderConfig());
  const ExposureResult r = ChooseIntegrationTime(camera, finder);
  EXPECT_FALSE(r.adjusted);
  EXPECT_EQ(r.frames, 0);
  EXPECT_EQ(camera.captures(), 0);
  EXPECT_TRUE(std::isnan(r.integration_time_ms));
  EXPECT_THROW(camera.SetIntegrationTime(1.0), std::logic_error);
}

TEST(ExposureTest, RejectsBadConfig) {
  ExposureCamera camera(1.0, true);
  TargetFinder finder(Model(), FinderConfig());
  ExposureConfig c;
  c.headroom = 1.5;
  EXPECT_THROW(ChooseIntegrationTime(camera, finder, c), std::invalid_argument);
  c = ExposureConfig{};
  c.max_ms = 0.1;
  EXPECT_THROW(ChooseIntegrationTime(camera, finder, c), std::invalid_argument);
  c = ExposureConfig{};
  c.max_frames = 1;
  EXPECT_THROW(ChooseIntegrationTime(camera, finder, c), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::targets
