// `tofarm calibrate` end to end on the simulator: an accepted calibration that `fk` reads
// back, and a refused one that leaves an existing good file untouched.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <thread>
#include <fstream>
#include <memory>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/file_io.h"
#include "tofarm/control/ssc32_emulator.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::FinishTofarm;
using tofarm::apps::testing::SpawnTofarm;
using tofarm::apps::testing::Tofarm;

class CalibrateCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the tests of this fixture in parallel processes.
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("calibrate_command_test_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CalibrateCommandTest, AcceptedCalibrationIsWrittenAndReadByFk) {
  const fs::path out = dir_ / "calibration.yaml";
  const CommandRun run = Tofarm("calibrate --quiet --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  ASSERT_TRUE(fs::exists(out));
  const tofarm::calib::Calibration c = tofarm::calib::LoadCalibration(out);
  EXPECT_LT(c.validation_rms_mm, 1.0);
  EXPECT_TRUE(c.servos[0].calibrated);
  const CommandRun fk = Tofarm("fk --calibration " + out.string() +
                               " --pulse base=1500,shoulder=1500,elbow=1500,wrist=1500 "
                               "--frame camera --json");
  EXPECT_EQ(fk.exit_code, 0) << fk.out;
  EXPECT_NE(fk.out.find("\"frame\": \"camera\""), std::string::npos) << fk.out;
}

TEST_F(CalibrateCommandTest, RefusedCalibrationExitsThreeAndKeepsTheOldFile) {
  // The camera looks away from the arm: no target is ever seen.
  const fs::path scene = dir_ / "away.yaml";
  std::ofstream(scene) << "camera:\n  position_mm: [100, 880, 250]\n  look_at_mm: [100, 1880, 250]\n";
  const fs::path out = dir_ / "calibration.yaml";
  const std::string good = "a good calibration, not to be overwritten\n";
  std::ofstream(out) << good;
  const CommandRun run = Tofarm("calibrate --quiet --scene " + scene.string() + " --out " +
                                out.string());
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("REFUSED"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(out), good);
  // Nothing else (no temporary file) is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 2);
}

// On a real board the calibration needs a camera that sees the real arm: without one it is
// refused before the port is opened; a live camera that cannot be opened (the library
// missing, no camera) is reported before anything reaches the board; replay is not there yet.
TEST_F(CalibrateCommandTest, PortWithoutAWorkingLiveCameraIsRefusedAndNothingIsSent) {
  tofarm::control::PtyEmulator board;
  const fs::path out = dir_ / "calibration.yaml";
  CommandRun run = Tofarm("calibrate --quiet --port " + board.device() + " --out " + out.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("calibrate --port needs a camera: --camera sr4000:"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --port " + board.device() + " --camera sr4000:eth:192.168.1.42 --mesasr-library " +
               (dir_ / "libmesasr.so").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("cannot load Mesa's libmesasr"), std::string::npos) << run.out;
  run = Tofarm("FAKE_MESASR=no-camera " TOFARM_BINARY " calibrate --quiet --port " + board.device() +
                   " --camera sr4000:usb:00-00-40-00-00-2F --mesasr-library " FAKE_MESASR_PATH,
               /*prefix_binary=*/false);
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("no camera found on USB with serial 0x4000002f"), std::string::npos) << run.out;
  board.With([](tofarm::control::Ssc32Emulator& e) { EXPECT_TRUE(e.lines().empty()); });
  EXPECT_FALSE(fs::exists(out));
  run = Tofarm("calibrate --quiet --camera sr4000:usb --mesasr-library " FAKE_MESASR_PATH);
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("needs the real arm it sees: --port"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --camera replay:" + dir_.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("replay"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --port " + board.device() + " --scene x.yaml");
  EXPECT_EQ(run.exit_code, 2) << run.out;
}

// The whole real-hardware path: the SSC-32 emulator on a pseudo-terminal and the fake
// libmesasr through dlopen. The fake sees a wall, not the arm, and a full run takes minutes
// of real 1 s moves, so the test lets it capture a few poses, interrupts it like Ctrl-C and
// checks what reached the board.
TEST_F(CalibrateCommandTest, CalibrateDrivesABoardAndALiveCameraAndCtrlCStopsIt) {
  tofarm::control::PtyEmulator board;
  const std::string log = (dir_ / "calibrate.out").string();
  const pid_t pid = SpawnTofarm({"calibrate", "--port", board.device(), "--camera", "sr4000:usb", "--mesasr-library",
                                 FAKE_MESASR_PATH, "--out", (dir_ / "calibration.yaml").string()},
                                log);
  ASSERT_GT(pid, 0);
  bool captured = false;
  for (int i = 0; i < 1200 && !captured; ++i) {  // up to 30 s: each move takes 1 s of real time
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    captured = tofarm::common::ReadFile(log).find("pose 2/") != std::string::npos;
  }
  ASSERT_TRUE(captured) << tofarm::common::ReadFile(log);
  ::kill(pid, SIGINT);
  EXPECT_EQ(FinishTofarm(pid), 130) << tofarm::common::ReadFile(log);
  EXPECT_NE(tofarm::common::ReadFile(log).find("interrupted"), std::string::npos) << tofarm::common::ReadFile(log);
  EXPECT_FALSE(fs::exists(dir_ / "calibration.yaml"));
  board.With([](tofarm::control::Ssc32Emulator& e) {
    int timed = 0, stops = 0;
    for (const std::string& line : e.lines()) {
      timed += line[0] == '#' && line.find('T') != std::string::npos;
      stops += line.rfind("STOP", 0) == 0;
    }
    EXPECT_GE(timed, 2);
    EXPECT_GE(stops, 5);
    EXPECT_TRUE(e.errors().empty());
  });
}

// Board faults mid-run (issue #15): the board stops answering, answers garbage, or its port
// disappears after the run has captured a pose. Each run exits 1 with the reason, STOP goes
// to the board where it still listens, and no calibration is written.
enum class BoardFault { kMute, kGarbage, kGone };

void RunWithBoardFault(const fs::path& dir, BoardFault fault, const std::string& reason) {
  auto board = std::make_unique<tofarm::control::PtyEmulator>();
  const std::string log = (dir / "calibrate.out").string();
  const fs::path out = dir / "calibration.yaml";
  const pid_t pid = SpawnTofarm({"calibrate", "--port", board->device(), "--camera", "sr4000:usb",
                                 "--mesasr-library", FAKE_MESASR_PATH, "--out", out.string()},
                                log);
  ASSERT_GT(pid, 0);
  bool captured = false;
  for (int i = 0; i < 1200 && !captured; ++i) {  // up to 30 s: each move takes 1 s
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    captured = tofarm::common::ReadFile(log).find("pose 1/") != std::string::npos;
  }
  ASSERT_TRUE(captured) << tofarm::common::ReadFile(log);
  std::size_t lines_before = 0;
  board->With([&](tofarm::control::Ssc32Emulator& e) { lines_before = e.lines().size(); });
  if (fault == BoardFault::kMute) board->SetMute(true);
  if (fault == BoardFault::kGarbage) board->SetGarbage(true);
  if (fault == BoardFault::kGone) board.reset();
  const int code = FinishTofarm(pid);  // the move's 10 s time-out at most
  const std::string output = tofarm::common::ReadFile(log);
  EXPECT_EQ(code, 1) << output;
  // A port that disappears fails the next read ("hung up") or the next write, whichever the
  // driver does first.
  const bool gone_on_write = fault == BoardFault::kGone &&
                             output.find(": write failed (Input/output error)") != std::string::npos;
  EXPECT_TRUE(gone_on_write || output.find(reason) != std::string::npos) << output;
  EXPECT_FALSE(fs::exists(out));
  if (board) {
    // The last bytes may still be on their way through the pseudo-terminal: wait up to 2 s.
    int stops = 0;
    for (int i = 0; i < 100 && stops < 5; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      board->With([&](tofarm::control::Ssc32Emulator& e) {
        stops = 0;
        for (std::size_t k = lines_before; k < e.lines().size(); ++k) {
          stops += e.lines()[k].rfind("STOP", 0) == 0;
        }
      });
    }
    EXPECT_GE(stops, 5) << "every joint stopped after the fault";
  }
}

TEST_F(CalibrateCommandTest, BoardThatStopsAnsweringStopsTheRun) {
  RunWithBoardFault(dir_, BoardFault::kMute, "did not finish its move");
}

TEST_F(CalibrateCommandTest, BoardAnsweringGarbageStopsTheRun) {
  RunWithBoardFault(dir_, BoardFault::kGarbage, "did not finish its move");
}

TEST_F(CalibrateCommandTest, BoardWhosePortDisappearsStopsTheRun) {
  RunWithBoardFault(dir_, BoardFault::kGone, "hung up");
}

TEST_F(CalibrateCommandTest, BadCameraValuesAreUsageErrorsThatSayWhatWasExpected) {
  const struct {
    const char* value;
    const char* message;
  } cases[] = {
      {"kinect", "expected sim, sr4000:eth:ADDRESS, sr4000:usb[:SERIAL] or replay:DIR"},
      {"sr4000:eth:camera.local", "not a dotted IPv4 address"},
      {"sr4000:eth:", "not a dotted IPv4 address"},
      {"sr4000:usb:12G4", "not hexadecimal"},
      {"sr4000:usb:123456789", "at most 8 significant hex digits"},
      {"sr4000", "sr4000:eth:ADDRESS or sr4000:usb[:SERIAL]"},
      {"replay:", "session folder"},
  };
  for (const auto& c : cases) {
    const CommandRun run = Tofarm(std::string("calibrate --quiet --camera '") + c.value + "'");
    EXPECT_EQ(run.exit_code, 2) << c.value << ": " << run.out;
    EXPECT_NE(run.out.find(c.message), std::string::npos) << c.value << ": " << run.out;
  }
}

}  // namespace
