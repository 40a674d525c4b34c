#include "tofarm/session/session_writer.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/session/capture_file.h"
#include "tofarm/session/recording.h"
#include "tofarm/session/test/fakes.h"

namespace tofarm::session {
namespace {

namespace fs = std::filesystem;

Manifest Header() {
  Manifest m;
  m.command = "calibrate";
  m.source = "fake";
  m.camera_spec = "sim";
  m.camera = test::SmallCamera();
  m.plan_id = "plan";
  return m;
}

std::string ErrorOfCreate(const fs::path& dir) {
  try {
    SessionWriter::Create(dir, Header());
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(SessionWriterTest, RecordsCapturesAndCommandsAndReadsThemBack) {
  const fs::path dir = test::TempFolder("writer_records");
  test::FakeCamera camera(1);
  test::FakeController board;
  std::vector<tof::Frame> taken;
  {
    auto writer = SessionWriter::Create(dir, Header(), "geometry: {}\n");
    RecordingController controller(board, *writer);
    RecordingCamera recording(camera, *writer, &controller);
    std::vector<int> seen;
    recording.set_before_capture([&](int k) { seen.push_back(k); });
    controller.Move({{0, 1460}, {1, 1500.25}}, 1.0);
    taken.push_back(recording.CaptureAveraged(50));
    controller.Stop({0, 1});
    taken.push_back(recording.Capture());
    EXPECT_EQ(seen, (std::vector<int>{1, 2}));
    writer->Finish();
  }
  ASSERT_EQ(board.moves.size(), 1u);  // passed through
  const Manifest m = ReadManifest(dir);
  EXPECT_TRUE(m.finished);
  EXPECT_EQ(m.arm_file, "arm.yaml");
  EXPECT_EQ(common::ReadFile(dir / "arm.yaml"), "geometry: {}\n");
  ASSERT_EQ(m.commands.size(), 2u);
  EXPECT_EQ(m.commands[0].pulse_us, (std::vector<double>{1460, 1500.25}));
  EXPECT_EQ(m.commands[0].t_s, 0.25);
  EXPECT_EQ(m.commands[0].after_capture, 0);
  EXPECT_EQ(m.commands[1].kind, RecordedCommand::Kind::kStop);
  EXPECT_EQ(m.commands[1].after_capture, 1);
  ASSERT_EQ(m.captures.size(), 2u);
  EXPECT_EQ(m.captures[0].frames, 50);
  EXPECT_EQ(m.captures[1].frames, 1);
  EXPECT_EQ(m.captures[0].t_s, 1.25);
  for (int k = 0; k < 2; ++k) {
    tof::Frame back = ReadCaptureImages(dir / m.captures[k].folder, m.captures[k].images, 8, 6);
    back.timestamp_s = m.captures[k].timestamp_s;
    EXPECT_TRUE(test::SameFrame(back, taken[k])) << "capture " << k + 1;
  }
  EXPECT_TRUE(fs::exists(dir / "captures/0001/x_std.npy"));
  EXPECT_FALSE(fs::exists(dir / "captures/0002/x_std.npy"));  // a single frame has no σ
  fs::remove_all(dir);
}

TEST(SessionWriterTest, NeverOverwritesAFolder) {
  const fs::path dir = test::TempFolder("writer_refuses");
  fs::create_directories(dir);
  EXPECT_EQ(ErrorOfCreate(dir), "");  // an empty folder is fine
  EXPECT_NE(ErrorOfCreate(dir).find("it holds a session: continue it with --resume"), std::string::npos);
  const fs::path other = test::TempFolder("writer_refuses_other");
  fs::create_directories(other);
  common::WriteFileAtomically(other / "notes.txt", "mine");
  EXPECT_NE(ErrorOfCreate(other).find("not empty"), std::string::npos);
  EXPECT_EQ(common::ReadFile(other / "notes.txt"), "mine");
  common::WriteFileAtomically(other / "file", "x");
  EXPECT_NE(ErrorOfCreate(other / "file").find("not a folder"), std::string::npos);
  fs::remove_all(dir);
  fs::remove_all(other);
}

TEST(SessionWriterTest, ResumeKeepsCapturesAndDropsTheInterruptedPose) {
  const fs::path dir = test::TempFolder("writer_resume");
  test::FakeCamera camera(2);
  test::FakeController board;
  {
    auto writer = SessionWriter::Create(dir, Header());
    RecordingController controller(board, *writer);
    RecordingCamera recording(camera, *writer, &controller);
    controller.Move({{0, 1400}}, 1.0);
    recording.CaptureAveraged(3);
    controller.Move({{0, 1450}}, 1.0);  // the pose in progress when the program dies
    // A capture half written when it died.
    fs::create_directories(dir / "captures/0002.partial");
    common::WriteFileAtomically(dir / "captures/0002.partial/x.npy", "half");
    // The writer's destructor flushes the manifest (the command after capture 1 included).
  }
  EXPECT_EQ(ReadManifest(dir).commands.size(), 2u);
  {
    auto writer = SessionWriter::Resume(dir);
    EXPECT_EQ(writer->captures(), 1);
    ASSERT_EQ(writer->manifest().commands.size(), 1u);
    EXPECT_EQ(writer->manifest().commands[0].pulse_us, (std::vector<double>{1400}));
    EXPECT_FALSE(fs::exists(dir / "captures/0002.partial"));
    ASSERT_EQ(writer->manifest().runs.size(), 2u);
    EXPECT_NE(writer->manifest().runs[0].end.find("interrupted"), std::string::npos);
    EXPECT_EQ(writer->manifest().runs[1].captures_at_start, 1);
    writer->Finish();
  }
  try {
    SessionWriter::Resume(dir);
    ADD_FAILURE() << "a finished session was resumed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("finished already"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tofarm::session
