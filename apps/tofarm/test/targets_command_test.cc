// The `tofarm targets` command end to end: the simulated default scene and real SR4000 files.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;

fs::path SharedFrame() {
  const char* env = std::getenv("TOFARM_SHARED_DIR");
  return fs::path(env != nullptr ? env : "../shared") / "data" / "sr4000" / "Y1" / "frm_0001.dat";
}

TEST(TargetsCommandTest, DefaultSceneNamesEveryDiscWithinTheAccuracyBar) {
  const CommandRun run = Tofarm("targets --scene --average 20 --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  // The JSON array is a YAML flow sequence, so yaml-cpp reads it.
  const YAML::Node targets = YAML::Load(run.out);
  ASSERT_TRUE(targets.IsSequence()) << run.out;
  std::set<std::string> names;
  for (const auto& t : targets) {
    ASSERT_FALSE(t["name"].IsNull()) << run.out;
    names.insert(t["name"].as<std::string>());
    EXPECT_EQ(t["p_C_mm"].size(), 3u);
    EXPECT_EQ(t["pixel"].size(), 2u);
    EXPECT_EQ(t["sigma_mm"].size(), 3u);
    EXPECT_GT(t["pixels"].as<int>(), 10);
    EXPECT_EQ(t["nan_pixels"].as<int>(), 0);
    EXPECT_LT(t["error_mm"].as<double>(), 0.5) << t["name"].as<std::string>();
  }
  EXPECT_EQ(names, (std::set<std::string>{"shoulder", "elbow", "wrist", "tool"}));
}

// A calibration file holding the default scene's true arm and X_CB.
fs::path TrueCalibration() {
  const fs::path dir = fs::path(::testing::TempDir()) / "targets_command_test_calibration";
  fs::create_directories(dir);
  const fs::path file = dir / "truth_calibration.yaml";
  const tofarm::sim::Scene scene = tofarm::sim::DefaultScene();
  tofarm::sim::Simulation s(scene);
  tofarm::calib::Calibration c;
  c.arm = scene.arm.model;
  c.X_CB = s.Truth().X_CB();
  c.source = "targets_command_test: the default scene's truth";
  tofarm::calib::SaveCalibration(c, file);
  return file;
}

// --record keeps the capture; --camera replay:DIR finds the same discs at the same positions
// with the same σ (the session notes the simulated sensor's common-mode jitter the σ hold).
TEST(TargetsCommandTest, ARecordedCaptureReplaysToTheSameTargets) {
  const fs::path session = fs::path(::testing::TempDir()) / "targets_command_test_session";
  fs::remove_all(session);
  const CommandRun run = Tofarm("targets --scene --average 20 --json --record " + session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const CommandRun replay = Tofarm("targets --camera replay:" + session.string() + " --average 20 --json");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  const YAML::Node a = YAML::Load(run.out), b = YAML::Load(replay.out);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 3u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["name"].as<std::string>(), b[i]["name"].as<std::string>());
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(a[i]["p_C_mm"][k].as<double>(), b[i]["p_C_mm"][k].as<double>());
      EXPECT_EQ(a[i]["sigma_mm"][k].as<double>(), b[i]["sigma_mm"][k].as<double>());
    }
  }
  // The session holds one capture of 20 frames; asking for another count, or giving a scene
  // too, is refused.
  CommandRun bad = Tofarm("targets --camera replay:" + session.string() + " --average 50");
  EXPECT_EQ(bad.exit_code, 1) << bad.out;
  EXPECT_NE(bad.out.find("capture 1 averaged 20 frames and the run asks for 50"), std::string::npos) << bad.out;
  bad = Tofarm("targets --scene --camera replay:" + session.string());
  EXPECT_EQ(bad.exit_code, 1) << bad.out;
  EXPECT_NE(bad.out.find("give one of FRAME.dat files, --scene [FILE] or --camera"), std::string::npos) << bad.out;
  fs::remove_all(session);
}

// --target-sigma-mm: a first 20 frames, then one average of as many as the least precise
// target needs; a recorded run replays through the same two captures; the cap is said.
TEST(TargetsCommandTest, TargetSigmaAveragesWhatTheTargetsNeedAndReplays) {
  const fs::path session = fs::path(::testing::TempDir()) / "targets_command_test_precise";
  fs::remove_all(session);
  const CommandRun run = Tofarm("targets --scene --target-sigma-mm 0.15 --record " + session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const std::string key = "frames for 0.150 mm along the view ray: ";
  const std::size_t at = run.out.find(key);
  ASSERT_NE(at, std::string::npos) << run.out;
  const int frames = std::atoi(run.out.c_str() + at + key.size());
  EXPECT_GT(frames, 20) << run.out;  // the default scene's discs need about 50 at 0.5 ms
  const std::size_t now = run.out.find("now ", at);
  ASSERT_NE(now, std::string::npos) << run.out;
  EXPECT_LT(std::atof(run.out.c_str() + now + 4), 0.15 * 1.15) << run.out;
  EXPECT_NE(run.out.find(std::to_string(frames) + " frames averaged"), std::string::npos) << run.out;
  const CommandRun replay = Tofarm("targets --camera replay:" + session.string() + " --target-sigma-mm 0.15");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_NE(replay.out.find(key + std::to_string(frames) + " after a first 20"), std::string::npos) << replay.out;
  fs::remove_all(session);

  const CommandRun capped = Tofarm("targets --scene --target-sigma-mm 0.01 --max-frames 40");
  EXPECT_NE(capped.out.find("capped at 40"), std::string::npos) << capped.out;
  EXPECT_NE(capped.out.find("40 frames averaged"), std::string::npos) << capped.out;

  // --local-background is recorded: the replay uses it without the flag; the flag on a session
  // recorded without it is refused.
  const CommandRun local =
      Tofarm("targets --scene --average 20 --local-background --json --record " + (session / "local").string());
  ASSERT_EQ(local.exit_code, 0) << local.out;
  const CommandRun local_replay = Tofarm("targets --camera replay:" + (session / "local").string() +
                                         " --average 20");
  EXPECT_EQ(local_replay.exit_code, 0) << local_replay.out;
  EXPECT_NE(local_replay.out.find("centroid plane-area with the local background"), std::string::npos)
      << local_replay.out;
  const CommandRun plain = Tofarm("targets --scene --average 20 --record " + (session / "plain").string());
  ASSERT_EQ(plain.exit_code, 0) << plain.out;
  const CommandRun conflict =
      Tofarm("targets --camera replay:" + (session / "plain").string() + " --average 20 --local-background");
  EXPECT_EQ(conflict.exit_code, 1) << conflict.out;
  EXPECT_NE(conflict.out.find("recorded without it"), std::string::npos) << conflict.out;
  // So is --one-background (the rim pixels' two-surface background off).
  const CommandRun one =
      Tofarm("targets --scene --average 20 --one-background --record " + (session / "one").string());
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_NE(one.out.find("one background level for the rim"), std::string::npos) << one.out;
  const CommandRun one_replay = Tofarm("targets --camera replay:" + (session / "one").string() + " --average 20");
  EXPECT_EQ(one_replay.exit_code, 0) << one_replay.out;
  EXPECT_NE(one_replay.out.find("one background level for the rim"), std::string::npos) << one_replay.out;
  EXPECT_EQ(plain.out.find("one background level"), std::string::npos) << plain.out;
  const CommandRun one_conflict =
      Tofarm("targets --camera replay:" + (session / "plain").string() + " --average 20 --one-background");
  EXPECT_EQ(one_conflict.exit_code, 1) << one_conflict.out;
  EXPECT_NE(one_conflict.out.find("recorded with the two-surface background"), std::string::npos) << one_conflict.out;
  fs::remove_all(session);

  CommandRun bad = Tofarm("targets --scene --target-sigma-mm 0.15 --average 10");
  EXPECT_EQ(bad.exit_code, 1) << bad.out;
  EXPECT_NE(bad.out.find("not with --average"), std::string::npos) << bad.out;
  bad = Tofarm("targets --scene --max-frames 100");
  EXPECT_EQ(bad.exit_code, 1) << bad.out;
  EXPECT_NE(bad.out.find("--max-frames applies to --target-sigma-mm"), std::string::npos) << bad.out;
}

TEST(TargetsCommandTest, CalibrationPredictionsHelpNameTheDiscs) {
  const fs::path cal = TrueCalibration();
  const CommandRun run =
      Tofarm("targets --scene --average 10 --pose elbow=1400 --calibration " + cal.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("RMS distance to the calibration's predictions"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("4 of 4 discs named"), std::string::npos) << run.out;
}

TEST(TargetsCommandTest, CalibrationNeedsAPoseAndThePoseOfFramesNeedsACalibration) {
  const fs::path cal = TrueCalibration();
  const fs::path dir = fs::path(::testing::TempDir()) / "targets_command_test_pose";
  fs::create_directories(dir);
  const fs::path frame = dir / "frame.dat";
  std::ofstream(frame) << "x\n";  // never read: the options are checked first
  const CommandRun pose = Tofarm("targets " + frame.string() + " --pose elbow=1400");
  EXPECT_EQ(pose.exit_code, 1) << pose.out;
  EXPECT_NE(pose.out.find("--pose with .dat frames needs --calibration"), std::string::npos)
      << pose.out;
  const CommandRun both = Tofarm("targets " + frame.string() + " --arm " + cal.string() +
                                 " --calibration " + cal.string());
  EXPECT_EQ(both.exit_code, 1) << both.out;
  EXPECT_NE(both.out.find("not both"), std::string::npos) << both.out;
  const CommandRun no_pose =
      Tofarm("targets " + frame.string() + " --calibration " + cal.string());
  EXPECT_NE(no_pose.exit_code, 0) << no_pose.out;
  EXPECT_EQ(no_pose.out.find("error:"), no_pose.out.rfind("error:")) << "one line: " << no_pose.out;
}

TEST(TargetsCommandTest, RealSr4000FrameSegmentsWithoutError) {
  if (!fs::exists(SharedFrame())) GTEST_SKIP() << "no SR4000 data at " << SharedFrame();
  const CommandRun run = Tofarm("targets " + SharedFrame().string() + " --json");
  // A scene without retro-reflectors: the blobs found cannot be named, but it is not an error.
  EXPECT_NE(run.exit_code, 1) << run.out;
  EXPECT_EQ(run.out.find("error"), std::string::npos) << run.out;
}

TEST(TargetsCommandTest, BadInputIsOneLineErrorNamingTheFile) {
  const fs::path dir = fs::path(::testing::TempDir()) / "targets_command_test";
  fs::create_directories(dir);
  const fs::path bad = dir / "truncated.dat";
  std::ofstream(bad) << "% Calibrated Distance\n1.0\t2.0\n";
  const CommandRun run = Tofarm("targets " + bad.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find(bad.string()), std::string::npos) << run.out;
  const CommandRun pose = Tofarm("targets --scene --pose elbow=abc");
  EXPECT_NE(pose.exit_code, 0);
  EXPECT_NE(pose.out.find("elbow"), std::string::npos) << pose.out;
  fs::remove_all(dir);
}

}  // namespace
