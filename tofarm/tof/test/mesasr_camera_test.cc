// The live SR4000 driver through the real dlopen path, against the fake libmesasr built in
// this test tree (fake_mesasr.cc): frames in frame C with the SR4000's encodings, settings
// applied and read back, and one clear error for each way opening or capturing can fail.
#include "tofarm/tof/mesasr_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#ifndef FAKE_MESASR_PATH
#error "FAKE_MESASR_PATH must name the fake libmesasr"
#endif

namespace tofarm::tof {
namespace {

MesaSrOptions FakeOptions() {
  MesaSrOptions o;
  o.library = FAKE_MESASR_PATH;
  return o;
}

// Runs `f`, expecting a std::runtime_error whose message contains `part`.
template <typename F>
void ExpectError(F f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "expected an error containing '" << part << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

class MesaSrCameraTest : public ::testing::Test {
 protected:
  void SetUp() override { ::unsetenv("FAKE_MESASR"); }
  void TearDown() override { ::unsetenv("FAKE_MESASR"); }
};

TEST_F(MesaSrCameraTest, FramesAreInFrameCWithTheDistanceEncodingAndConfidence) {
  MesaSrCamera camera(FakeOptions());
  EXPECT_NE(camera.description().find("libmesasr 1.0.14.748"), std::string::npos) << camera.description();
  EXPECT_NE(camera.description().find("serial 0x4000002f"), std::string::npos) << camera.description();
  EXPECT_EQ(camera.model().width(), 176);
  const Frame f = camera.Capture();
  ASSERT_EQ(f.width, 176);
  ASSERT_EQ(f.height, 144);
  ASSERT_EQ(f.confidence.size(), f.amplitude.size());
  int valid = 0;
  double worst_z = 0, worst_range = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (!f.valid(i)) continue;
    ++valid;
    worst_z = std::max(worst_z, std::abs(f.z[i] - 1.2));
    // The encoded distance and the transform's point agree (one 14-bit step is 0.3 mm).
    const double r = std::sqrt(f.x[i] * f.x[i] + f.y[i] * f.y[i] + f.z[i] * f.z[i]);
    worst_range = std::max(worst_range, std::abs(f.distance[i] - r));
  }
  EXPECT_EQ(valid, f.pixel_count());
  EXPECT_LT(worst_z, 0.5e-3);
  EXPECT_LT(worst_range, 1e-5);
  // Axes: a pixel right of and below the centre has x > 0 and y > 0 in C.
  const int right_below = 120 * 176 + 150;
  EXPECT_GT(f.x[right_below], 0.1);
  EXPECT_GT(f.y[right_below], 0.1);
  // The bright disc sits at x = 0.10 m (right), y = -0.05 m (up).
  double sx = 0, sy = 0;
  int bright = 0;
  for (int i = 0; i < f.pixel_count(); ++i) {
    if (f.amplitude[i] < 10000) continue;
    sx += f.x[i];
    sy += f.y[i];
    ++bright;
  }
  ASSERT_GT(bright, 20);
  EXPECT_NEAR(sx / bright, 0.10, 3e-3);
  EXPECT_NEAR(sy / bright, -0.05, 3e-3);
  EXPECT_EQ(f.confidence[right_below], 65535.0f);
  EXPECT_EQ(f.confidence[5], 4096.0f);  // the dark band
}

TEST_F(MesaSrCameraTest, SettingsReachTheCameraInItsUnits) {
  MesaSrOptions o = FakeOptions();
  o.modulation_frequency_hz = 15e6;
  o.amplitude_threshold_counts = 300;
  o.min_confidence = 5000;
  o.integration_time_ms = 15.3;
  EXPECT_EQ(o.IntegrationTimeByte(), 150);
  MesaSrCamera camera(o);
  EXPECT_DOUBLE_EQ(camera.model().config().modulation_frequency_hz, 15e6);
  const Frame f = camera.Capture();
  // At 15 MHz the full scale is 10 m: the distance still decodes to the wall.
  const int centre = 72 * 176 + 88;
  EXPECT_NEAR(f.z[centre], 1.2, 1e-3);
  EXPECT_NEAR(f.distance[centre], std::sqrt(f.x[centre] * f.x[centre] + f.y[centre] * f.y[centre] + 1.44), 1e-3);
  // The dark band is under the amplitude threshold: distance 0 from the camera, invalid here.
  EXPECT_FALSE(f.valid(5));
  EXPECT_EQ(f.flags[5], kPixelLowAmplitude);
  EXPECT_FLOAT_EQ(f.amplitude[5], 231.0f);  // 50 counts at 3.3 ms, at 15.3 ms

  MesaSrOptions bad = FakeOptions();
  bad.modulation_frequency_hz = 20e6;
  EXPECT_THROW(MesaSrCamera{bad}, std::invalid_argument);
  bad = FakeOptions();
  bad.integration_time_ms = 30;
  EXPECT_THROW(MesaSrCamera{bad}, std::invalid_argument);
  bad = FakeOptions();
  bad.link = MesaSrOptions::Link::kEthernet;
  EXPECT_THROW(MesaSrCamera{bad}, std::invalid_argument);
}

TEST_F(MesaSrCameraTest, TheIntegrationTimeCanBeChangedBetweenFrames) {
  MesaSrCamera camera(FakeOptions());
  ASSERT_TRUE(camera.integration_time_ms().has_value());
  EXPECT_NEAR(*camera.integration_time_ms(), 3.3, 1e-12);
  const int disc = 62 * 176 + 106;  // the bright disc's centre (x 0.10 m, y -0.05 m at 1.2 m)
  EXPECT_FLOAT_EQ(camera.Capture().amplitude[disc], 20000.0f);
  // Rounded to the SR4000's 0.1 ms steps, read back, and the frames follow it.
  EXPECT_NEAR(camera.SetIntegrationTime(1.04), 1.0, 1e-12);
  EXPECT_NEAR(*camera.integration_time_ms(), 1.0, 1e-12);
  EXPECT_NEAR(camera.Capture().amplitude[disc], 20000.0 / 3.3, 1.0);
  EXPECT_NEAR(camera.SetIntegrationTime(0.3), 0.3, 1e-12);
  EXPECT_NEAR(camera.Capture().amplitude[disc], 20000.0 * 0.3 / 3.3, 1.0);
  // At 8 ms the disc clips at the 16-bit limit.
  camera.SetIntegrationTime(8.0);
  EXPECT_FLOAT_EQ(camera.Capture().amplitude[disc], 48484.0f);
  camera.SetIntegrationTime(25.8);
  EXPECT_FLOAT_EQ(camera.Capture().amplitude[disc], 65535.0f);
  EXPECT_THROW(camera.SetIntegrationTime(0.25), std::invalid_argument);
  EXPECT_THROW(camera.SetIntegrationTime(26.0), std::invalid_argument);
  EXPECT_NEAR(*camera.integration_time_ms(), 25.8, 1e-12);  // unchanged by a refused value
}

TEST_F(MesaSrCameraTest, EveryFailureIsOneClearError) {
  MesaSrOptions o = FakeOptions();
  o.library = std::string(FAKE_MESASR_PATH) + ".missing";
  ExpectError([&] { MesaSrCamera c(o); }, "cannot load Mesa's libmesasr");
  ExpectError([&] { MesaSrCamera c(o); }, o.library);
  o.library = FAKE_MESASR_WITHOUT_ACQUIRE_PATH;
  ExpectError([&] { MesaSrCamera c(o); }, "has no symbol SR_Acquire");
  ::setenv("FAKE_MESASR", "no-camera", 1);
  ExpectError([&] { MesaSrCamera c(FakeOptions()); }, "no camera found on USB");
  o = FakeOptions();
  o.link = MesaSrOptions::Link::kEthernet;
  o.address = "192.168.1.42";
  ExpectError([&] { MesaSrCamera c(o); }, "no camera found at 192.168.1.42");
  ::setenv("FAKE_MESASR", "open-fails", 1);
  ExpectError([&] { MesaSrCamera c(FakeOptions()); }, "SR_OpenUSB returned -1");
  ::setenv("FAKE_MESASR", "acquire-timeout", 1);
  MesaSrOptions slow = FakeOptions();
  slow.timeout_ms = 20;
  MesaSrCamera camera(slow);
  ExpectError([&] { camera.Capture(); }, "no frame within the 20 ms timeout");
}

TEST_F(MesaSrCameraTest, TheDefaultSearchNamesWhatItLookedFor) {
  MesaSrOptions o;  // no path: libmesasr.so, then libmesasr.so.1.0.14
  try {
    MesaSrCamera c(o);
    GTEST_SKIP() << "a libmesasr is installed on this machine: " << c.description();
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    if (m.find("cannot load") == std::string::npos) GTEST_SKIP() << "a libmesasr is installed: " << m;
    EXPECT_NE(m.find("libmesasr.so.1.0.14"), std::string::npos) << m;
    EXPECT_NE(m.find("LD_LIBRARY_PATH"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace tofarm::tof
