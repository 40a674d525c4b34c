// Runs the built `tofarm ik` and `tofarm fk` and checks that they agree with each other.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tofarm/calib/calibration_file.h"

#include "apps/tofarm/test/run_tofarm.h"

namespace {

using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// JSON is valid YAML, so yaml-cpp reads the output.
YAML::Node ParseJson(const std::string& text) { return YAML::Load(text); }

TEST(KinematicsCommandTest, IkThenFkRoundTripsOverAGrid) {
  int reachable = 0;
  for (double x : {-150.0, 120.0, 280.0}) {
    for (double y : {-100.0, 60.0}) {
      for (double z : {-40.0, 150.0}) {
        const std::string target = Num(x) + " " + Num(y) + " " + Num(z);
        const CommandRun ik = Tofarm("ik --target-mm " + target + " --json");
        ASSERT_TRUE(ik.exit_code == 0 || ik.exit_code == 3) << ik.out;
        const YAML::Node j = ParseJson(ik.out);
        for (const char* key : {"reachable", "joints_deg", "pulse_us", "branch", "reason"}) {
          EXPECT_TRUE(j[key].IsDefined()) << key << " missing in " << ik.out;
        }
        EXPECT_EQ(j.size(), 5u) << ik.out;
        if (ik.exit_code == 3) {
          EXPECT_FALSE(j["reachable"].as<bool>());
          EXPECT_TRUE(j["joints_deg"].IsNull());
          EXPECT_TRUE(j["pulse_us"].IsNull());
          EXPECT_FALSE(j["reason"].as<std::string>().empty());
          continue;
        }
        ++reachable;
        EXPECT_TRUE(j["reachable"].as<bool>());
        EXPECT_TRUE(j["reason"].IsNull());
        const std::string branch = j["branch"].as<std::string>();
        EXPECT_TRUE(branch == "elbow_up" || branch == "elbow_down") << branch;
        std::string pulses;
        for (const char* joint : {"base", "shoulder", "elbow", "wrist"}) {
          ASSERT_TRUE(j["joints_deg"][joint].IsScalar()) << ik.out;
          if (!pulses.empty()) pulses += ",";
          pulses += std::string(joint) + "=" + Num(j["pulse_us"][joint].as<double>());
        }
        const CommandRun fk = Tofarm("fk --pulse " + pulses + " --json");
        ASSERT_EQ(fk.exit_code, 0) << fk.out;
        const YAML::Node f = ParseJson(fk.out);
        EXPECT_EQ(f["frame"].as<std::string>(), "base");
        ASSERT_EQ(f["tcp_mm"].size(), 3u);
        const double want[3] = {x, y, z};
        for (int i = 0; i < 3; ++i) {
          EXPECT_NEAR(f["tcp_mm"][i].as<double>(), want[i], 1e-6) << target;
        }
        for (const char* t : {"shoulder", "elbow", "wrist", "tool"}) {
          EXPECT_EQ(f["targets_mm"][t].size(), 3u) << t;
        }
        // The shoulder target is 44 mm from the base axis.
        const YAML::Node s = f["targets_mm"]["shoulder"];
        EXPECT_NEAR(std::hypot(s[0].as<double>(), s[1].as<double>()), 44.0, 1e-9);
      }
    }
  }
  EXPECT_GE(reachable, 8);
}

TEST(KinematicsCommandTest, GivenPitchAndTextOutput) {
  const CommandRun ik = Tofarm("ik --target-mm 250 30 50 --pitch-deg -30");
  EXPECT_EQ(ik.exit_code, 0) << ik.out;
  EXPECT_NE(ik.out.find("pitch: -30.000° (given)"), std::string::npos) << ik.out;
  EXPECT_NE(ik.out.find("branch: elbow_up"), std::string::npos) << ik.out;
  EXPECT_NE(ik.out.find("shoulder"), std::string::npos) << ik.out;
}

TEST(KinematicsCommandTest, UnreachableExitsWith3AndSaysWhy) {
  const CommandRun far = Tofarm("ik --target-mm 500 0 0 --pitch-deg 0 --json");
  EXPECT_EQ(far.exit_code, 3) << far.out;
  const YAML::Node j = ParseJson(far.out);
  EXPECT_FALSE(j["reachable"].as<bool>());
  EXPECT_TRUE(j["joints_deg"].IsNull());
  EXPECT_TRUE(j["pulse_us"].IsNull());
  EXPECT_NE(j["reason"].as<std::string>().find("67.0 mm beyond reach"), std::string::npos)
      << far.out;

  const CommandRun text = Tofarm("ik --target-mm 900 0 0");
  EXPECT_EQ(text.exit_code, 3) << text.out;
  EXPECT_NE(text.out.find("beyond reach"), std::string::npos) << text.out;
}

TEST(KinematicsCommandTest, BadPulsesAreRejectedNamingTheItem) {
  const CommandRun unknown = Tofarm("fk --pulse base=1500,knee=1500");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.out.find("knee=1500"), std::string::npos) << unknown.out;

  const CommandRun number = Tofarm("fk --pulse shoulder=14x0");
  EXPECT_NE(number.exit_code, 0);
  EXPECT_NE(number.out.find("shoulder=14x0"), std::string::npos) << number.out;

  const CommandRun range = Tofarm("fk --pulse elbow=2600");
  EXPECT_NE(range.exit_code, 0);
  EXPECT_NE(range.out.find("elbow=2600"), std::string::npos) << range.out;
  EXPECT_NE(range.out.find("[500, 2500]"), std::string::npos) << range.out;

  const CommandRun repeated = Tofarm("fk --pulse wrist=1500,wrist=1600");
  EXPECT_NE(repeated.exit_code, 0);
  EXPECT_NE(repeated.out.find("more than once"), std::string::npos) << repeated.out;
}

TEST(KinematicsCommandTest, CameraFrameNeedsACalibration) {
  const CommandRun fk = Tofarm("fk --pulse base=1500 --frame camera");
  EXPECT_EQ(fk.exit_code, 1) << fk.out;
  EXPECT_NE(fk.out.find("--calibration"), std::string::npos) << fk.out;
  const CommandRun ik = Tofarm("ik --target-mm 0 0 900 --frame camera");
  EXPECT_EQ(ik.exit_code, 1) << ik.out;
  EXPECT_NE(ik.out.find("--calibration"), std::string::npos) << ik.out;
}

// With a calibration, targets given in the camera frame come back in the camera frame, and
// the calibrated arm model is used.
TEST(KinematicsCommandTest, CameraFrameRoundTripThroughACalibration) {
  tofarm::calib::Calibration calibration;
  calibration.arm = tofarm::arm::Al5dPreset();
  calibration.arm.servo(tofarm::arm::Joint::kShoulder).offset_deg = 87.0;
  calibration.X_CB = tofarm::common::MakeTransform(
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.2, 1.0, -0.3).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.05, 0.12, 0.9));
  const auto path = std::filesystem::temp_directory_path() /
                    ("tofarm_kinematics_command_test_" + std::to_string(::getpid()) + ".yaml");
  tofarm::calib::SaveCalibration(calibration, path);
  const Eigen::Vector3d p_B(220, -60, 90);
  const Eigen::Vector3d p_C = calibration.X_CB * (p_B * 1e-3) * 1e3;
  const std::string calib = " --calibration " + path.string();
  const CommandRun ik = Tofarm("ik" + calib + " --frame camera --target-mm " + Num(p_C.x()) + " " +
                               Num(p_C.y()) + " " + Num(p_C.z()) + " --pitch-deg -20 --json");
  ASSERT_EQ(ik.exit_code, 0) << ik.out;
  const YAML::Node j = ParseJson(ik.out);
  std::string pulses;
  for (const char* joint : {"base", "shoulder", "elbow", "wrist"}) {
    if (!pulses.empty()) pulses += ",";
    pulses += std::string(joint) + "=" + Num(j["pulse_us"][joint].as<double>());
  }
  for (const std::string frame : {"camera", "base"}) {
    const CommandRun fk =
        Tofarm("fk" + calib + " --frame " + frame + " --pulse " + pulses + " --json");
    ASSERT_EQ(fk.exit_code, 0) << fk.out;
    const YAML::Node f = ParseJson(fk.out);
    EXPECT_EQ(f["frame"].as<std::string>(), frame);
    const Eigen::Vector3d want = frame == "camera" ? p_C : p_B;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(f["tcp_mm"][i].as<double>(), want[i], 1e-6);
  }
  // The calibrated shoulder map differs from the preset's, so the preset misses the target.
  const CommandRun preset = Tofarm("fk --pulse " + pulses + " --json");
  const YAML::Node g = ParseJson(preset.out);
  EXPECT_GT(std::abs(g["tcp_mm"][2].as<double>() - p_B.z()), 1.0);
  std::filesystem::remove(path);
}

// An arm file changes the model: a longer tool moves the tool centre point.
TEST(KinematicsCommandTest, ArmFileIsUsed) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("tofarm_kinematics_command_arm_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "links_mm: {wrist_tool: 120}\n";
  const CommandRun fk = Tofarm("fk --arm " + path.string() + " --pulse base=1500 --json");
  ASSERT_EQ(fk.exit_code, 0) << fk.out;
  EXPECT_NEAR(ParseJson(fk.out)["tcp_mm"][0].as<double>(), 186.5 + 120, 1e-9);
  std::ofstream(path) << "links_mm: {wrist_tol: 120}\n";
  const CommandRun bad = Tofarm("fk --arm " + path.string() + " --pulse base=1500");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("wrist_tol"), std::string::npos) << bad.out;
  std::filesystem::remove(path);
}

}  // namespace
