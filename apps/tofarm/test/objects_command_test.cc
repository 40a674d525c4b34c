// tofarm background, find-object and pick on the simulator.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "apps/tofarm/test/run_tofarm.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"

namespace {

namespace fs = std::filesystem;
using tofarm::apps::testing::CommandRun;
using tofarm::apps::testing::Tofarm;
using namespace tofarm;

// The paper's object: a wooden cylinder 20 mm across and 40 mm tall, about 9 g.
constexpr const char* kCylinder =
    "objects:\n"
    "  - {name: cylinder, shape: cylinder, size_mm: [20, 40], position_mm: [180, 120, 20], dynamic: true,\n"
    "     mass_g: 9, reflectivity: 0.5}\n";

std::string WithObjects(const std::string& objects) {
  std::string yaml = sim::DefaultSceneYaml();
  const std::size_t at = yaml.find("objects: []\n");
  yaml.replace(at, std::string("objects: []\n").size(), objects);
  return yaml;
}

class ObjectsCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("objects_command_test_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scene_ = dir_ / "cylinder.yaml";
    std::ofstream(scene_) << WithObjects(kCylinder);
    bg_ = dir_ / "background.bg";
    // A calibration equal to the default scene's truth: instant, what a perfect one gives.
    const sim::Scene scene = sim::DefaultScene();
    calib::Calibration c;
    c.arm = scene.arm.model;
    c.X_CB = sim::Simulation(scene).Truth().X_CB();
    c.validation_poses = 1;
    cal_ = dir_ / "calibration.yaml";
    calib::SaveCalibration(c, cal_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, scene_, bg_, cal_;
};

TEST_F(ObjectsCommandTest, FindsTheCylinderWithinTwoMillimetres) {
  CommandRun run = Tofarm("background --scene " + scene_.string() + " --out " + bg_.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("1 dynamic object(s) left out"), std::string::npos) << run.out;
  run = Tofarm("find-object --background " + bg_.string() + " --scene " + scene_.string() + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const YAML::Node j = YAML::Load(run.out);
  ASSERT_EQ(j.size(), 1u) << run.out;
  EXPECT_EQ(j[0]["name"].as<std::string>(), "object_0");
  EXPECT_EQ(j[0]["truth_object"].as<std::string>(), "cylinder");
  EXPECT_LT(j[0]["error_mm"].as<double>(), 2.0) << run.out;
  EXPECT_NEAR(j[0]["width_mm"].as<double>(), 20, 4) << run.out;
  EXPECT_NEAR(j[0]["height_mm"].as<double>(), 40, 4) << run.out;
  EXPECT_EQ(j[0]["p_C_mm"].size(), 3u);
  EXPECT_EQ(j[0]["surface_C_mm"].size(), 3u);
}

TEST(PickScene, IsTheDefaultSceneWithThePapersCylinder) {
  std::ifstream in("scenes/pick_cylinder.yaml");
  ASSERT_TRUE(in) << "scenes/pick_cylinder.yaml (the tests run in the source folder)";
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string expected = WithObjects(kCylinder);
  // Everything after the leading comment lines.
  auto body = [](const std::string& t) { return t.substr(t.find("\nseed:")); };
  EXPECT_EQ(body(text), body(expected));
}

TEST_F(ObjectsCommandTest, BadInputGetsOneClearLine) {
  // No background file.
  CommandRun run = Tofarm("find-object --background " + (dir_ / "missing.bg").string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("missing.bg"), std::string::npos) << run.out;
  // An empty scene: no new object.
  ASSERT_EQ(Tofarm("background --out " + bg_.string()).exit_code, 0);
  run = Tofarm("find-object --background " + bg_.string());
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("no new object"), std::string::npos) << run.out;
  // A background from another camera pose.
  std::string moved = sim::DefaultSceneYaml();
  const std::string from = "position_mm: [100, 880, 250]";
  moved.replace(moved.find(from), from.size(), "position_mm: [100, 700, 400]");
  const fs::path moved_scene = dir_ / "moved.yaml";
  std::ofstream(moved_scene) << moved;
  run = Tofarm("find-object --background " + bg_.string() + " --scene " + moved_scene.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("another camera pose"), std::string::npos) << run.out;
  // An object darker than the camera's minimum amplitude (40 counts here; the table stays above it).
  std::string dark = WithObjects(
      "objects:\n  - {name: cylinder, shape: cylinder, size_mm: [20, 40], position_mm: [180, 120, 20], dynamic: true,\n"
      "     mass_g: 9, reflectivity: 0.003}\n");
  const std::string preset = "  preset: sr4000\n";
  dark.insert(dark.find(preset) + preset.size(), "  min_amplitude_counts: 40\n");
  const fs::path dark_scene = dir_ / "dark.yaml", dark_bg = dir_ / "dark.bg";
  std::ofstream(dark_scene) << dark;
  ASSERT_EQ(Tofarm("background --scene " + dark_scene.string() + " --out " + dark_bg.string()).exit_code, 0);
  run = Tofarm("find-object --background " + dark_bg.string() + " --scene " + dark_scene.string());
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("below the camera's minimum amplitude"), std::string::npos) << run.out;
  // Not a background file.
  run = Tofarm("find-object --background " + scene_.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("not a range background file"), std::string::npos) << run.out;
}

TEST_F(ObjectsCommandTest, PickGraspsWhereTheNaiveControlPushes) {
  ASSERT_EQ(Tofarm("background --scene " + scene_.string() + " --out " + bg_.string()).exit_code, 0);
  const std::string args = "pick --calibration " + cal_.string() + " --background " + bg_.string() + " --scene " +
                           scene_.string() + " --json";
  CommandRun run = Tofarm(args);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  YAML::Node j = YAML::Load(run.out);
  EXPECT_TRUE(j["found"].as<bool>());
  EXPECT_TRUE(j["grasped"].as<bool>()) << run.out;
  EXPECT_GE(j["lifted_mm"].as<double>(), 40) << run.out;
  EXPECT_LT(j["pushed_mm"].as<double>(), 2) << run.out;
  EXPECT_EQ(j["approach"].as<std::string>(), "from above");
  EXPECT_LT(j["object"]["error_mm"].as<double>(), 2) << run.out;
  std::vector<std::string> names;
  for (const auto& p : j["phases"]) names.push_back(p["name"].as<std::string>());
  EXPECT_EQ(names, (std::vector<std::string>{"open", "approach", "descend", "close", "lift", "hold"}));
  EXPECT_TRUE(j["reason"].IsNull());

  run = Tofarm(args + " --naive");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  j = YAML::Load(run.out);
  EXPECT_FALSE(j["grasped"].as<bool>()) << run.out;
  EXPECT_GT(j["pushed_mm"].as<double>(), 5) << run.out;
}

TEST_F(ObjectsCommandTest, PickRefusesWithNothingMoved) {
  // No new object.
  ASSERT_EQ(Tofarm("background --out " + bg_.string()).exit_code, 0);
  CommandRun run = Tofarm("pick --calibration " + cal_.string() + " --background " + bg_.string());
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("no new object"), std::string::npos) << run.out;
  // Wider than the gripper opens (31.75 mm).
  const fs::path wide = dir_ / "wide.yaml";
  std::ofstream(wide) << WithObjects(
      "objects:\n  - {name: can, shape: cylinder, size_mm: [40, 40], position_mm: [180, 120, 20], dynamic: true}\n");
  run = Tofarm("pick --calibration " + cal_.string() + " --background " + bg_.string() + " --scene " + wide.string() +
               " --json");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  const YAML::Node j = YAML::Load(run.out);
  EXPECT_FALSE(j["grasped"].as<bool>());
  EXPECT_NE(j["reason"].as<std::string>().find("the gripper opens"), std::string::npos) << run.out;
  // No such object.
  run = Tofarm("pick --calibration " + cal_.string() + " --background " + bg_.string() + " --scene " + wide.string() +
               " --object object_7");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  EXPECT_NE(run.out.find("no object named object_7"), std::string::npos) << run.out;
  // Beside the arm's base (47 mm in radius; the cylinder's side 3 mm from it), seen against the
  // table. (In front of the base, towards the camera, the housing is 2–20 mm behind the object:
  // too little change in range to see it.)
  const fs::path touching = dir_ / "touching.yaml";
  std::ofstream(touching) << WithObjects(
      "objects:\n  - {name: cylinder, shape: cylinder, size_mm: [20, 40], position_mm: [-60, 7, 20], dynamic: true,\n"
      "     mass_g: 9, reflectivity: 0.5}\n");
  run = Tofarm("pick --calibration " + cal_.string() + " --background " + bg_.string() + " --scene " +
               touching.string() + " --json");
  EXPECT_EQ(run.exit_code, 3) << run.out;
  const YAML::Node t = YAML::Load(run.out);
  EXPECT_FALSE(t["grasped"].as<bool>());
  EXPECT_TRUE(t["object"]["touches_arm"].as<bool>()) << run.out;
  EXPECT_NE(t["reason"].as<std::string>().find("touches the arm"), std::string::npos) << run.out;
  EXPECT_FALSE(t["phases"]) << "nothing moves: " << run.out;
  run = Tofarm("find-object --calibration " + cal_.string() + " --background " + bg_.string() + " --scene " +
               touching.string());
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("TOUCHES THE ARM"), std::string::npos) << run.out;
}

}  // namespace

namespace {

// The JSON output without the keys that differ between a run and its replay: the wall time,
// the rig's description and the simulator's truth (a replay has none).
YAML::Node WithoutRunKeys(YAML::Node j) {
  for (const char* key : {"wall_s", "rig", "grasped", "held", "lifted_mm", "off_table", "pushed_mm"}) j.remove(key);
  YAML::Node object = j["object"] ? j["object"] : j;
  for (const char* key : {"truth_object", "truth_C_mm", "error_mm", "surface_error_mm"}) object.remove(key);
  // Phase times are the controller's clock, which a replay only approximates.
  for (YAML::Node phase : j["phases"]) phase.remove("time_s");
  return j;
}

std::string DumpNode(const YAML::Node& j) {
  YAML::Emitter out;
  out << j;
  return out.c_str();
}

// background, find-object and pick with --record, each replayed with --camera replay:DIR: the
// same background file byte for byte, the same objects, the same pick (every command checked).
TEST_F(ObjectsCommandTest, RecordedSessionsReplayToTheSameResults) {
  const fs::path bg_session = dir_ / "background_session";
  ASSERT_EQ(Tofarm("background --scene " + scene_.string() + " --record " + bg_session.string() + " --out " +
                   bg_.string()).exit_code,
            0);
  const fs::path replayed_bg = dir_ / "replayed.bg";
  CommandRun run = Tofarm("background --camera replay:" + bg_session.string() + " --out " + replayed_bg.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("replay of " + bg_session.string()), std::string::npos) << run.out;
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(replayed_bg), bytes(bg_));

  const fs::path find_session = dir_ / "find_session";
  run = Tofarm("find-object --background " + bg_.string() + " --scene " + scene_.string() + " --json --record " +
               find_session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  CommandRun replay = Tofarm("find-object --background " + bg_.string() + " --json --camera replay:" +
                             find_session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  YAML::Node a = YAML::Load(run.out), b = YAML::Load(replay.out);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(DumpNode(WithoutRunKeys(a[0])), DumpNode(WithoutRunKeys(b[0])));

  const fs::path pick_session = dir_ / "pick_session";
  const std::string pick = "pick --calibration " + cal_.string() + " --background " + bg_.string() + " --json";
  run = Tofarm(pick + " --scene " + scene_.string() + " --record " + pick_session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  replay = Tofarm(pick + " --camera replay:" + pick_session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(DumpNode(WithoutRunKeys(YAML::Load(run.out))), DumpNode(WithoutRunKeys(YAML::Load(replay.out))));
  const YAML::Node manifest = YAML::LoadFile((pick_session / "manifest.json").string());
  EXPECT_EQ(manifest["command"].as<std::string>(), "pick");
  EXPECT_TRUE(manifest["finished"].as<bool>());
  EXPECT_GE(manifest["commands"].size(), 6u);
  EXPECT_GE(manifest["captures"].size(), 1u);
  EXPECT_TRUE(YAML::Load(replay.out)["predicted_visibility"].IsNull()) << replay.out;
  // --predict-visibility is kept too: the replay predicts as recorded without the flag.
  const fs::path predicting_session = dir_ / "predicting_session";
  run = Tofarm(pick + " --predict-visibility --scene " + scene_.string() + " --record " + predicting_session.string());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_EQ(YAML::Load(run.out)["predicted_visibility"].as<std::string>(), "boxes") << run.out;
  replay = Tofarm(pick + " --camera replay:" + predicting_session.string());
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_EQ(DumpNode(WithoutRunKeys(YAML::Load(run.out))), DumpNode(WithoutRunKeys(YAML::Load(replay.out))));
  replay = Tofarm(pick + " --predict-visibility --camera replay:" + pick_session.string());
  EXPECT_EQ(replay.exit_code, 1) << replay.out;
  EXPECT_NE(replay.out.find("pick --predict-visibility: the session in"), std::string::npos) << replay.out;
  // A session replays only under its own command, and a naive pick is not the recorded one.
  run = Tofarm(pick + " --camera replay:" + find_session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("recorded by tofarm find-object, not by tofarm pick"), std::string::npos) << run.out;
  run = Tofarm(pick + " --naive --camera replay:" + pick_session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("differs from the recording"), std::string::npos) << run.out;
  // A recorded gripper number that is not a number: one line naming the key, exit 1.
  const fs::path bad_session = dir_ / "bad_gripper_session";
  fs::copy(pick_session, bad_session, fs::copy_options::recursive);
  std::string text;
  {
    std::ifstream in(bad_session / "manifest.json", std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string key = "\"gripper_open_us\"";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t open_quote = text.find('"', at + key.size());
  const std::size_t close_quote = text.find('"', open_quote + 1);
  text.replace(open_quote + 1, close_quote - open_quote - 1, "wide open");
  std::ofstream(bad_session / "manifest.json", std::ios::binary) << text;
  run = Tofarm(pick + " --camera replay:" + bad_session.string());
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("invocation.gripper_open_us: 'wide open' is not a finite number"), std::string::npos)
      << run.out;
}

}  // namespace
