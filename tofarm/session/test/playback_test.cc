#include "tofarm/session/playback.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/session/recording.h"
#include "tofarm/session/session_writer.h"
#include "tofarm/session/test/fakes.h"

namespace tofarm::session {
namespace {

namespace fs = std::filesystem;

// Records three poses (a move, a settle and a 50-frame capture each) into `dir`.
std::vector<tof::Frame> RecordThreePoses(const fs::path& dir, bool finish = true) {
  test::FakeCamera camera(5);
  test::FakeController board;
  Manifest header;
  header.command = "calibrate";
  header.camera_spec = "sim";
  header.camera = camera.model().config();
  auto writer = SessionWriter::Create(dir, header);
  RecordingController controller(board, *writer);
  RecordingCamera recording(camera, *writer, &controller);
  std::vector<tof::Frame> frames;
  for (int k = 0; k < 3; ++k) {
    controller.Move({{0, 1400.0 + 50 * k}, {1, 1500}}, 1.0);
    controller.Sleep(0.5);
    frames.push_back(recording.CaptureAveraged(50));
  }
  if (finish) writer->Finish();
  return frames;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(PlaybackTest, ReplaysTheCapturesBitForBitAndChecksTheCommands) {
  const fs::path dir = test::TempFolder("playback_replays");
  const std::vector<tof::Frame> recorded = RecordThreePoses(dir);
  Playback playback(dir);
  PlaybackCamera camera(playback);
  PlaybackController controller(playback);
  EXPECT_EQ(camera.model().width(), 8);
  EXPECT_EQ(camera.model().config().intrinsics.k1, test::SmallCamera().intrinsics.k1);
  for (int k = 0; k < 3; ++k) {
    controller.Move({{0, 1400.0 + 50 * k}, {1, 1500}}, 1.0);
    EXPECT_TRUE(controller.WaitUntilDone(1));
    controller.Sleep(0.5);
    EXPECT_TRUE(test::SameFrame(camera.CaptureAveraged(50), recorded[k])) << "capture " << k + 1;
  }
  EXPECT_EQ(playback.captures_left(), 0);
  const std::string more = ErrorOf([&] { camera.CaptureAveraged(50); });
  EXPECT_NE(more.find("asks for capture 4 and the session holds only 3"), std::string::npos) << more;
  const std::string extra = ErrorOf([&] { controller.Move({{0, 1500}}, 1.0); });
  EXPECT_NE(extra.find("was not recorded"), std::string::npos) << extra;
  fs::remove_all(dir);
}

TEST(PlaybackTest, AnotherRunIsRefusedNamingTheCommand) {
  const fs::path dir = test::TempFolder("playback_other_run");
  RecordThreePoses(dir);
  {
    Playback playback(dir);
    PlaybackController controller(playback);
    const std::string e = ErrorOf([&] { controller.Move({{0, 1401}, {1, 1500}}, 1.0); });
    EXPECT_NE(e.find("command 1 differs from the recording: recorded move #0 P1400 #1 P1500 in 1 s"), std::string::npos)
        << e;
    EXPECT_NE(e.find("this run sends move #0 P1401"), std::string::npos) << e;
  }
  {
    Playback playback(dir);
    PlaybackCamera camera(playback);
    PlaybackController controller(playback);
    controller.Move({{0, 1400}, {1, 1500}}, 1.0);
    const std::string e = ErrorOf([&] { camera.CaptureAveraged(10); });
    EXPECT_NE(e.find("capture 1 averaged 50 frames and the run asks for 10"), std::string::npos) << e;
  }
  {
    // A capture folder that lost a file.
    fs::remove(dir / "captures/0001/z.npy");
    Playback playback(dir);
    PlaybackCamera camera(playback);
    const std::string e = ErrorOf([&] { camera.CaptureAveraged(50); });
    EXPECT_NE(e.find("z.npy is missing"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(PlaybackTest, HandsOverToTheLiveDevicesOnceTheRecordingIsUsedUp) {
  const fs::path dir = test::TempFolder("playback_resume");
  RecordThreePoses(dir, /*finish=*/false);
  auto writer = SessionWriter::Resume(dir);
  Playback playback(dir, writer->manifest());
  test::FakeCamera live_camera(9);
  test::FakeController board;
  RecordingController recording_controller(board, *writer);
  RecordingCamera recording_camera(live_camera, *writer, &recording_controller);
  PlaybackCamera camera(playback, &recording_camera);
  PlaybackController controller(playback, &recording_controller);
  CheckSameCamera(playback, live_camera.model());
  for (int k = 0; k < 4; ++k) {
    controller.Move({{0, 1400.0 + 50 * k}, {1, 1500}}, 1.0);
    controller.Sleep(0.5);
    camera.CaptureAveraged(50);
  }
  // Only the fourth pose reached the arm and the camera.
  ASSERT_EQ(board.moves.size(), 1u);
  EXPECT_EQ(board.moves[0][0].pulse_us, 1550);
  EXPECT_EQ(live_camera.averaged_calls, 1);
  writer->Finish();
  const Manifest m = ReadManifest(dir);
  EXPECT_EQ(m.captures.size(), 4u);
  EXPECT_EQ(m.commands.size(), 4u);
  EXPECT_EQ(m.commands[3].after_capture, 3);

  tof::CameraConfig other = test::SmallCamera();
  other.intrinsics.fx *= 1.01;
  const std::string e = ErrorOf([&] { CheckSameCamera(playback, tof::CameraModel(other)); });
  EXPECT_NE(e.find("differs from the recorded one"), std::string::npos) << e;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tofarm::session
