// `tofarm calibrate` end to end on the simulator: an accepted calibration that `fk` reads
// back, and a refused one that leaves an existing good file untouched.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/file_io.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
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

}  // namespace
