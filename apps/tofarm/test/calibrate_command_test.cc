// `tofarm calibrate` end to end on the simulator: an accepted calibration that `fk` reads
// back, and a refused one that leaves an existing good file untouched.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/file_io.h"
#include "tofarm/control/ssc32_emulator.h"
#include "tofarm/report/html_report.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::FinishTofarm;
using tofarm::apps::testing::SpawnTofarm;
using tofarm::apps::testing::Tofarm;

class CalibrateCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test and process: ctest runs the tests of this fixture in parallel
    // processes, and two build trees' suites may run at once.
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("calibrate_command_test_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Starts `tofarm calibrate --quiet --record session ARGS` on the simulator and kills it
  // (SIGKILL: no chance to tidy up) once its manifest lists `captures` captures. Returns how
  // many it lists then.
  std::size_t KillAfterCaptures(const std::vector<std::string>& args, const fs::path& session, std::size_t captures) {
    std::vector<std::string> argv = {"calibrate", "--quiet", "--record", session.string(), "--out",
                                     (dir_ / "never.yaml").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const pid_t pid = SpawnTofarm(argv, (dir_ / "killed.out").string());
    if (pid <= 0) return 0;
    std::size_t listed = 0;
    for (int i = 0; i < 6000 && listed < captures; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      try {
        listed = YAML::LoadFile((session / "manifest.json").string())["captures"].size();
      } catch (const std::exception&) {  // not written yet
      }
    }
    ::kill(pid, SIGKILL);
    FinishTofarm(pid);
    return listed;
  }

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
  // evaluate --results writes what --json prints and still prints the text.
  const fs::path results = dir_ / "evaluation.json";
  const CommandRun text = Tofarm("evaluate --poses 3 --calibration " + out.string() + " --results " +
                                 results.string());
  EXPECT_EQ(text.exit_code, 0) << text.out;
  EXPECT_NE(text.out.find("tool centre point error in C over 3 random reachable poses"), std::string::npos)
      << text.out;
  const CommandRun json = Tofarm("evaluate --poses 3 --calibration " + out.string() + " --json");
  EXPECT_EQ(json.exit_code, 0) << json.out;
  EXPECT_EQ(tofarm::common::ReadFile(results), json.out);
}

// --predict-visibility: the default cell's plan keeps every disc in view, so the prediction
// leaves nothing out and says so; in JSON the list is there (empty).
TEST_F(CalibrateCommandTest, PredictVisibilityReportsWhatItLeftOut) {
  const fs::path out = dir_ / "calibration.yaml";
  const CommandRun run = Tofarm("calibrate --quiet --predict-visibility --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("predicted partly hidden by the arm's shape, left out: 0 target(s)"), std::string::npos)
      << run.out;
  const CommandRun json = Tofarm("calibrate --json --predict-visibility --out " + out.string());
  ASSERT_EQ(json.exit_code, 0) << json.out;
  EXPECT_NE(json.out.find("\"predicted_hidden\": []"), std::string::npos) << json.out;
  const CommandRun plain = Tofarm("calibrate --json --out " + out.string());
  EXPECT_EQ(plain.out.find("predicted_hidden"), std::string::npos) << plain.out;
}

// A session keeps --predict-visibility (invocation.predict_visibility and its shape, threshold
// and margin): its replay predicts as recorded, flag or not, and writes the recorded file byte
// for byte; the recorded margin is the one used (widened by hand, the replay leaves targets
// out). A session without the key (recorded before it was kept) replays as off, and asking a
// replay of it for the prediction is an error naming the conflict.
TEST_F(CalibrateCommandTest, PredictVisibilityIsRecordedAndReplayedByteForByte) {
  const fs::path session = dir_ / "session";
  const fs::path recorded = dir_ / "recorded.yaml", replayed = dir_ / "replayed.yaml";
  const std::string left_out = "predicted partly hidden by the arm's shape, left out:";
  CommandRun run = Tofarm("calibrate --quiet --seed 5 --predict-visibility --record " + session.string() + " --out " +
                          recorded.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node invocation = YAML::LoadFile((session / "manifest.json").string())["invocation"];
  EXPECT_EQ(invocation["predict_visibility"].as<std::string>(), "true");
  EXPECT_EQ(invocation["predict_visibility_shape"].as<std::string>(), "boxes");  // the default scene's arm
  EXPECT_EQ(invocation["min_predicted_visible"].as<std::string>(), "0.99");
  EXPECT_EQ(invocation["visibility_edge_margin_mm"].as<std::string>(), "1");
  for (const std::string flag : {"", " --predict-visibility"}) {
    run = Tofarm("calibrate --camera replay:" + session.string() + flag + " --out " + replayed.string());
    ASSERT_EQ(run.exit_code, 0) << flag << run.out;
    EXPECT_NE(run.out.find(left_out + " 0 target(s)"), std::string::npos) << flag << run.out;
    EXPECT_EQ(tofarm::common::ReadFile(replayed), tofarm::common::ReadFile(recorded)) << flag;
  }

  const std::string manifest = tofarm::common::ReadFile(session / "manifest.json");
  auto edited = [&](const std::string& from, const std::string& to) {
    EXPECT_TRUE(tofarm::apps::testing::WriteReplacing((session / "manifest.json").string(), manifest, from, to)) << from;
  };
  // The recorded margin decides: 30 mm around each disc reaches the links.
  edited("\"visibility_edge_margin_mm\": \"1\"", "\"visibility_edge_margin_mm\": \"30\"");
  run = Tofarm("calibrate --camera replay:" + session.string() + " --json --out " + (dir_ / "wide.yaml").string());
  const YAML::Node wide = YAML::Load(run.out);
  ASSERT_TRUE(wide["predicted_hidden"].IsSequence()) << run.out;
  EXPECT_GT(wide["predicted_hidden"].size(), 0u) << run.out;
  edited("\"visibility_edge_margin_mm\": \"1\"", "\"visibility_edge_margin_mm\": \"wide\"");
  run = Tofarm("calibrate --quiet --camera replay:" + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("invocation.visibility_edge_margin_mm: 'wide'"), std::string::npos) << run.out;

  // Recorded before the setting was kept: no key, no prediction.
  edited("\"predict_visibility\": \"true\"", "\"recorded_before\": \"true\"");
  run = Tofarm("calibrate --camera replay:" + session.string() + " --out " + replayed.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_EQ(run.out.find(left_out), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(replayed), tofarm::common::ReadFile(recorded));  // nothing was left out
  run = Tofarm("calibrate --quiet --predict-visibility --camera replay:" + session.string() + " --out " +
               (dir_ / "never.yaml").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("was recorded without it"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(dir_ / "never.yaml"));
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
  // The probe searched the base's whole range first, and the refusal says what to do.
  EXPECT_NE(run.out.find("no base pulse in the base servo's range [500, 2500] µs shows the targets"),
            std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("turn the arm on the table"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(out), good);
  // Nothing else (no temporary file) is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 2);
}

// calibrate --markerless: a missing or malformed prior is one clear line and exit 1, before
// the simulator or a board is opened; sessions are a usage error.
TEST_F(CalibrateCommandTest, MarkerlessBadPriorIsOneClearLine) {
  const fs::path out = dir_ / "calibration.yaml";
  CommandRun run = Tofarm("calibrate --quiet --markerless --out " + out.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("needs --prior-camera-mm and --prior-look-at-mm"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --markerless --prior-camera-mm 100 880 --prior-look-at-mm 100 0 100");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("--prior-camera-mm: At least 3 required but received 2"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --markerless --prior-camera-mm 100 880 200 --prior-look-at-mm 100 0 1e999");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("--prior-look-at-mm: '1e999' is not a finite number"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --markerless --prior-camera-mm 100 0 100 --prior-look-at-mm 100 0 100");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("at least 50 mm from --prior-camera-mm"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --markerless --record " + (dir_ / "s").string());
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_FALSE(fs::exists(out));
}

// calibrate --markerless --json --results: the disc-based run's JSON shape and results file
// (read back by the report's strict reader), with the shape fit's gates. The camera looks
// away from the arm, so the model is fitted to whatever lies where the prior puts the base and
// the gates refuse it fast (exit 3); the results file is written all the same and the JSON
// says why. One frame a pose, one ray a pixel: about 3 s.
TEST_F(CalibrateCommandTest, MarkerlessJsonAndResultsHaveTheDiscRunsShape) {
  const fs::path scene = dir_ / "away.yaml";
  std::ofstream(scene) << "camera:\n  position_mm: [100, 880, 250]\n  look_at_mm: [100, 1880, 250]\n"
                          "  integration_time_ms: 15\n  supersampling: 1\narm:\n  discs: false\n  shape: al5d\n";
  const fs::path out = dir_ / "calibration.yaml", results = dir_ / "results.json";
  const CommandRun run = Tofarm("calibrate --markerless --frames 1 --prior-camera-mm 120 860 200 --prior-look-at-mm "
                                "100 0 100 --json --scene " + scene.string() + " --results " + results.string() +
                                " --out " + out.string());
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_FALSE(fs::exists(out));
  const YAML::Node json = YAML::Load(run.out);  // JSON is YAML
  EXPECT_FALSE(json["accepted"].as<bool>()) << run.out;
  ASSERT_GT(json["refusals"].size(), 0u) << run.out;
  EXPECT_NE(json["refusals"][0].as<std::string>().find("over the gate"), std::string::npos) << run.out;
  EXPECT_TRUE(json["output"].IsNull());
  EXPECT_EQ(json["servos"].size(), 4u);
  for (const char* key : {"base_point_mm", "refinement", "validation", "range_error", "procedure", "markerless"}) {
    EXPECT_TRUE(json[key].IsDefined()) << key << " missing from " << run.out;
  }
  EXPECT_EQ(json["procedure"]["frames_per_capture"].as<int>(), 1);
  EXPECT_TRUE(json["markerless"]["start_yaw_deg"].IsDefined());

  ASSERT_TRUE(fs::exists(results));
  EXPECT_NO_THROW(tofarm::report::ReadCalibrationResults(results));  // the report's strict reader
  const YAML::Node read = YAML::LoadFile(results.string());
  EXPECT_FALSE(read["accepted"].as<bool>());
  EXPECT_EQ(read["method"].as<std::string>(), "markerless");
  EXPECT_EQ(read["R_CB"].size(), 3u);
  ASSERT_EQ(read["gates"].size(), 4u);
  EXPECT_EQ(read["gates"][0]["name"].as<std::string>(), "shape fit converged");
  int failed = 0;
  for (const YAML::Node& gate : read["gates"]) failed += gate["pass"].as<bool>() ? 0 : 1;
  EXPECT_EQ(failed, static_cast<int>(json["refusals"].size()));  // one refusal a failed gate
  EXPECT_EQ(read["sweeps"].size(), 0u);
  EXPECT_TRUE(read["base_axis"].IsNull());
  EXPECT_GT(read["poses"].size(), 10u);
  EXPECT_TRUE(read["capture"].IsMap());  // the base rotation's middle pose
}

// report --compare: a disc-based run (with its evaluation) beside a markerless one (refused
// fast: its camera looks away, as above), read strictly; a bad --compare file is one line,
// exit 1, and no page. About 5 s.
TEST_F(CalibrateCommandTest, ReportComparesADiscAndAMarkerlessRun) {
  const fs::path discs = dir_ / "discs.json", discs_cal = dir_ / "discs.yaml", evaluation = dir_ / "eval.json";
  ASSERT_EQ(Tofarm("calibrate --quiet --out " + discs_cal.string() + " --results " + discs.string()).exit_code, 0);
  ASSERT_EQ(Tofarm("evaluate --poses 3 --calibration " + discs_cal.string() + " --results " + evaluation.string())
                .exit_code,
            0);
  const fs::path scene = dir_ / "away.yaml", markerless = dir_ / "markerless.json";
  std::ofstream(scene) << "camera:\n  position_mm: [100, 880, 250]\n  look_at_mm: [100, 1880, 250]\n"
                          "  integration_time_ms: 15\n  supersampling: 1\narm:\n  discs: false\n  shape: al5d\n";
  ASSERT_EQ(Tofarm("calibrate --quiet --markerless --frames 1 --prior-camera-mm 120 860 200 --prior-look-at-mm 100 0 "
                   "100 --scene " + scene.string() + " --results " + markerless.string() + " --out " +
                   (dir_ / "never.yaml").string())
                .exit_code,
            3);
  const fs::path chart = dir_ / "chart.js", page = dir_ / "report.html";
  std::ofstream(chart) << "/* Chart stand-in */ var Chart = function () {};\n";
  const std::string report = "report --quiet --chart-js " + chart.string() + " --calibration " + discs.string() +
                             " --evaluation " + evaluation.string() + " --out " + page.string();
  CommandRun run = Tofarm(report + " --compare " + markerless.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const std::string html = tofarm::common::ReadFile(page);
  const auto at = html.find("\"comparison\":{\"a\":{\"name\":\"" + discs.string() + "\",\"method\":\"discs\"");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NE(html.find("\"b\":{\"name\":\"" + markerless.string() + "\",\"method\":\"markerless\"", at),
            std::string::npos);
  EXPECT_NE(html.find("\"accepted\":false", at), std::string::npos);  // the markerless run was refused
  EXPECT_EQ(html.find("\"rotation_difference_deg\":null", at), std::string::npos);  // both files hold R_CB
  EXPECT_NE(html.find("\"tcp_rms_difference_mm\":null", at), std::string::npos);  // no truth for b
  fs::remove(page);
  // Strict: an unknown key in the compared file.
  const fs::path bad = dir_ / "bad.json";
  std::string text = tofarm::common::ReadFile(markerless);
  text.insert(text.find('{') + 1, "\"extra\": 1,");
  std::ofstream(bad) << text;
  run = Tofarm(report + " --compare " + bad.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find(bad.string() + ": unknown key 'extra'"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(page));
  run = Tofarm(report + " --compare-evaluation " + evaluation.string());
  EXPECT_EQ(run.exit_code, 2) << run.out;  // needs --compare
  EXPECT_FALSE(fs::exists(page));
}

// calibrate --both: the disc-based run, then the markerless one, each with its own files. The
// camera looks away (fast: both are refused, exit 3, no calibration written, both results
// files written); what both need is checked before the first move.
TEST_F(CalibrateCommandTest, BothRunsTheDiscAndTheMarkerlessCalibration) {
  const fs::path scene = dir_ / "away.yaml";
  std::ofstream(scene) << "camera:\n  position_mm: [100, 880, 250]\n  look_at_mm: [100, 1880, 250]\n"
                          "  integration_time_ms: 15\n  supersampling: 1\n";
  const fs::path out = dir_ / "discs.yaml", results = dir_ / "discs.json";
  const fs::path ml_out = dir_ / "ml.yaml", ml_results = dir_ / "ml.json";
  const std::string files = " --out " + out.string() + " --results " + results.string() + " --markerless-out " +
                            ml_out.string() + " --markerless-results " + ml_results.string();
  const std::string prior = " --prior-camera-mm 120 860 200 --prior-look-at-mm 100 0 100";
  // --predict-visibility goes to the disc-based run alone.
  CommandRun run =
      Tofarm("calibrate --quiet --both --predict-visibility --frames 1 --scene " + scene.string() + prior + files);
  EXPECT_EQ(run.exit_code, 3) << run.out;
  const std::string left_out = "predicted partly hidden by the arm's shape, left out:";
  ASSERT_NE(run.out.find(left_out), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find(left_out, run.out.find(left_out) + 1), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(ml_out));
  ASSERT_TRUE(fs::exists(results));
  ASSERT_TRUE(fs::exists(ml_results));
  EXPECT_EQ(YAML::LoadFile(results.string())["method"].as<std::string>(), "discs");
  EXPECT_EQ(YAML::LoadFile(ml_results.string())["method"].as<std::string>(), "markerless");
  EXPECT_NE(run.out.find("compare them: tofarm report --calibration " + results.string() + " --compare " +
                         ml_results.string()),
            std::string::npos)
      << run.out;
  fs::remove(results);
  fs::remove(ml_results);
  // Checked first: nothing runs, nothing is written.
  run = Tofarm("calibrate --quiet --both --scene " + scene.string() + files);
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("--both needs --prior-camera-mm"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --both --scene " + scene.string() + prior + " --out " + out.string() +
               " --markerless-out " + out.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("must differ from --out"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(results));
  EXPECT_EQ(Tofarm("calibrate --quiet --both --json" + prior).exit_code, 2);
  EXPECT_EQ(Tofarm("calibrate --quiet --markerless-out x.yaml").exit_code, 2);  // needs --both
}

// On a real board the calibration needs a camera that sees the real arm: without one it is
// refused before the port is opened; a live camera that cannot be opened (the library
// missing, no camera) is reported before anything reaches the board; a replay folder that
// holds no session is named.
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
  EXPECT_NE(run.out.find("no manifest.json"), std::string::npos) << run.out;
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
  // The log (not a terminal) says when the first pose is captured ("calibrate: probe (step 1
  // of ..."); then the board has its next move before the interrupt.
  bool captured = false;
  for (int i = 0; i < 1200 && !captured; ++i) {  // up to 30 s: each move takes 1 s of real time
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    captured = tofarm::common::ReadFile(log).find("probe (step 1 of") != std::string::npos;
    if (captured) {
      int timed = 0;
      board.With([&](tofarm::control::Ssc32Emulator& e) {
        for (const std::string& line : e.lines()) timed += line[0] == '#' && line.find('T') != std::string::npos;
      });
      captured = timed >= 3;
    }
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
    captured = tofarm::common::ReadFile(log).find("probe (step 1 of") != std::string::npos;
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

// --record S, then --camera replay:S (no arm, no camera): the same calibration file, byte for
// byte. A folder that holds something is never recorded into.
TEST_F(CalibrateCommandTest, RecordThenReplayWritesTheSameFileByteForByte) {
  const fs::path session = dir_ / "session";
  const fs::path recorded = dir_ / "recorded.yaml", replayed = dir_ / "replayed.yaml";
  CommandRun run = Tofarm("calibrate --quiet --seed 5 --record " + session.string() + " --out " + recorded.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  run = Tofarm("calibrate --camera replay:" + session.string() + " --out " + replayed.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("calibration accepted"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(replayed), tofarm::common::ReadFile(recorded));
  const YAML::Node manifest = YAML::LoadFile((session / "manifest.json").string());
  EXPECT_EQ(manifest["format"].as<std::string>(), "tofarm-session/1");
  EXPECT_TRUE(manifest["finished"].as<bool>());
  EXPECT_EQ(manifest["camera"]["spec"].as<std::string>(), "sim");
  EXPECT_EQ(manifest["invocation"]["seed"].as<std::string>(), "5");
  EXPECT_GT(manifest["captures"].size(), 30u);
  EXPECT_GT(manifest["commands"].size(), manifest["captures"].size());
  EXPECT_TRUE(fs::exists(session / "captures/0001/z_std.npy"));
  // The session is not overwritten, and nothing in it changes.
  const std::string before = tofarm::common::ReadFile(session / "manifest.json");
  run = Tofarm("calibrate --quiet --record " + session.string() + " --out " + (dir_ / "again.yaml").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("it holds a session: continue it with --resume"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(session / "manifest.json"), before);
  // A replay takes its arm and camera from the session.
  run = Tofarm("calibrate --quiet --camera replay:" + session.string() + " --seed 3");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("no --port, --scene, --arm, --seed or --record"), std::string::npos) << run.out;
}

// --plan designed: recorded with its plan, replayed under it byte for byte; the same captures
// under the other plan are refused (another plan identity); an unknown plan is a usage error.
TEST_F(CalibrateCommandTest, TheDesignedPlanRecordsAndReplaysUnderItsOwnPlan) {
  const fs::path session = dir_ / "session";
  const fs::path recorded = dir_ / "recorded.yaml", replayed = dir_ / "replayed.yaml";
  CommandRun run = Tofarm("calibrate --quiet --plan designed --record " + session.string() + " --out " +
                          recorded.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node manifest = YAML::LoadFile((session / "manifest.json").string());
  EXPECT_EQ(manifest["invocation"]["plan"].as<std::string>(), "designed");
  EXPECT_LT(manifest["captures"].size(), 47u);  // the paper plan's 5 + 34 + 8
  run = Tofarm("calibrate --camera replay:" + session.string() + " --out " + replayed.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(replayed), tofarm::common::ReadFile(recorded));
  std::string text = tofarm::common::ReadFile(session / "manifest.json");
  const std::size_t at = text.find("\"designed\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "\"paper\"");
  {
    std::ofstream(session / "manifest.json") << text;
  }
  run = Tofarm("calibrate --camera replay:" + session.string() + " --out " + (dir_ / "other.yaml").string());
  EXPECT_NE(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("another calibration plan"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --plan best");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("--plan"), std::string::npos) << run.out;
}

// A calibration killed in the middle of its captures (SIGKILL: no chance to tidy up) and
// resumed ends with the uninterrupted run's calibration; only the `created` line (the time of
// the last capture) differs.
TEST_F(CalibrateCommandTest, AKilledCalibrationResumesToTheUninterruptedOne) {
  const fs::path straight = dir_ / "straight.yaml";
  CommandRun run = Tofarm("calibrate --quiet --seed 8 --record " + (dir_ / "straight").string() + " --out " +
                          straight.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const fs::path session = dir_ / "killed";
  ASSERT_GE(KillAfterCaptures({"--seed", "8"}, session, 12), 12u);
  const fs::path resumed = dir_ / "resumed.yaml";
  run = Tofarm("calibrate --resume " + session.string() + " --out " + resumed.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  auto without_created = [](std::string text) {
    const std::size_t at = text.find("\ncreated:");
    return at == std::string::npos ? text : text.erase(at, text.find('\n', at + 1) - at);
  };
  EXPECT_EQ(without_created(tofarm::common::ReadFile(resumed)), without_created(tofarm::common::ReadFile(straight)));
  const YAML::Node manifest = YAML::LoadFile((session / "manifest.json").string());
  EXPECT_EQ(manifest["captures"].size(), YAML::LoadFile((dir_ / "straight/manifest.json").string())["captures"].size());
  EXPECT_EQ(manifest["runs"].size(), 2u);
  // Finished now: a second resume is refused, and a replay gives the resumed file.
  run = Tofarm("calibrate --resume " + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("finished already"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --camera replay:" + session.string() + " --out " + (dir_ / "replayed.yaml").string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(dir_ / "replayed.yaml"), tofarm::common::ReadFile(resumed));
}

// A calibration with --predict-visibility killed after its probe and resumed (without the
// flag) keeps predicting: the resumed run says what it left out and a replay of the finished
// session writes the same file.
TEST_F(CalibrateCommandTest, AResumedCalibrationKeepsThePrediction) {
  const fs::path session = dir_ / "killed";
  ASSERT_GE(KillAfterCaptures({"--seed", "8", "--predict-visibility"}, session, 12), 12u);
  const fs::path resumed = dir_ / "resumed.yaml";
  CommandRun run = Tofarm("calibrate --resume " + session.string() + " --out " + resumed.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("predicted partly hidden by the arm's shape, left out: 0 target(s)"), std::string::npos)
      << run.out;
  const YAML::Node manifest = YAML::LoadFile((session / "manifest.json").string());
  EXPECT_EQ(manifest["invocation"]["predict_visibility"].as<std::string>(), "true");
  EXPECT_EQ(manifest["runs"].size(), 2u);
  run = Tofarm("calibrate --camera replay:" + session.string() + " --out " + (dir_ / "replayed.yaml").string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("left out: 0 target(s)"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(dir_ / "replayed.yaml"), tofarm::common::ReadFile(resumed));
}

// Bad session folders: one line naming what is wrong, a non-zero exit, nothing changed.
TEST_F(CalibrateCommandTest, BadSessionsAreNamedAndLeftAsTheyWere) {
  CommandRun run = Tofarm("calibrate --resume " + (dir_ / "missing").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("missing: no such folder"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
  run = Tofarm("calibrate --resume " + dir_.string() + " --camera sim");
  EXPECT_EQ(run.exit_code, 2) << run.out;
  EXPECT_NE(run.out.find("excludes"), std::string::npos) << run.out;

  // A session killed after a few captures: its replay runs out and says how to continue.
  const fs::path session = dir_ / "session";
  ASSERT_GE(KillAfterCaptures({}, session, 3), 3u);
  // Recorded without --predict-visibility: a resume does not add it.
  run = Tofarm("calibrate --resume " + session.string() + " --predict-visibility");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("was recorded without it"), std::string::npos) << run.out;
  run = Tofarm("calibrate --quiet --camera replay:" + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("the session holds only"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("continue it with tofarm calibrate --resume " + session.string()), std::string::npos) << run.out;

  // Another plan.
  std::string text = tofarm::common::ReadFile(session / "manifest.json");
  const std::size_t plan = text.find("plan_id");
  ASSERT_NE(plan, std::string::npos);
  std::string other = text;
  other.replace(text.find('"', plan + 9) + 1, 16, "0000000000000000");
  std::ofstream(session / "manifest.json") << other;
  run = Tofarm("calibrate --resume " + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("another calibration plan"), std::string::npos) << run.out;

  // A corrupt manifest.
  std::ofstream(session / "manifest.json") << text.substr(0, text.size() / 2);
  run = Tofarm("calibrate --resume " + session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("manifest.json"), std::string::npos) << run.out;
  EXPECT_EQ(tofarm::common::ReadFile(session / "manifest.json"), text.substr(0, text.size() / 2));
  EXPECT_TRUE(fs::exists(session / "captures/0003/z.npy"));
}

// The live path recorded: the emulator on a pseudo-terminal and the fake libmesasr; Ctrl-C
// after a few poses leaves a session with its captures, its commands and the camera's
// settings, and says how to continue it.
TEST_F(CalibrateCommandTest, ALiveCalibrationIsRecordedUntilCtrlC) {
  tofarm::control::PtyEmulator board;
  const fs::path session = dir_ / "live";
  const std::string log = (dir_ / "calibrate.out").string();
  const pid_t pid = SpawnTofarm({"calibrate", "--port", board.device(), "--camera", "sr4000:usb", "--mesasr-library",
                                 FAKE_MESASR_PATH, "--integration-time-ms", "5", "--record", session.string(), "--out",
                                 (dir_ / "calibration.yaml").string()},
                                log);
  ASSERT_GT(pid, 0);
  bool captured = false;
  for (int i = 0; i < 1200 && !captured; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    // Two captures in the session's manifest (replaced atomically after each capture).
    try {
      captured = fs::exists(session / "manifest.json") &&
                 YAML::LoadFile((session / "manifest.json").string())["captures"].size() >= 2;
    } catch (const std::exception&) {
      captured = false;
    }
  }
  ASSERT_TRUE(captured) << tofarm::common::ReadFile(log);
  ::kill(pid, SIGINT);
  EXPECT_EQ(FinishTofarm(pid), 130) << tofarm::common::ReadFile(log);
  EXPECT_NE(tofarm::common::ReadFile(log).find("tofarm calibrate --resume " + session.string()), std::string::npos)
      << tofarm::common::ReadFile(log);
  const YAML::Node m = YAML::LoadFile((session / "manifest.json").string());
  EXPECT_FALSE(m["finished"].as<bool>());
  EXPECT_EQ(m["camera"]["spec"].as<std::string>(), "sr4000:usb");
  EXPECT_EQ(m["camera"]["settings"]["integration_time_ms"].as<double>(), 5);
  EXPECT_EQ(m["invocation"]["port"].as<std::string>(), board.device());
  EXPECT_GE(m["captures"].size(), 2u);
  EXPECT_NE(m["runs"][0]["end"].as<std::string>().find("interrupted"), std::string::npos);
  ASSERT_GE(m["commands"].size(), 4u);
  EXPECT_EQ(m["commands"][0]["channels"].size(), 5u);
  EXPECT_EQ(m["commands"][0]["pulse_us"][0].as<double>(), 1500 - 450 - 40);  // the first probe pose's approach
  EXPECT_TRUE(fs::exists(session / "captures/0001/amplitude.npy"));
  EXPECT_TRUE(fs::exists(session / "captures/0001/z_std.npy"));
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
