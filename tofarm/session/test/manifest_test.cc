#include "tofarm/session/manifest.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/session/test/fakes.h"

namespace tofarm::session {
namespace {

Manifest Example() {
  Manifest m;
  m.tofarm_version = "0.1.0";
  m.created = "2026-12-16T07:00:00Z";
  m.command = "calibrate";
  m.source = "simulator: embedded default scene, seed 7";
  m.camera_spec = "sim";
  m.camera_description = "simulated SR4000";
  m.camera_settings = {{"integration_time_ms", 3.3}, {"modulation_frequency_hz", 30e6}};
  m.camera = test::SmallCamera();
  m.camera.intrinsics.fx = 88 / std::tan(21.8 * 3.141592653589793 / 180);  // not a short decimal
  m.arm_description = "AL5D preset";
  m.plan_id = "0123456789abcdef";
  m.invocation = {{"seed", "7"}, {"scene", ""}};
  m.runs = {{"2026-12-16T07:00:00Z", 0, "interrupted: Ctrl-C"}, {"2026-12-16T07:05:00Z", 1, ""}};
  RecordedCommand move;
  move.t_s = 1.0 / 3.0;
  move.move_time_s = 1;
  move.channels = {0, 1, 2, 3, 4};
  move.pulse_us = {1460, 1499.9999999999998, 1500, 1537.5, 1500};
  RecordedCommand stop;
  stop.kind = RecordedCommand::Kind::kStop;
  stop.t_s = 2;
  stop.after_capture = 1;
  stop.channels = {0, 1};
  m.commands = {move, stop};
  RecordedCapture c;
  c.index = 1;
  c.folder = "captures/0001";
  c.frames = 50;
  c.width = 8;
  c.height = 6;
  c.timestamp_s = 0.1 + 1.0 / 3.0;
  c.t_s = 1.5;
  c.time = "2026-12-16T07:00:01Z";
  c.images = {"x", "y", "z", "amplitude", "flags"};
  m.captures = {c};
  return m;
}

std::string ErrorOf(const std::filesystem::path& dir) {
  try {
    ReadManifest(dir);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ManifestTest, RoundTripIsExact) {
  const auto dir = test::TempFolder("manifest_round_trip");
  std::filesystem::create_directories(dir);
  const Manifest m = Example();
  common::WriteFileAtomically(dir / kManifestFile, ManifestJson(m));
  const Manifest back = ReadManifest(dir);
  EXPECT_EQ(ManifestJson(back), ManifestJson(m));
  EXPECT_EQ(back.commands, m.commands);
  EXPECT_EQ(back.camera.intrinsics.fx, m.camera.intrinsics.fx);
  EXPECT_EQ(back.camera.intrinsics.k1, m.camera.intrinsics.k1);
  EXPECT_EQ(back.captures[0].timestamp_s, m.captures[0].timestamp_s);
  EXPECT_EQ(back.invocation, m.invocation);
  EXPECT_EQ(back.camera_settings, m.camera_settings);
  std::filesystem::remove_all(dir);
}

// A noted true/false: absent is nullopt, any other text is refused naming the key and the text.
TEST(ManifestTest, NotedFlagIsTrueFalseOrAbsent) {
  Manifest m;
  m.invocation = {{"on", "true"}, {"off", "false"}, {"odd", "yes"}};
  EXPECT_EQ(m.NotedFlag("on"), true);
  EXPECT_EQ(m.NotedFlag("off"), false);
  EXPECT_EQ(m.NotedFlag("absent"), std::nullopt);
  try {
    m.NotedFlag("odd");
    ADD_FAILURE() << "'yes' was taken for a flag";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "invocation.odd: 'yes' is not true or false");
  }
}

TEST(ManifestTest, BadFoldersAndManifestsAreNamed) {
  const auto dir = test::TempFolder("manifest_bad");
  EXPECT_NE(ErrorOf(dir).find("no such folder"), std::string::npos);
  std::filesystem::create_directories(dir);
  EXPECT_NE(ErrorOf(dir).find("no manifest.json"), std::string::npos);

  auto write = [&](std::string text) { common::WriteFileAtomically(dir / kManifestFile, text); };
  write("{\"format\": \"tofarm-session/1\", \"tofarm_version\": ");
  EXPECT_NE(ErrorOf(dir).find("manifest.json"), std::string::npos);

  std::string good = ManifestJson(Example());
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  write(replaced("tofarm-session/1", "tofarm-session/9"));
  EXPECT_NE(ErrorOf(dir).find("format: 'tofarm-session/9' is not tofarm-session/1"), std::string::npos) << ErrorOf(dir);
  write(replaced("\"index\": 1", "\"index\": 2"));
  EXPECT_NE(ErrorOf(dir).find("capture 2 where capture 1 was expected"), std::string::npos) << ErrorOf(dir);
  write(replaced("captures/0001", "../elsewhere"));
  EXPECT_NE(ErrorOf(dir).find("not a folder inside the session"), std::string::npos) << ErrorOf(dir);
  write(replaced("\"command\":", "\"comand\": \"x\", \"command\":"));
  EXPECT_NE(ErrorOf(dir).find("comand"), std::string::npos) << ErrorOf(dir);
  write(replaced("\"after_capture\": 1", "\"after_capture\": 5"));
  EXPECT_NE(ErrorOf(dir).find("out of order"), std::string::npos) << ErrorOf(dir);
  write(good);
  EXPECT_EQ(ErrorOf(dir), "");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tofarm::session
