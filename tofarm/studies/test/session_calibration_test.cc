// Record → replay gives the recorded calibration file byte for byte; a calibration
// interrupted anywhere (a camera time-out between captures, a serial disconnect in the middle
// of a pose, twice) and resumed in a new simulator takes only the captures it lacked and ends
// with the uninterrupted run's calibration and captures.
#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/session_calibration.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/sanitized_build.h"
#include "tofarm/session/playback.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::studies {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kSeed = 11;

fs::path Temp(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("tofarm_session_calibration_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

sim::Scene Scene() {
  sim::Scene scene = sim::DefaultScene();
  scene.seed = kSeed;
  return scene;
}

session::Manifest Header(sim::Simulation& simulation) {
  session::Manifest m = calib::CalibrationHeader(arm::Al5dPreset(), {}, simulation.camera().model());
  m.source = "simulator: embedded default scene, seed " + std::to_string(kSeed);
  m.camera_spec = "sim";
  m.arm_description = "AL5D preset";
  return m;
}

std::string CalibrationFile(const calib::CalibrationRun& run, const std::string& name) {
  EXPECT_TRUE(run.estimate.accepted);
  const fs::path path = Temp(name + ".yaml");
  calib::SaveCalibration(run.estimate.calibration, path);
  const std::string text = common::ReadFile(path);
  fs::remove(path);
  return text;
}

// The file without its `created` line (the wall-clock time of the session's last capture).
std::string WithoutCreated(std::string text) {
  const std::size_t at = text.find("\ncreated:");
  if (at == std::string::npos) return text;
  return text.erase(at, text.find('\n', at + 1) - at);
}

// A camera that times out once it has taken `limit` captures; counts what it took.
class FailingCamera final : public tof::Camera {
 public:
  FailingCamera(tof::Camera& inner, int limit) : inner_(inner), limit_(limit) {}
  const tof::CameraModel& model() const override { return inner_.model(); }
  tof::Frame Capture() override { return CaptureAveraged(1); }
  tof::Frame CaptureAveraged(int n) override {
    if (taken == limit_) throw std::runtime_error("camera: acquire timed out (injected)");
    ++taken;
    return inner_.CaptureAveraged(n);
  }
  int taken = 0;

 private:
  tof::Camera& inner_;
  int limit_;
};

// A controller whose link goes down at its `limit`+1-th move.
class FailingController final : public control::ServoController {
 public:
  FailingController(control::ServoController& inner, int limit) : inner_(inner), limit_(limit) {}
  void Move(const std::vector<control::ChannelPulse>& p, double t) override {
    if (moves == limit_) throw std::runtime_error("serial: the device disconnected (injected)");
    ++moves;
    inner_.Move(p, t);
  }
  void Stop(const std::vector<int>& c) override { inner_.Stop(c); }
  bool WaitUntilDone(double t) override { return inner_.WaitUntilDone(t); }
  void Sleep(double d) override { inner_.Sleep(d); }
  double Now() const override { return inner_.Now(); }
  int moves = 0;

 private:
  control::ServoController& inner_;
  int limit_;
};

constexpr int kNever = 1 << 30;

// Records a calibration into `dir`, failing after `captures` captures or `moves` moves.
// Returns the calibration file, or "" when it was interrupted.
std::string Record(const fs::path& dir, int captures = kNever, int moves = kNever) {
  sim::Simulation simulation(Scene());
  FailingCamera camera(simulation.camera(), captures);
  FailingController controller(simulation.controller(), moves);
  auto writer = session::SessionWriter::Create(dir, Header(simulation));
  try {
    const calib::CalibrationRun run = calib::CalibrateRecorded(*writer, controller, camera, arm::Al5dPreset(), {}, {},
                                                               {}, SeedByCaptureNumber(simulation, kSeed));
    return CalibrationFile(run, "recorded");
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("injected"), std::string::npos) << e.what();
    return "";
  }
}

// Resumes `dir` in a new simulator; `taken` is set to the captures the live camera took.
std::string Resume(const fs::path& dir, int& taken, int captures = kNever) {
  sim::Simulation simulation(Scene());
  FailingCamera camera(simulation.camera(), captures);
  taken = 0;
  try {
    const calib::CalibrationRun run = calib::CalibrateResumed(dir, simulation.controller(), camera, {}, {}, {},
                                                              SeedByCaptureNumber(simulation, kSeed));
    taken = camera.taken;
    return CalibrationFile(run, "resumed");
  } catch (const std::runtime_error& e) {
    taken = camera.taken;
    EXPECT_NE(std::string(e.what()).find("injected"), std::string::npos) << e.what();
    return "";
  }
}

class SessionCalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    straight_dir_ = new fs::path(Temp("straight"));
    straight_ = new std::string(Record(*straight_dir_));
    captures_ = static_cast<int>(session::ReadManifest(*straight_dir_).captures.size());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*straight_dir_);
    delete straight_dir_;
    delete straight_;
  }

  // Every capture of `dir` holds the same bytes as the uninterrupted session's.
  static void ExpectSameCaptures(const fs::path& dir) {
    const session::Manifest a = session::ReadManifest(*straight_dir_);
    const session::Manifest b = session::ReadManifest(dir);
    ASSERT_EQ(b.captures.size(), a.captures.size());
    for (std::size_t k = 0; k < a.captures.size(); ++k) {
      ASSERT_EQ(b.captures[k].images, a.captures[k].images);
      for (const std::string& image : a.captures[k].images) {
        ASSERT_EQ(common::ReadFile(dir / b.captures[k].folder / (image + ".npy")),
                  common::ReadFile(*straight_dir_ / a.captures[k].folder / (image + ".npy")))
            << "capture " << k + 1 << " " << image;
      }
    }
    ASSERT_EQ(b.commands.size(), a.commands.size());
    for (std::size_t i = 0; i < a.commands.size(); ++i) {
      EXPECT_EQ(b.commands[i].pulse_us, a.commands[i].pulse_us) << "command " << i + 1;
      EXPECT_EQ(b.commands[i].after_capture, a.commands[i].after_capture) << "command " << i + 1;
    }
    EXPECT_TRUE(b.finished);
  }

  static fs::path* straight_dir_;
  static std::string* straight_;
  static int captures_;
};
fs::path* SessionCalibrationTest::straight_dir_ = nullptr;
std::string* SessionCalibrationTest::straight_ = nullptr;
int SessionCalibrationTest::captures_ = 0;

TEST_F(SessionCalibrationTest, ReplayWritesTheRecordedCalibrationByteForByte) {
  ASSERT_FALSE(straight_->empty());
  ASSERT_GT(captures_, 30);
  const calib::CalibrationRun replayed = calib::CalibrateReplayed(*straight_dir_);
  EXPECT_EQ(CalibrationFile(replayed, "replayed"), *straight_);
}

// The session notes the rim background its captures were found with; a replay finds them so
// again. A session without the note (recorded before it was kept) replays with the one level
// of then, which finds other positions; a note that is not true or false is refused naming it.
TEST_F(SessionCalibrationTest, ReplayFindsTheTargetsWithTheRecordedRimBackground) {
  ASSERT_FALSE(straight_->empty());
  EXPECT_EQ(session::ReadManifest(*straight_dir_).Noted("two_surface_background"), "true");
  const fs::path dir = Temp("rim");
  fs::copy(*straight_dir_, dir, fs::copy_options::recursive);
  const std::string manifest = common::ReadFile(dir / "manifest.json");
  const std::string key = "\"two_surface_background\"";
  const std::size_t at = manifest.find(key);
  ASSERT_NE(at, std::string::npos) << manifest;
  auto rewritten = [&](const std::string& replacement) {
    std::string m = manifest;
    const std::size_t end = m.find('"', m.find('"', at + key.size()) + 1);  // the value's closing quote
    m.replace(at, end + 1 - at, replacement);
    std::ofstream(dir / "manifest.json", std::ios::binary) << m;
  };
  rewritten(key + ": \"maybe\"");
  try {
    calib::CalibrateReplayed(dir);
    ADD_FAILURE() << "a note that is not true or false was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("invocation.two_surface_background: 'maybe' is not true or false"),
              std::string::npos) << e.what();
  }
  rewritten("\"an_older_key\": \"x\"");
  const calib::CalibrationRun one_level = calib::CalibrateReplayed(dir);
  EXPECT_NE(CalibrationFile(one_level, "replayed"), *straight_);
  fs::remove_all(dir);
}

TEST_F(SessionCalibrationTest, ResumedAfterACameraTimeOutEqualsTheUninterruptedRun) {
  // In the probe, just after it (the plan is re-centred from the probe's captures), in the
  // base rotation, in a sweep, and three captures before the end. The camera stays dead: the
  // procedure tries each pose twice and stops the run after kMaxCameraFailuresInARow poses
  // (a camera that fails only at the last poses skips them and finishes).
  // The sanitizer tree takes two of them (the same code, a fifth of the time).
  const int last = captures_ - calib::kMaxCameraFailuresInARow;
  const std::vector<int> points =
      common::kSanitizedBuild ? std::vector<int>{5, last} : std::vector<int>{1, 5, 9, 30, last};
  for (const int k : points) {
    SCOPED_TRACE("interrupted after capture " + std::to_string(k));
    const fs::path dir = Temp("camera_" + std::to_string(k));
    ASSERT_EQ(Record(dir, k), "");
    const session::Manifest interrupted = session::ReadManifest(dir);
    EXPECT_EQ(static_cast<int>(interrupted.captures.size()), k);
    EXPECT_FALSE(interrupted.finished);
    EXPECT_NE(interrupted.runs.back().end.find("interrupted: calibration stopped"), std::string::npos)
        << interrupted.runs.back().end;
    EXPECT_NE(interrupted.runs.back().end.find("camera: acquire timed out"), std::string::npos)
        << interrupted.runs.back().end;
    int taken = 0;
    const std::string resumed = Resume(dir, taken);
    EXPECT_EQ(taken, captures_ - k);  // nothing taken twice
    EXPECT_EQ(WithoutCreated(resumed), WithoutCreated(*straight_));
    ExpectSameCaptures(dir);
    fs::remove_all(dir);
  }
}

TEST_F(SessionCalibrationTest, ResumedAfterADisconnectInAPoseAndASecondInterruptionEqualsTheUninterruptedRun) {
  const fs::path dir = Temp("disconnect");
  // The 24th move is a pose's second (the overshoot came first): the link fails mid-pose.
  ASSERT_EQ(Record(dir, kNever, 23), "");
  const int first = static_cast<int>(session::ReadManifest(dir).captures.size());
  EXPECT_EQ(first, 11);
  // 23 moves, the overshoot of pose 12 among them, and the STOP sent when the 24th failed.
  const session::Manifest interrupted = session::ReadManifest(dir);
  ASSERT_EQ(interrupted.commands.size(), 24u);
  EXPECT_EQ(interrupted.commands.back().kind, session::RecordedCommand::Kind::kStop);
  int taken = 0;
  ASSERT_EQ(Resume(dir, taken, 10), "");  // a camera time-out during the resumed run
  EXPECT_EQ(taken, 10);
  const std::string resumed = Resume(dir, taken);
  EXPECT_EQ(taken, captures_ - first - 10);
  EXPECT_EQ(WithoutCreated(resumed), WithoutCreated(*straight_));
  ExpectSameCaptures(dir);
  EXPECT_EQ(session::ReadManifest(dir).runs.size(), 3u);
  fs::remove_all(dir);
}

TEST_F(SessionCalibrationTest, WrongSessionsAreRefusedNamingWhy) {
  auto error = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  sim::Simulation simulation(Scene());
  // Finished already.
  const std::string finished = error([&] { calib::CalibrateResumed(*straight_dir_, simulation.controller(), simulation.camera()); });
  EXPECT_NE(finished.find("finished already"), std::string::npos) << finished;
  // Another plan.
  calib::ProcedureConfig other;
  other.validation_poses = 5;
  const std::string plan = error([&] { calib::CalibrateReplayed(*straight_dir_, other); });
  EXPECT_NE(plan.find("another calibration plan"), std::string::npos) << plan;
  // A replay of an interrupted session runs out of captures.
  const fs::path dir = Temp("short");
  ASSERT_EQ(Record(dir, 3), "");
  const std::string short_replay = error([&] { calib::CalibrateReplayed(dir); });
  EXPECT_NE(short_replay.find("asks for capture 4 and the session holds only 3"), std::string::npos) << short_replay;
  EXPECT_NE(short_replay.find("--resume"), std::string::npos) << short_replay;
  EXPECT_EQ(session::ReadManifest(dir).captures.size(), 3u);  // nothing lost
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tofarm::studies
