#include "tofarm/arm/arm_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace tofarm::arm {
namespace {

using common::YamlNode;

ArmModel ReadText(const std::string& text) {
  return ReadArmModel(YamlNode::LoadString(text, "arm.yaml"));
}

// Expects reading `text` to throw std::invalid_argument with every piece in the message.
void ExpectYamlError(const std::string& text, const std::vector<std::string>& pieces) {
  try {
    const YamlNode root = YamlNode::LoadString(text, "arm.yaml");
    ReadArmModel(root);
    root.CheckAllKeysUsed();
    FAIL() << "no error for:\n" << text;
  } catch (const std::invalid_argument& e) {
    for (const auto& piece : pieces) {
      EXPECT_NE(std::string(e.what()).find(piece), std::string::npos)
          << "message '" << e.what() << "' lacks '" << piece << "'";
    }
  }
}

TEST(JointNameTest, RoundTripsEveryJoint) {
  for (const Joint j : kAllJoints) {
    const auto back = JointFromName(JointName(j));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, j);
  }
  EXPECT_EQ(JointName(Joint::kShoulder), "shoulder");
  EXPECT_FALSE(JointFromName("Shoulder").has_value());
  EXPECT_FALSE(JointFromName("").has_value());
  EXPECT_FALSE(JointFromName("wrist_rotate").has_value());
}

TEST(Al5dPresetTest, MatchesThePaperAndTheNominalMaps) {
  const ArmModel arm = Al5dPreset();
  EXPECT_EQ(arm.name, "al5d");
  EXPECT_DOUBLE_EQ(arm.geometry.shoulder_elbow, 0.1465);
  EXPECT_DOUBLE_EQ(arm.geometry.elbow_wrist, 0.1865);
  EXPECT_DOUBLE_EQ(arm.geometry.wrist_tool, 0.100);
  EXPECT_DOUBLE_EQ(arm.geometry.target_offset, 0.044);
  EXPECT_DOUBLE_EQ(arm.geometry.target_diameter, 0.028);
  ASSERT_TRUE(arm.geometry.tool_target.has_value());
  EXPECT_DOUBLE_EQ(*arm.geometry.tool_target, 0.060);
  EXPECT_EQ(arm.preferred_branch, ElbowBranch::kUp);
  const std::array<double, kJointCount> at_1500 = {0, 90, -90, 0, 0};
  for (int i = 0; i < kJointCount; ++i) {
    const ServoMap& s = arm.servos[i];
    EXPECT_EQ(s.channel, i);
    EXPECT_DOUBLE_EQ(s.gain_deg_per_us, 0.09);
    EXPECT_DOUBLE_EQ(s.AngleDeg(1500), at_1500[i]);
    EXPECT_DOUBLE_EQ(s.min_us, 500);
    EXPECT_DOUBLE_EQ(s.max_us, 2500);
    // Joint limits lie within the angles the pulse range reaches, so they never hide it
    // completely, and they contain the angle at 1500 µs.
    EXPECT_LE(s.min_angle_deg, at_1500[i]);
    EXPECT_GE(s.max_angle_deg, at_1500[i]);
    EXPECT_GE(s.min_angle_deg, s.AngleDeg(500) - 1e-9);
    EXPECT_LE(s.max_angle_deg, s.AngleDeg(2500) + 1e-9);
  }
}

TEST(ServoMapTest, AngleAndPulseRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> gain(-0.2, 0.2), offset(-120, 120), pulse(500, 2500);
  for (int k = 0; k < 1000; ++k) {
    ServoMap s;
    s.gain_deg_per_us = gain(rng);
    if (std::abs(s.gain_deg_per_us) < 0.01) continue;
    s.offset_deg = offset(rng);
    const double us = pulse(rng);
    EXPECT_NEAR(s.PulseUs(s.AngleDeg(us)), us, 1e-9);
    EXPECT_NEAR(s.AngleDeg(s.PulseUs(s.AngleDeg(us))), s.AngleDeg(us), 1e-9);
  }
}

TEST(ReadArmModelTest, EmptyMapGivesThePreset) {
  const ArmModel arm = ReadText("{}");
  const ArmModel preset = Al5dPreset();
  EXPECT_EQ(arm.geometry.elbow_wrist, preset.geometry.elbow_wrist);
  EXPECT_EQ(arm.geometry.tool_target, preset.geometry.tool_target);
  for (int i = 0; i < kJointCount; ++i) {
    EXPECT_EQ(arm.servos[i].channel, preset.servos[i].channel);
    EXPECT_EQ(arm.servos[i].min_angle_deg, preset.servos[i].min_angle_deg);
    EXPECT_EQ(arm.servos[i].max_angle_deg, preset.servos[i].max_angle_deg);
  }
}

TEST(ReadArmModelTest, ReadsEveryKey) {
  const ArmModel arm = ReadText(R"(
preset: al5d
links_mm: {shoulder_elbow: 146.05, elbow_wrist: 187.325, wrist_tool: 85.7}
target_offset_mm: 40
target_diameter_mm: 25
tool_target_mm: 50
preferred_branch: elbow_down
servos:
  shoulder: {channel: 7, gain_deg_per_us: -0.095, offset_deg: 88.5, min_us: 600, max_us: 2400,
             min_angle_deg: 5, max_angle_deg: 170}
  gripper: {channel: 9}
)");
  EXPECT_DOUBLE_EQ(arm.geometry.shoulder_elbow, 0.14605);
  EXPECT_DOUBLE_EQ(arm.geometry.elbow_wrist, 0.187325);
  EXPECT_DOUBLE_EQ(arm.geometry.wrist_tool, 0.0857);
  EXPECT_DOUBLE_EQ(arm.geometry.target_offset, 0.040);
  EXPECT_DOUBLE_EQ(arm.geometry.target_diameter, 0.025);
  EXPECT_DOUBLE_EQ(*arm.geometry.tool_target, 0.050);
  EXPECT_EQ(arm.preferred_branch, ElbowBranch::kDown);
  const ServoMap& s = arm.servo(Joint::kShoulder);
  EXPECT_EQ(s.channel, 7);
  EXPECT_DOUBLE_EQ(s.gain_deg_per_us, -0.095);
  EXPECT_DOUBLE_EQ(s.offset_deg, 88.5);
  EXPECT_DOUBLE_EQ(s.min_us, 600);
  EXPECT_DOUBLE_EQ(s.max_us, 2400);
  EXPECT_DOUBLE_EQ(s.min_angle_deg, 5);
  EXPECT_DOUBLE_EQ(s.max_angle_deg, 170);
  EXPECT_EQ(arm.servo(Joint::kGripper).channel, 9);
  // Untouched servos keep the preset.
  EXPECT_DOUBLE_EQ(arm.servo(Joint::kElbow).offset_deg, -90);
}

TEST(ReadArmModelTest, NullToolTargetMeansThreeTargets) {
  EXPECT_FALSE(ReadText("tool_target_mm: null").geometry.tool_target.has_value());
  EXPECT_FALSE(ReadText("tool_target_mm: ~").geometry.tool_target.has_value());
  EXPECT_TRUE(ReadText("target_offset_mm: 44").geometry.tool_target.has_value());
}

TEST(ReadArmModelTest, LeavesUnknownKeysToTheCaller) {
  const YamlNode root = YamlNode::LoadString(R"(
links_mm: {shoulder_elbow: 150}
servos:
  base: {channel: 0, speed_deg_per_s: 200}
mass_kg: 0.6
)",
                                             "scene.yaml: arm");
  const ArmModel arm = ReadArmModel(root);  // the simulator's keys are not an error here
  EXPECT_DOUBLE_EQ(arm.geometry.shoulder_elbow, 0.150);
  try {
    root.CheckAllKeysUsed();
    FAIL() << "unknown keys not reported";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("speed_deg_per_s") != std::string::npos ||
                what.find("mass_kg") != std::string::npos)
        << what;
  }
}

TEST(ReadArmModelTest, ErrorsNameTheKey) {
  ExpectYamlError("preset: al5e", {"arm.yaml", "preset", "al5e", "al5d"});
  ExpectYamlError("links_mm: {elbow_wrist: -3}", {"links_mm.elbow_wrist", "-3"});
  ExpectYamlError("links_mm: {wrist_tool: 0}", {"links_mm.wrist_tool"});
  // Issue #15 (8): a 1e308 link reached MuJoCo, whose error named neither file nor key.
  ExpectYamlError("links_mm: {shoulder_elbow: 1e308}", {"links_mm.shoulder_elbow", "10000"});
  ExpectYamlError("tool_target_mm: 10001", {"tool_target_mm", "10000"});
  ExpectYamlError("links_mm: {shoulder_elbow: long}", {"links_mm.shoulder_elbow", "long"});
  ExpectYamlError("links_mm: 12", {"links_mm", "map"});
  ExpectYamlError("target_offset_mm: -1", {"target_offset_mm"});
  ExpectYamlError("target_diameter_mm: 0", {"target_diameter_mm"});
  ExpectYamlError("tool_target_mm: -60", {"tool_target_mm"});
  ExpectYamlError("preferred_branch: sideways", {"preferred_branch", "sideways", "elbow_up"});
  ExpectYamlError("servos: {elbow: {channel: 32}}", {"servos.elbow.channel", "32"});
  ExpectYamlError("servos: {elbow: {channel: 1.5}}", {"servos.elbow.channel"});
  ExpectYamlError("servos: {wrist: {channel: 0}}", {"servos.wrist.channel", "servos.base"});
  ExpectYamlError("servos: {base: {gain_deg_per_us: 0}}", {"servos.base.gain_deg_per_us"});
  ExpectYamlError("servos: {base: {gain_deg_per_us: 3}}", {"servos.base.gain_deg_per_us"});
  ExpectYamlError("servos: {shoulder: {min_us: 100}}", {"servos.shoulder.min_us", "100"});
  ExpectYamlError("servos: {shoulder: {max_us: 2600}}", {"servos.shoulder.max_us", "2600"});
  ExpectYamlError("servos: {shoulder: {min_us: 1600, max_us: 1400}}",
                  {"servos.shoulder.max_us", "min_us"});
  ExpectYamlError("servos: {elbow: {min_angle_deg: 10, max_angle_deg: -10}}",
                  {"servos.elbow.max_angle_deg"});
  ExpectYamlError("servos: {elbow: {min_angle_deg: -200, max_angle_deg: 200}}",
                  {"servos.elbow.max_angle_deg", "360"});
  ExpectYamlError("servos: {elbow: {offset_deg: 400}}", {"servos.elbow.offset_deg"});
  ExpectYamlError("servos: {elbow: [1, 2]}", {"servos.elbow"});
  ExpectYamlError("workspace: {table_below_base_mm: [1]}", {"workspace.table_below_base_mm"});
  // Unknown keys are caught by the final check (as LoadArmModel does).
  ExpectYamlError("workspace: {table_mm: 3}", {"workspace.table_mm"});
  ExpectYamlError("links_mm: {shoulder_elbo: 146}", {"links_mm.shoulder_elbo"});
  ExpectYamlError("servos: {wrist_rotate: {channel: 5}}", {"servos.wrist_rotate"});
}

class LoadArmModelTest : public ::testing::Test {
 protected:
  std::filesystem::path Write(const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("tofarm_arm_model_test_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(path) << text;
    paths_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const auto& p : paths_) std::filesystem::remove(p);
  }
  std::vector<std::filesystem::path> paths_;
};

TEST_F(LoadArmModelTest, LoadsAFileAndRejectsUnknownKeys) {
  const auto good = Write("links_mm: {wrist_tool: 90}\n");
  EXPECT_DOUBLE_EQ(LoadArmModel(good).geometry.wrist_tool, 0.090);
  const auto bad = Write("links_mm: {wrist_tool: 90}\nspeed: 3\n");
  try {
    LoadArmModel(bad);
    FAIL() << "unknown key accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadArmModel("/nonexistent/arm.yaml"), std::exception);
}

TEST(ReadArmModelTest, WorkspaceDefaultsAndOverrides) {
  const ArmModel preset = Al5dPreset();
  ASSERT_TRUE(preset.workspace.table_below_base.has_value());
  EXPECT_DOUBLE_EQ(*preset.workspace.table_below_base, 0.070);
  ASSERT_TRUE(preset.workspace.behind_base.has_value());
  const ArmModel a = ReadArmModel(
      common::YamlNode::LoadString("workspace: {table_below_base_mm: 95, behind_base_mm: null}", "arm.yaml"));
  EXPECT_DOUBLE_EQ(*a.workspace.table_below_base, 0.095);
  EXPECT_FALSE(a.workspace.behind_base.has_value());
}

TEST(TargetNameTest, RoundTripsEveryTarget) {
  for (const Target t : kAllTargets) EXPECT_EQ(TargetFromName(TargetName(t)), t);
  EXPECT_FALSE(TargetFromName("thumb").has_value());
  EXPECT_EQ(TargetName(Target::kTool), "tool");
}

TEST(ParsePulseAssignmentsTest, AssignsNamedJointsAndKeepsDefaults) {
  const std::array<double, kJointCount> defaults = {1500, 1500, 1500, 1500, 1500};
  const auto p = ParsePulseAssignments("base=1600, shoulder = 1400.5,wrist=+900", defaults);
  EXPECT_DOUBLE_EQ(p[0], 1600);
  EXPECT_DOUBLE_EQ(p[1], 1400.5);
  EXPECT_DOUBLE_EQ(p[2], 1500);
  EXPECT_DOUBLE_EQ(p[3], 900);
  EXPECT_DOUBLE_EQ(p[4], 1500);
  const auto g = ParsePulseAssignments("gripper=2000", defaults);
  EXPECT_DOUBLE_EQ(g[4], 2000);
}

TEST(ParsePulseAssignmentsTest, ErrorsNameTheItem) {
  const std::array<double, kJointCount> d = {1500, 1500, 1500, 1500, 1500};
  auto expect_error = [&](const std::string& text, const std::string& piece) {
    try {
      ParsePulseAssignments(text, d);
      FAIL() << "accepted '" << text << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(piece), std::string::npos) << e.what();
    }
  };
  expect_error("knee=1500", "knee");
  expect_error("base=1500,knee=1500", "'knee=1500'");
  expect_error("base=1500,base=1600", "more than once");
  expect_error("base=15x0", "'base=15x0'");
  expect_error("base=", "'base='");
  expect_error("base=nan", "finite");
  expect_error("base=inf", "base=inf");
  expect_error("base=1500,,elbow=1500", "empty item");
  expect_error("base=1500,", "empty item");
  expect_error("base 1500", "joint=US");
  expect_error("", "empty");
}

}  // namespace
}  // namespace tofarm::arm
