// ChooseIntegrationTime against a camera whose pixels follow the AMCW model exactly: every tap
// grows with the integration time, the highest tap is offset + amplitude, and a pixel whose
// highest tap reaches the saturation level has no range (NaN, flagged). From any start time it
// must land on the longest 0.1 ms step whose brightest disc pixel stays under the headroom,
// in a few frames, and leave a camera without the setting alone.
#include "tofarm/targets/exposure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {
namespace {

using common::Vector3;

const tof::CameraModel& Model() { return testing::Sr4000Model(); }

// Four discs at the AL5D's separations; `clean_` holds the frame at 1 ms. With `backdrop`
// the discs sit in the lower half of the image on a bright diffuse backdrop (1500 counts at
// 1 ms, a near table or the arm) and a dimmer diffuse blob (3000 counts, 6 × 6 px) lies in the
// dark upper half: once the discs saturate, their unsaturated rim is no longer 4 × the
// backdrop, the threshold falls back to Otsu's between the two halves, the discs go into the
// lower half's one component (past the area limit) and the blob is the only component left.
class ExposureCamera final : public tof::Camera {
 public:
  ExposureCamera(double start_ms, bool settable, bool backdrop = false) : t_ms_(start_ms), settable_(settable) {
    testing::SyntheticScene scene;
    const double gaps[] = {0, 0.1465, 0.1865, 0.060};
    double x = -0.19;
    for (int k = 0; k < 4; ++k) {
      x += gaps[k];
      testing::SyntheticDisc d;
      d.center_C = Vector3(x, (backdrop ? 0.04 : 0.0) + 0.01 * k, 0.85);
      d.normal_C = testing::TiltedNormal(0.2 * k, 0.5);
      d.amplitude_at_1m = 9000;  // counts at 1 ms
      scene.discs.push_back(d);
    }
    scene.background_amplitude_at_1m = 300;
    clean_ = testing::RenderSyntheticFrame(Model(), scene);
    if (backdrop) {
      const int w = clean_.width, h = clean_.height;
      for (int v = h / 2; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          float& a = clean_.amplitude[static_cast<std::size_t>(v * w + u)];
          a = std::max(a, 1500.0f);
        }
      }
      for (int v = 20; v < 26; ++v) {
        for (int u = 20; u < 26; ++u) clean_.amplitude[static_cast<std::size_t>(v * w + u)] = 3000.0f;
      }
    }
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

// Issue #18 (calibration_bench --table-albedo 0.08, "left 25deg, tilted -10deg"): a frame at a
// long integration time whose discs saturate and merge into a bright backdrop, with only a
// diffuse blob left as a component, must not be read as "no disc saturated, the blob is dim:
// longer" (8 ms kept for every pose, no target found at any). Not named while pixels saturate,
// the time goes to the shortest and up from there, as from a short start.
TEST(ExposureTest, SaturatedDiscsLostInABrightBackdropGiveAShorterTime) {
  ExposureCamera reference(0.5, true, /*backdrop=*/true);
  TargetFinder reference_finder(Model(), FinderConfig());
  const ExposureResult expected = ChooseIntegrationTime(reference, reference_finder);
  ASSERT_TRUE(expected.problem.empty()) << expected.log;
  ASSERT_TRUE(reference_finder.Find(reference.Capture()).identification.identified()) << expected.log;
  ASSERT_LT(expected.integration_time_ms, 4.0) << expected.log;
  for (double start : {8.0, 6.0}) {
    ExposureCamera camera(start, true, /*backdrop=*/true);
    TargetFinder finder(Model(), FinderConfig());
    // The failure's premise: at the start time the discs are not found, the blob is.
    const FoundTargets& at_start = finder.Find(camera.Capture());
    ASSERT_FALSE(at_start.identification.identified());
    ASSERT_GE(at_start.targets.size(), 1u);
    const ExposureResult r = ChooseIntegrationTime(camera, finder);
    EXPECT_TRUE(r.problem.empty()) << r.problem;
    EXPECT_DOUBLE_EQ(r.integration_time_ms, expected.integration_time_ms) << "from " << start << " ms: " << r.log;
    EXPECT_LE(r.frames, 4) << r.log;
    const FoundTargets& found = finder.Find(camera.Capture());
    EXPECT_TRUE(found.identification.identified()) << found.identification.reason << "; " << r.log;
  }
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
