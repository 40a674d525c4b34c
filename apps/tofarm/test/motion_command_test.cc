// `tofarm goto`, `tofarm move` and `tofarm home` end to end: on the simulated cell, and on a
// real serial port served by the SSC-32 emulator on a pseudo-terminal (the same code a real
// board gets), with their refusals and bad input.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <thread>
#include <fstream>
#include <set>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/file_io.h"
#include "tofarm/control/ssc32_emulator.h"
#include "tofarm/sim/simulation.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::FinishTofarm;
using tofarm::apps::testing::SpawnTofarm;
using tofarm::apps::testing::Tofarm;
using namespace tofarm;

class MotionCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("motion_command_test_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A calibration equal to the default scene's truth (maps, geometry, X_CB): instant, and
    // what a perfect calibration would give.
    const sim::Scene scene = sim::DefaultScene();
    calib::Calibration c;
    c.arm = scene.arm.model;
    c.X_CB = sim::Simulation(scene).Truth().X_CB();
    c.validation_poses = 1;
    cal_ = dir_ / "calibration.yaml";
    calib::SaveCalibration(c, cal_);
    X_CB_ = c.X_CB;
    arm_ = c.arm;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The tool centre point in C, mm, for pulse widths near the rest pose.
  std::string TargetArgs(const arm::PulseWidths& p) const {
    const common::Vector3 t =
        X_CB_ * arm::ForwardKinematics(arm_.geometry, arm::AnglesFromPulses(arm_, p)).tcp * 1e3;
    return std::to_string(t.x()) + " " + std::to_string(t.y()) + " " + std::to_string(t.z());
  }

  fs::path dir_, cal_;
  common::RigidTransform X_CB_;
  arm::ArmModel arm_;
};

TEST_F(MotionCommandTest, GotoLandsOnACameraFramePointInTheSimulator) {
  const CommandRun run = Tofarm("goto --calibration " + cal_.string() + " --target-mm " +
                                TargetArgs({1550, 1420, 1450, 1600, 1500}) + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node j = YAML::Load(run.out);
  EXPECT_TRUE(j["reachable"].as<bool>());
  EXPECT_TRUE(j["reason"].IsNull());
  EXPECT_EQ(j["frame"].as<std::string>(), "camera");
  ASSERT_GE(j["iterations"].size(), 1u);
  EXPECT_EQ(j["iterations"][0]["measured_tcp_mm"].size(), 3u) << run.out;
  EXPECT_EQ(j["pulse_us"]["gripper"].as<double>(), 1500);
  EXPECT_EQ(j["truth_tcp_C_mm"].size(), 3u);
  EXPECT_LT(j["landed_error_mm"].as<double>(), 1.0) << run.out;
  EXPECT_GE(j["moves"].as<int>(), 2);
  // The base frame in and out.
  const common::Vector3 p_B =
      arm::ForwardKinematics(arm_.geometry, arm::AnglesFromPulses(arm_, {1500, 1450, 1500, 1500, 1500})).tcp * 1e3;
  const CommandRun base = Tofarm("goto --calibration " + cal_.string() + " --frame base --correct 0 --target-mm " +
                                 std::to_string(p_B.x()) + " " + std::to_string(p_B.y()) + " " +
                                 std::to_string(p_B.z()) + " --pitch-deg 0");
  EXPECT_EQ(base.exit_code, 0) << base.out;
  EXPECT_NE(base.out.find("landed"), std::string::npos) << base.out;
}

// goto --predict-visibility: the calibration's prediction of the tool disc's visibility; on
// this pose nothing hides it, so the same landing as without. Recorded, the session keeps the
// setting: its replay predicts as recorded (flag or not), with the recorded shape, and gives
// the same result. A session without the key replays as off, and asking its replay for the
// prediction is an error naming the conflict.
TEST_F(MotionCommandTest, GotoWithThePredictionLandsAndIsRecorded) {
  const std::string args = "goto --calibration " + cal_.string() + " --json --target-mm " +
                           TargetArgs({1550, 1420, 1450, 1600, 1500});
  const CommandRun plain = Tofarm(args);
  const CommandRun run = Tofarm(args + " --predict-visibility");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node a = YAML::Load(plain.out), b = YAML::Load(run.out);
  EXPECT_EQ(a["iterations"].size(), b["iterations"].size()) << run.out;
  EXPECT_NEAR(a["landed_error_mm"].as<double>(), b["landed_error_mm"].as<double>(), 1e-9) << run.out;
  EXPECT_TRUE(b["iterations"][0]["note"].IsNull()) << run.out;
  EXPECT_TRUE(a["predicted_visibility"].IsNull()) << plain.out;
  EXPECT_EQ(b["predicted_visibility"].as<std::string>(), "boxes") << run.out;

  const fs::path session = dir_ / "s";
  const CommandRun recorded = Tofarm(args + " --predict-visibility --record " + session.string());
  ASSERT_EQ(recorded.exit_code, 0) << recorded.out;
  const YAML::Node invocation = YAML::LoadFile((session / "manifest.json").string())["invocation"];
  EXPECT_EQ(invocation["predict_visibility"].as<std::string>(), "true");
  EXPECT_EQ(invocation["predict_visibility_shape"].as<std::string>(), "boxes");
  auto without_run_keys = [](YAML::Node j) {
    for (const char* key : {"wall_s", "rig", "truth_tcp_C_mm", "landed_error_mm"}) j.remove(key);
    YAML::Emitter e;
    e << j;
    return std::string(e.c_str());
  };
  for (const std::string flag : {"", " --predict-visibility"}) {
    const CommandRun replay = Tofarm(args + flag + " --camera replay:" + session.string());
    ASSERT_EQ(replay.exit_code, 0) << flag << replay.out;
    EXPECT_EQ(without_run_keys(YAML::Load(replay.out)), without_run_keys(YAML::Load(recorded.out))) << flag;
  }
  // The text says so.
  const CommandRun text = Tofarm("goto --calibration " + cal_.string() + " --target-mm " +
                                 TargetArgs({1550, 1420, 1450, 1600, 1500}) + " --camera replay:" + session.string());
  ASSERT_EQ(text.exit_code, 0) << text.out;
  EXPECT_NE(text.out.find("tool disc used only where the boxes shape is not predicted to hide it "
                          "(--predict-visibility, as recorded)"),
            std::string::npos)
      << text.out;
  const std::string manifest = tofarm::common::ReadFile(session / "manifest.json");
  auto edited = [&](const std::string& from, const std::string& to) {
    EXPECT_TRUE(tofarm::apps::testing::WriteReplacing((session / "manifest.json").string(), manifest, from, to)) << from;
  };
  // The recorded shape is the one used, and one this tofarm does not know is named.
  edited("\"predict_visibility_shape\": \"boxes\"", "\"predict_visibility_shape\": \"al5d\"");
  CommandRun replay = Tofarm(args + " --camera replay:" + session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(YAML::Load(replay.out)["predicted_visibility"].as<std::string>(), "al5d") << replay.out;
  edited("\"predict_visibility_shape\": \"boxes\"", "\"predict_visibility_shape\": \"cubes\"");
  replay = Tofarm(args + " --camera replay:" + session.string());
  EXPECT_EQ(replay.exit_code, 1) << replay.out;
  EXPECT_NE(replay.out.find("invocation.predict_visibility_shape: 'cubes' (expected al5d or boxes)"), std::string::npos)
      << replay.out;
  // Recorded before the setting was kept.
  edited("\"predict_visibility\": \"true\"", "\"recorded_before\": \"true\"");
  replay = Tofarm(args + " --camera replay:" + session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_TRUE(YAML::Load(replay.out)["predicted_visibility"].IsNull()) << replay.out;
  replay = Tofarm(args + " --predict-visibility --camera replay:" + session.string());
  EXPECT_EQ(replay.exit_code, 1) << replay.out;
  EXPECT_NE(replay.out.find("goto --predict-visibility: the session in " + session.string() +
                            " was recorded without it"),
            std::string::npos)
      << replay.out;
}

// goto --record, then --camera replay: the same moves (each checked against the recording)
// and the same result; on a board with the live camera, the session holds its commands and
// captures.
TEST_F(MotionCommandTest, GotoIsRecordedAndReplayed) {
  const fs::path session = dir_ / "goto_session";
  const std::string args = "goto --calibration " + cal_.string() + " --json --target-mm " +
                           TargetArgs({1550, 1420, 1450, 1600, 1500});
  CommandRun run = Tofarm(args + " --record " + session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  CommandRun replay = Tofarm(args + " --camera replay:" + session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  YAML::Node a = YAML::Load(run.out), b = YAML::Load(replay.out);
  for (const char* key : {"wall_s", "rig", "truth_tcp_C_mm", "landed_error_mm"}) {
    a.remove(key);
    b.remove(key);
  }
  YAML::Emitter ea, eb;
  ea << a;
  eb << b;
  EXPECT_EQ(std::string(ea.c_str()), std::string(eb.c_str()));
  EXPECT_NE(replay.out.find("replay of " + session.string()), std::string::npos) << replay.out;
  // The rim background the targets were found with is noted; a replay refuses a note that is
  // neither true nor false, naming it (a session without it replays with one level).
  const std::string manifest = tofarm::common::ReadFile(session / "manifest.json");
  EXPECT_NE(manifest.find("\"two_surface_background\": \"true\""), std::string::npos) << manifest;
  ASSERT_TRUE(tofarm::apps::testing::WriteReplacing((session / "manifest.json").string(), manifest,
                                                    "\"two_surface_background\": \"true\"",
                                                    "\"two_surface_background\": \"yes\""));
  run = Tofarm(args + " --camera replay:" + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("invocation.two_surface_background: 'yes' is not true or false"), std::string::npos)
      << run.out;
  ASSERT_TRUE(tofarm::apps::testing::WriteReplacing((session / "manifest.json").string(), manifest, "", ""));
  // Another target is not the recorded goto.
  run = Tofarm("goto --calibration " + cal_.string() + " --target-mm " + TargetArgs({1500, 1420, 1450, 1600, 1500}) +
               " --camera replay:" + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("differs from the recording"), std::string::npos) << run.out;
  run = Tofarm(args + " --camera replay:" + (dir_ / "nothing").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("nothing: no such folder"), std::string::npos) << run.out;

  control::PtyEmulator board;
  const fs::path live = dir_ / "live_session";
  run = Tofarm("goto --port " + board.device() + " --camera sr4000:usb --mesasr-library " FAKE_MESASR_PATH
               " --move-time-s 0.1 --calibration " + cal_.string() + " --json --target-mm " +
               TargetArgs({1550, 1420, 1450, 1600, 1500}) + " --record " + live.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node m = YAML::LoadFile((live / "manifest.json").string());
  EXPECT_EQ(m["command"].as<std::string>(), "goto");
  EXPECT_EQ(m["camera"]["spec"].as<std::string>(), "sr4000:usb");
  EXPECT_NE(m["source"].as<std::string>().find("SSC-32 on " + board.device()), std::string::npos);
  EXPECT_GE(m["captures"].size(), 1u);
  EXPECT_GE(m["commands"].size(), 2u);
  EXPECT_TRUE(m["finished"].as<bool>());
  replay = Tofarm("goto --calibration " + cal_.string() + " --move-time-s 0.1 --json --target-mm " +
                  TargetArgs({1550, 1420, 1450, 1600, 1500}) + " --camera replay:" + live.string());
  EXPECT_EQ(replay.exit_code, 0) << replay.out;
}

TEST_F(MotionCommandTest, GotoRefusesUnreachableUnsafeAndBadTargets) {
  CommandRun run = Tofarm("goto --calibration " + cal_.string() + " --frame base --target-mm 900 0 0 --json");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  YAML::Node j = YAML::Load(run.out);
  EXPECT_FALSE(j["reachable"].as<bool>());
  EXPECT_NE(j["reason"].as<std::string>().find("no gripper pitch"), std::string::npos) << run.out;
  EXPECT_EQ(j["moves"].as<int>(), 0);
  // In reach but under the table plane (70 mm below B).
  run = Tofarm("goto --calibration " + cal_.string() + " --frame base --target-mm 200 0 -100 --pitch-deg -60");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("below the table"), std::string::npos) << run.out;
  // A non-finite value is a usage error, as on every option (README, exit codes).
  run = Tofarm("goto --calibration " + cal_.string() + " --target-mm nan 0 900");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("--target-mm"), std::string::npos) << run.out;
  run = Tofarm("goto --calibration " + (dir_ / "missing.yaml").string() + " --target-mm 0 0 900");
  EXPECT_NE(run.exit_code, 0) << run.out;
  // A calibration file that does not match the arm (two servos on one channel).
  std::string text = common::ReadFile(cal_);
  text.replace(text.find("channel: 1"), 10, "channel: 0");
  const fs::path bad = dir_ / "bad.yaml";
  std::ofstream(bad) << text;
  run = Tofarm("goto --calibration " + bad.string() + " --target-mm 0 0 900");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("servos.shoulder.channel"), std::string::npos) << run.out;
}

TEST_F(MotionCommandTest, MoveAndHomeGoThroughTheCommander) {
  CommandRun run = Tofarm("move --calibration " + cal_.string() + " --pulse shoulder=1400,elbow=1450 --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  YAML::Node j = YAML::Load(run.out);
  EXPECT_TRUE(j["moved"].as<bool>());
  EXPECT_EQ(j["pulse_us"]["shoulder"].as<double>(), 1400);
  EXPECT_EQ(j["truth_tcp_C_mm"].size(), 3u);
  // An elbow angle beyond its joint limit: refused, nothing moves.
  run = Tofarm("move --pulse elbow=600 --json");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  j = YAML::Load(run.out);
  EXPECT_FALSE(j["moved"].as<bool>());
  EXPECT_NE(j["reason"].as<std::string>().find("elbow angle -171.0°"), std::string::npos) << run.out;
  run = Tofarm("move --pulse wrist=2600");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("wrist pulse 2600.0 µs is outside"), std::string::npos) << run.out;
  run = Tofarm("move --pulse knee=1500");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("unknown joint 'knee'"), std::string::npos) << run.out;
  run = Tofarm("home --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(YAML::Load(run.out)["moved"].as<bool>());
}

// The same commands on a serial port: the SSC-32 emulator on a pseudo-terminal.
TEST_F(MotionCommandTest, MoveHomeAndGotoDriveAnSsc32OnASerialPort) {
  control::PtyEmulator board;
  CommandRun run = Tofarm("move --port " + board.device() + " --pulse base=1600,shoulder=1400 --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("SSC-32 on " + board.device()), std::string::npos) << run.out;
  bool saw_move = false;
  board.With([&](control::Ssc32Emulator& e) {
    for (const std::string& line : e.lines()) saw_move = saw_move || line.find("#0P1600") != std::string::npos;
    EXPECT_NEAR(*e.PulseNow(0), 1600, 1e-9);
    EXPECT_NEAR(*e.PulseNow(1), 1400, 1e-9);
    EXPECT_TRUE(e.errors().empty());
  });
  EXPECT_TRUE(saw_move) << run.out;
  run = Tofarm("home --port " + board.device() + " --move-time-s 0.2");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  board.With([&](control::Ssc32Emulator& e) { EXPECT_NEAR(*e.PulseNow(0), 1500, 1e-9); });
  run = Tofarm("goto --port " + board.device() + " --calibration " + cal_.string() + " --move-time-s 0.1 --target-mm " +
               TargetArgs({1550, 1420, 1450, 1600, 1500}) + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node j = YAML::Load(run.out);
  EXPECT_TRUE(j["reachable"].as<bool>());
  EXPECT_NE(j["note"].as<std::string>().find("no camera"), std::string::npos) << run.out;
  EXPECT_EQ(j["moves"].as<int>(), 2);
  board.With([&](control::Ssc32Emulator& e) { EXPECT_NEAR(*e.PulseNow(0), j["pulse_us"]["base"].as<double>(), 1e-9); });
}

// A second program run on a board that is still driving the arm: its first move is timed
// (the driver asks QP first), and Ctrl-C in the middle of it stops every joint where it is.
TEST_F(MotionCommandTest, AfterARestartMovesAreTimedAndCtrlCStopsTheArm) {
  control::PtyEmulator board;
  CommandRun run = Tofarm("home --port " + board.device());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  std::size_t first_run_lines = 0;
  board.With([&](control::Ssc32Emulator& e) { first_run_lines = e.lines().size(); });
  const std::string out = (dir_ / "move.out").string();
  const pid_t pid = SpawnTofarm({"move", "--port", board.device(), "--pulse", "shoulder=1300", "--move-time-s", "4"}, out);
  ASSERT_GT(pid, 0);
  // Wait for the timed move to reach the board, then interrupt it half a second in.
  bool sent = false;
  for (int i = 0; i < 200 && !sent; ++i) {
    board.With([&](control::Ssc32Emulator& e) {
      for (std::size_t k = first_run_lines; k < e.lines().size(); ++k) {
        sent = sent || e.lines()[k].find("T4000") != std::string::npos;
      }
    });
    if (!sent) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ASSERT_TRUE(sent) << common::ReadFile(out);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ::kill(pid, SIGINT);
  EXPECT_EQ(FinishTofarm(pid), 130) << common::ReadFile(out);
  EXPECT_NE(common::ReadFile(out).find("interrupted"), std::string::npos) << common::ReadFile(out);
  // The process has exited, but the emulator's thread may still be reading its last bytes (on
  // a loaded machine): wait until the five stops have arrived, at most 5 s.
  for (int i = 0; i < 200; ++i) {
    int stops = 0;
    board.With([&](control::Ssc32Emulator& e) {
      for (std::size_t k = first_run_lines; k < e.lines().size(); ++k) stops += e.lines()[k].rfind("STOP", 0) == 0;
    });
    if (stops >= 5) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  board.With([&](control::Ssc32Emulator& e) {
    std::vector<std::string> second(e.lines().begin() + static_cast<long>(first_run_lines), e.lines().end());
    // The version, then every channel asked about, then one timed group move of all five: no
    // untimed jump.
    ASSERT_GE(second.size(), 7u);
    EXPECT_EQ(second[0], "VER");
    for (int c = 0; c < 5; ++c) EXPECT_EQ(second[1 + c], "QP" + std::to_string(c));
    std::set<std::string> stopped;
    int untimed = 0;
    for (const std::string& line : second) {
      if (line.rfind("STOP", 0) == 0) stopped.insert(line);
      untimed += line[0] == '#' && line.find('T') == std::string::npos;
    }
    EXPECT_EQ(stopped, (std::set<std::string>{"STOP0", "STOP1", "STOP2", "STOP3", "STOP4"}));
    EXPECT_EQ(untimed, 0);
    // Stopped part way, and held there after the move's time has passed.
    const double shoulder = *e.PulseNow(1);
    EXPECT_GT(shoulder, 1300);
    EXPECT_LT(shoulder, 1500);
  });
}

// `tofarm ssc32-emulator --link PATH` serves a board that `tofarm move --port PATH` drives.
TEST_F(MotionCommandTest, TheEmulatorCommandServesABoardUntilSigterm) {
  const fs::path link = dir_ / "ssc32";
  const std::string out = (dir_ / "emulator.out").string();
  const pid_t pid = SpawnTofarm({"ssc32-emulator", "--link", link.string()}, out);
  ASSERT_GT(pid, 0);
  for (int i = 0; i < 200 && !fs::is_symlink(link); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  ASSERT_TRUE(fs::is_symlink(link)) << common::ReadFile(out);
  CommandRun run = Tofarm("move --port " + link.string() + " --pulse base=1600 --json");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(YAML::Load(run.out)["moved"].as<bool>()) << run.out;
  run = Tofarm("move --port " + link.string() + " --pulse base=1400 --move-time-s 0.2 --json");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  ::kill(pid, SIGTERM);
  EXPECT_EQ(FinishTofarm(pid), 0) << common::ReadFile(out);
  const std::string printed = common::ReadFile(out);
  EXPECT_NE(printed.find("SSC-32 emulator on /dev/"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(fs::symlink_status(link))) << "the link is removed on exit";
  // A path that is a file is never replaced.
  std::ofstream(dir_ / "file") << "keep";
  run = Tofarm("ssc32-emulator --link " + (dir_ / "file").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("not a symbolic link"), std::string::npos) << run.out;
  EXPECT_EQ(common::ReadFile(dir_ / "file"), "keep");
}

TEST_F(MotionCommandTest, BadPortsSendNothing) {
  CommandRun run = Tofarm("move --port " + (dir_ / "nothing").string() + " --pulse base=1500");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("no such device"), std::string::npos) << run.out;
  const fs::path file = dir_ / "file";
  std::ofstream(file) << "not a port";
  run = Tofarm("move --port " + file.string() + " --pulse base=1500");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("not a serial device"), std::string::npos) << run.out;
  // A board that does not answer: only the version query reaches it.
  control::PtyEmulator board;
  board.SetMute(true);
  run = Tofarm("move --port " + board.device() + " --pulse base=1500");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("no SSC-32 answers"), std::string::npos) << run.out;
  board.With([&](control::Ssc32Emulator& e) {
    for (const std::string& line : e.lines()) EXPECT_EQ(line.find('#'), std::string::npos) << line;
  });
  // A refused pose never opens the port.
  board.SetMute(false);
  run = Tofarm("move --port " + board.device() + " --pulse elbow=600");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  board.With([&](control::Ssc32Emulator& e) { EXPECT_FALSE(e.PulseNow(2).has_value()); });
  run = Tofarm("move --port /dev/null --scene x.yaml --pulse base=1500");
  EXPECT_NE(run.exit_code, 0) << run.out;
}

}  // namespace
