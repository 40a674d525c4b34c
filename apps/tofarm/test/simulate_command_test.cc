// Runs the built `tofarm simulate` and checks its files, its truth and its errors.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/common/yaml.h"
#include "tofarm/sim/scene.h"
#include "tofarm/tof/raw_captures_file.h"

#include "apps/tofarm/test/run_tofarm.h"

namespace {

using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("simulate_command_test_" + name);
  fs::remove_all(dir);
  return dir;
}

TEST(SimulateCommandTest, WritesCapturesFrameFilesAndCompleteTruth) {
  const fs::path dir = FreshDir("default");
  const fs::path mjcf = dir.string() + ".xml";
  const CommandRun run =
      Tofarm("simulate --out " + dir.string() + " --write-mjcf " + mjcf.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  for (const char* f : {"c0.png", "c1.png", "c2.png", "c3.png", "amplitude.png", "range.png",
                        "cloud.ply", "cloud.pcd", "truth.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const auto raw = tofarm::tof::ReadRawCaptures(
      {dir / "c0.png", dir / "c1.png", dir / "c2.png", dir / "c3.png"});
  EXPECT_EQ(raw.width, 176);
  EXPECT_EQ(raw.height, 144);
  const YAML::Node t = YAML::LoadFile((dir / "truth.yaml").string());
  for (const char* X : {"X_WC", "X_WB"}) {
    ASSERT_TRUE(t[X]["rotation"].IsSequence()) << X;
    EXPECT_EQ(t[X]["rotation"].size(), 3u);
    EXPECT_EQ(t[X]["rotation"][0].size(), 3u);
    EXPECT_EQ(t[X]["translation_mm"].size(), 3u);
  }
  for (const char* j : {"base", "shoulder", "elbow", "wrist", "gripper"}) {
    EXPECT_TRUE(t["joints_deg"][j].IsScalar()) << j;
  }
  EXPECT_DOUBLE_EQ(t["joints_deg"]["shoulder"].as<double>(), 90);
  for (const char* name : {"shoulder", "elbow", "wrist", "tool"}) {
    ASSERT_EQ(t["targets_C_mm"][name].size(), 3u) << name;
    EXPECT_GT(t["targets_C_mm"][name][2].as<double>(), 700);  // in front, ~0.85 m
  }
  EXPECT_EQ(t["tcp_C_mm"].size(), 3u);
  // The base frame's translation is the scene's base position.
  EXPECT_DOUBLE_EQ(t["X_WB"]["translation_mm"][2].as<double>(), 70);
  EXPECT_EQ(tofarm::common::ReadFile(mjcf).rfind("<mujoco", 0), 0u);
}

TEST(SimulateCommandTest, SameSeedSameCapturesOtherSeedOther) {
  const fs::path a = FreshDir("seed_a"), b = FreshDir("seed_b"), c = FreshDir("seed_c");
  ASSERT_EQ(Tofarm("simulate --seed 7 --out " + a.string()).exit_code, 0);
  ASSERT_EQ(Tofarm("simulate --seed 7 --out " + b.string()).exit_code, 0);
  ASSERT_EQ(Tofarm("simulate --seed 8 --out " + c.string()).exit_code, 0);
  using tofarm::common::ReadFile;
  EXPECT_EQ(ReadFile(a / "c0.png"), ReadFile(b / "c0.png"));
  EXPECT_EQ(ReadFile(a / "cloud.pcd"), ReadFile(b / "cloud.pcd"));
  EXPECT_NE(ReadFile(a / "c0.png"), ReadFile(c / "c0.png"));
}

TEST(SimulateCommandTest, PoseMovesTheArm) {
  const fs::path dir = FreshDir("pose");
  const CommandRun run =
      Tofarm("simulate --pose shoulder=1400,elbow=1600 --frames 3 --average --out " + dir.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node t = YAML::LoadFile((dir / "truth.yaml").string());
  EXPECT_NEAR(t["joints_deg"]["shoulder"].as<double>(), 81, 1e-9);
  EXPECT_NEAR(t["joints_deg"]["elbow"].as<double>(), -81, 1e-9);
  EXPECT_TRUE(t["averaged"].as<bool>());
}

TEST(SimulateCommandTest, BadInputIsOneLineErrorAndNoOutput) {
  const fs::path scene = fs::path(::testing::TempDir()) / "simulate_command_test_bad.yaml";
  tofarm::common::WriteFileAtomically(scene, "camera:\n  roll_deg: 500\n");
  struct Case {
    std::string args, mention;
  };
  const Case cases[] = {
      {"--scene " + scene.string(), "camera.roll_deg"},
      {"--pose shoulder=2600", "shoulder"},
      {"--pose knee=1500", "knee"},
      {"--pose shoulder=abc", "abc"},
  };
  for (const Case& c : cases) {
    const fs::path dir = FreshDir("bad");
    const CommandRun run = Tofarm("simulate " + c.args + " --out " + dir.string());
    EXPECT_EQ(run.exit_code, 1) << c.args << ": " << run.out;
    EXPECT_EQ(run.out.rfind("tofarm: error: ", 0), 0u) << run.out;
    EXPECT_EQ(run.out.find('\n'), run.out.size() - 1) << "one line: " << run.out;
    EXPECT_NE(run.out.find(c.mention), std::string::npos) << run.out;
    EXPECT_FALSE(fs::exists(dir)) << c.args;
  }
}

TEST(SimulateCommandTest, PrintedDefaultSceneIsAValidScene) {
  const CommandRun run = Tofarm("simulate --print-default-scene");
  ASSERT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, tofarm::sim::DefaultSceneYaml());
  const auto scene =
      tofarm::sim::ReadScene(tofarm::common::YamlNode::LoadString(run.out, "printed scene"));
  EXPECT_TRUE(scene.arm.present);
}

}  // namespace
