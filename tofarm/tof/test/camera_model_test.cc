#include "tofarm/tof/camera_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "tofarm/common/units.h"

namespace tofarm::tof {
namespace {

using common::Vector2;
using common::Vector3;

TEST(CameraModelTest, Sr4000PresetMatchesDatasheetFieldOfView) {
  const CameraModel cam(Sr4000Config());
  EXPECT_EQ(cam.width(), 176);
  EXPECT_EQ(cam.height(), 144);
  // The image edge (u = -0.5) sits at half the horizontal field of view, 21.8°.
  const Vector3 edge = cam.Unproject(Vector2(-0.5, 71.5));
  EXPECT_NEAR(common::RadToDeg(std::atan2(-edge.x(), edge.z())), 21.8, 1e-9);
  const Vector3 top = cam.Unproject(Vector2(87.5, -0.5));
  EXPECT_NEAR(common::RadToDeg(std::atan2(-top.y(), top.z())), 17.3, 1e-9);
  EXPECT_NEAR(cam.config().UnambiguousRange(), 4.99654, 1e-5);
}

TEST(CameraModelTest, RaysAreUnitAndPointThroughTheirPixel) {
  const CameraModel cam(Sr4000Config());
  for (int i = 0; i < cam.pixel_count(); i += 97) {
    EXPECT_NEAR(cam.ray(i).norm(), 1.0, 1e-12);
    const auto px = cam.Project(cam.ray(i) * 2.0);
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), i % cam.width(), 1e-9);
    EXPECT_NEAR(px->y(), i / cam.width(), 1e-9);
  }
}

TEST(CameraModelTest, ProjectUnprojectRoundTripWithDistortion) {
  CameraConfig cfg = Sr4000Config();
  cfg.intrinsics.k1 = -0.25;
  cfg.intrinsics.k2 = 0.08;
  cfg.intrinsics.k3 = -0.01;
  cfg.intrinsics.p1 = 0.002;
  cfg.intrinsics.p2 = -0.0015;
  const CameraModel cam(cfg);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 175.5), v(-0.5, 143.5);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vector2 px(u(rng), v(rng));
    const Vector3 ray = cam.Unproject(px);
    const auto back = cam.Project(ray * 1.7);
    ASSERT_TRUE(back.has_value());
    worst = std::max(worst, (*back - px).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(CameraModelTest, RadialToCartesianKeepsTheRadialDistance) {
  const CameraModel cam(Sr4000Config());
  for (int i = 0; i < cam.pixel_count(); i += 31) {
    const Vector3 p = cam.PointFromRadial(i, 1.234);
    EXPECT_NEAR(p.norm(), 1.234, 1e-12);
  }
}

TEST(CameraModelTest, PointsBehindTheCameraDoNotProject) {
  const CameraModel cam(Sr4000Config());
  EXPECT_FALSE(cam.Project(Vector3(0, 0, -1)).has_value());
  EXPECT_FALSE(cam.Project(Vector3(0.1, 0, 0)).has_value());
}

TEST(CameraModelTest, YamlSetsKeysAndRejectsUnknownOrOutOfRange) {
  const auto dir = std::filesystem::temp_directory_path() / "tofarm_camera_model_test";
  std::filesystem::create_directories(dir);
  const auto good = dir / "cam.yaml";
  std::ofstream(good) << "preset: sr4000\nmodulation_frequency_hz: 15e6\nk1: -0.1\n";
  const CameraConfig c = LoadCameraConfig(good);
  EXPECT_DOUBLE_EQ(c.modulation_frequency_hz, 15e6);
  EXPECT_DOUBLE_EQ(c.intrinsics.k1, -0.1);
  EXPECT_NEAR(c.UnambiguousRange(), 9.993, 1e-3);

  const auto unknown = dir / "unknown.yaml";
  std::ofstream(unknown) << "modulation_frequency_mhz: 30\n";
  try {
    LoadCameraConfig(unknown);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("modulation_frequency_mhz"), std::string::npos);
  }
  const auto range = dir / "range.yaml";
  std::ofstream(range) << "fx_px: -3\n";
  try {
    LoadCameraConfig(range);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fx_px"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}


TEST(CameraModelTest, CameraConfigJsonReadsBackExactly) {
  CameraConfig c = Sr4000Config();
  c.intrinsics.width = 160;
  c.intrinsics.cx = 80.123456789012345;
  c.intrinsics.k1 = -0.1 / 3;
  c.intrinsics.p2 = 1e-7 / 7;
  c.modulation_frequency_hz = 15e6;
  c.min_amplitude_counts = 2.0 / 3;
  const common::YamlNode node = common::YamlNode::LoadString(CameraConfigJson(c).Dump(), "camera.json");
  const CameraConfig back = ReadCameraConfig(node);
  node.CheckAllKeysUsed();
  const CameraIntrinsics& a = c.intrinsics;
  const CameraIntrinsics& b = back.intrinsics;
  EXPECT_EQ(b.width, a.width);
  EXPECT_EQ(b.height, a.height);
  for (const auto& [x, y] : {std::pair{a.fx, b.fx}, {a.fy, b.fy}, {a.cx, b.cx}, {a.cy, b.cy}, {a.k1, b.k1},
                             {a.k2, b.k2}, {a.k3, b.k3}, {a.p1, b.p1}, {a.p2, b.p2}}) {
    EXPECT_EQ(x, y);
  }
  EXPECT_EQ(back.modulation_frequency_hz, c.modulation_frequency_hz);
  EXPECT_EQ(back.saturation_level_counts, c.saturation_level_counts);
  EXPECT_EQ(back.min_amplitude_counts, c.min_amplitude_counts);
}

}  // namespace
}  // namespace tofarm::tof
