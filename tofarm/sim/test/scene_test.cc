#include "tofarm/sim/scene.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

#include "tofarm/common/file_io.h"
#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

using common::Vector3;
using common::YamlNode;

Scene Parse(const std::string& text) { return ReadScene(YamlNode::LoadString(text, "test scene")); }

// The error message of parsing `text`; fails the test when it parses.
std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed without error:\n" << text;
  return "";
}

TEST(SceneTest, DefaultSceneIsThePapersSetUp) {
  const Scene s = DefaultScene();
  EXPECT_EQ(s.seed, 1u);
  ASSERT_TRUE(s.arm.present);
  const auto& g = s.arm.model.geometry;
  EXPECT_DOUBLE_EQ(g.shoulder_elbow, 0.1465);
  EXPECT_DOUBLE_EQ(g.elbow_wrist, 0.1865);
  EXPECT_DOUBLE_EQ(g.target_offset, 0.044);
  EXPECT_DOUBLE_EQ(g.target_diameter, 0.028);
  ASSERT_TRUE(g.tool_target.has_value());
  EXPECT_DOUBLE_EQ(*g.tool_target, 0.060);
  // About 900 mm from the base, on the targets' side (+y of B).
  const double d = (s.camera.position_W - s.arm.base_position_W).norm();
  EXPECT_NEAR(d, 0.9, 0.05);
  EXPECT_GT((s.arm.X_WB().inverse() * s.camera.position_W).y(), 0.8);
  EXPECT_LT(s.arm.reflectivity, 0.1);
  EXPECT_DOUBLE_EQ(s.arm.target_gain, kBlackSheetingGain);
  EXPECT_DOUBLE_EQ(s.camera.sensor.integration_time_ms, kPaperLowIntegrationTimeMs);
  EXPECT_TRUE(s.table.present);
  EXPECT_TRUE(s.wall.present);
  EXPECT_TRUE(s.objects.empty());
}

TEST(SceneTest, EmptyFileGivesTheBuiltInDefaults) {
  const Scene s = Parse("");
  const Scene d = DefaultScene();
  EXPECT_TRUE((s.camera.position_W - d.camera.position_W).norm() < 1e-12);
  EXPECT_TRUE((s.arm.base_position_W - d.arm.base_position_W).norm() < 1e-12);
  EXPECT_EQ(s.arm.model.servos[1].offset_deg, 90);
  EXPECT_EQ(s.arm.model.servos[2].offset_deg, -90);
  EXPECT_DOUBLE_EQ(s.arm.dynamics[2].speed_deg_per_s, d.arm.dynamics[2].speed_deg_per_s);
  EXPECT_DOUBLE_EQ(s.camera.sensor.integration_time_ms, kPaperLowIntegrationTimeMs);
  EXPECT_DOUBLE_EQ(Parse("camera: {integration_time_ms: 8}").camera.sensor.integration_time_ms, 8);
}

TEST(SceneTest, CameraFrameFollowsTheLookAtConstruction) {
  const Vector3 p(0.1, 0.9, 0.3), look(0.1, 0.0, 0.3);
  const auto X = CameraPoseFromLookAt(p, look, Vector3::UnitZ(), 0);
  // Looking along −y with z up: x_C = z_C × up = (−y) × z = −x, y_C = z_C × x_C = −z (down).
  EXPECT_LT((X.linear().col(2) - Vector3(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((X.linear().col(0) - Vector3(-1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((X.linear().col(1) - Vector3(0, 0, -1)).norm(), 1e-12);
  EXPECT_NEAR(X.linear().determinant(), 1, 1e-12);
  // Roll 90° about z_C: the new x is the old y.
  const auto Xr = CameraPoseFromLookAt(p, look, Vector3::UnitZ(), common::kPi / 2);
  EXPECT_LT((Xr.linear().col(0) - X.linear().col(1)).norm(), 1e-12);
  EXPECT_LT((Xr.linear().col(2) - X.linear().col(2)).norm(), 1e-12);
  EXPECT_THROW(CameraPoseFromLookAt(p, p, Vector3::UnitZ(), 0), std::invalid_argument);
  EXPECT_THROW(CameraPoseFromLookAt(p, look, Vector3::UnitY(), 0), std::invalid_argument);
}

TEST(SceneTest, ArmNullOrAbsent) {
  EXPECT_FALSE(Parse("arm: null\n").arm.present);
  EXPECT_FALSE(Parse("arm: {present: false, base_yaw_deg: 10}\n").arm.present);
  EXPECT_TRUE(Parse("arm: {}\n").arm.present);
}

TEST(SceneTest, ThreeTargetsWithNullToolTarget) {
  EXPECT_FALSE(Parse("arm: {tool_target_mm: null}\n").arm.model.geometry.tool_target);
}

TEST(SceneTest, ServoDynamicsAndArmKeysAreRead) {
  const Scene s = Parse(
      "arm:\n"
      "  base_yaw_deg: 30\n"
      "  base_position_mm: [10, 20, 80]\n"
      "  servos:\n"
      "    elbow: {deadband_us: 8, backlash_deg: 1.5, speed_deg_per_s: 100,\n"
      "            compliance_deg_per_n_m: 2, offset_deg: -85, initial_us: 1400}\n");
  EXPECT_NEAR(s.arm.base_yaw, common::DegToRad(30), 1e-15);
  EXPECT_LT((s.arm.base_position_W - Vector3(0.01, 0.02, 0.08)).norm(), 1e-15);
  const ServoDynamics& e = s.arm.dynamics[2];
  EXPECT_EQ(e.deadband_us, 8);
  EXPECT_EQ(e.backlash_deg, 1.5);
  EXPECT_EQ(e.speed_deg_per_s, 100);
  ASSERT_TRUE(e.compliance_deg_per_n_m.has_value());
  EXPECT_EQ(*e.compliance_deg_per_n_m, 2);
  EXPECT_FALSE(s.arm.dynamics[1].compliance_deg_per_n_m.has_value());
  EXPECT_EQ(s.arm.model.servos[2].offset_deg, -85);
  EXPECT_EQ(s.arm.initial_pulses_us[2], 1400);
}

TEST(SceneTest, ObjectsWithShapesMaterialsAndOrientation) {
  const Scene s = Parse(
      "camera: {position_mm: [0, 900, 200], look_at_mm: [0, 0, 200]}\n"
      "objects:\n"
      "  - {shape: cylinder, size_mm: [28, 2], position_mm: [0, 0, 200],\n"
      "     material: retroreflective, reflectivity: 3, axis: camera, name: disc1}\n"
      "  - {shape: box, size_mm: [10, 20, 30], position_mm: [100, 0, 15], axis: [1, 0, 0],\n"
      "     rotation_deg: 90}\n"
      "  - {shape: sphere, size_mm: [40], position_mm: [0, 100, 20], reflectivity: 0.9}\n");
  ASSERT_EQ(s.objects.size(), 3u);
  const SceneObject& disc = s.objects[0];
  EXPECT_EQ(disc.name, "disc1");
  EXPECT_EQ(disc.shape, SceneObject::Shape::kCylinder);
  EXPECT_EQ(disc.material.kind, Material::Kind::kRetroReflective);
  EXPECT_LT((disc.R_WO.col(2) - Vector3(0, 1, 0)).norm(), 1e-12);  // faces the camera
  EXPECT_LT((disc.size - Vector3(0.028, 0.002, 0)).norm(), 1e-15);
  const SceneObject& box = s.objects[1];
  EXPECT_EQ(box.name, "object_1");
  EXPECT_LT((box.R_WO.col(2) - Vector3(1, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(box.R_WO.determinant(), 1, 1e-12);
  EXPECT_LT((box.R_WO.transpose() * box.R_WO - common::Matrix3::Identity()).norm(), 1e-12);
  EXPECT_EQ(s.objects[2].material.kind, Material::Kind::kLambertian);
  EXPECT_EQ(s.objects[2].material.reflectivity, 0.9);
}

struct BadCase {
  std::string yaml;
  std::string key;       // must appear in the message
  std::string expected;  // and so must this (the allowed range or type)
};

TEST(SceneTest, EveryErrorNamesItsKey) {
  const std::vector<BadCase> cases = {
      {"sede: 3\n", "sede", ""},
      // Issue #15: names go into the MJCF; a crafted one added geoms, a quote broke the XML.
      {"objects: [{name: 'a\" /><geom name=\"x'}]\n", "objects[0].name", "only A-Z"},
      {"objects: [{name: 'a&b'}]\n", "objects[0].name", "only A-Z"},
      {"objects: [{name: target_tool}]\n", "objects[0].name", "arm's own"},
      {"objects: [{name: table}]\n", "objects[0].name", "world's own"},
      {"objects: [{name: can}, {name: can}]\n", "objects[1].name", "already the name"},
      {"seed: -1\n", "seed", "[0,"},
      {"seed: 1.5\n", "seed", "whole"},
      {"camera: {position_mm: [1, 2]}\n", "camera.position_mm", "3"},
      {"camera: {position_mm: [0, 0, 0], look_at_mm: [0, 0, 0]}\n", "camera.look_at_mm", ""},
      {"camera: {up: [20, -880, -100]}\n", "camera.up", "parallel"},
      {"camera: {roll_deg: 400}\n", "camera.roll_deg", "[-180, 180]"},
      // Issue #15 (8): an allowed 8192 × 8192 camera at 16 × 16 supersampling ended in
      // std::bad_alloc; the frame's size is now refused with the scene's key.
      {"camera: {width_px: 8192, height_px: 8192, supersampling: 16}\n", "camera.supersampling",
       "17179869184 rays a frame, over the simulator's budget of 16777216"},
      {"camera: {width_px: 1025, height_px: 1024, supersampling: 4}\n", "camera.supersampling",
       "budget"},
      {"camera: {roll_deg: abc}\n", "camera.roll_deg", "number"},
      {"camera: {preset: kinect}\n", "camera.preset", "sr4000"},
      {"camera: {integration_time_ms: -1}\n", "camera.integration_time_ms", ""},
      {"camera: {zoom: 2}\n", "camera.zoom", ""},
      {"arm: {base_yaw_deg: 200}\n", "arm.base_yaw_deg", "[-180, 180]"},
      {"arm: {base_position_mm: [0, 0]}\n", "arm.base_position_mm", ""},
      {"arm: {reflectivity: 2}\n", "arm.reflectivity", "[0, 1]"},
      {"arm: {target_gain: 0}\n", "arm.target_gain", "(0,"},
      {"arm: {discs: sometimes}\n", "arm.discs", ""},
      {"arm: {shape: cubes}\n", "arm.shape", "al5d"},
      {"arm: {preset: al6}\n", "arm.preset", "al5d"},
      {"arm: {links_mm: {shoulder_elbow: -3}}\n", "arm.links_mm.shoulder_elbow", ""},
      {"arm: {servos: {elbow: {deadband_us: -2}}}\n", "arm.servos.elbow.deadband_us", "[0, 200]"},
      {"arm: {servos: {wrist: {backlash_deg: 30}}}\n", "arm.servos.wrist.backlash_deg", "[0, 20]"},
      {"arm: {servos: {base: {speed_deg_per_s: 0}}}\n", "arm.servos.base.speed_deg_per_s", "(0,"},
      {"arm: {servos: {base: {compliance_deg_per_n_m: x}}}\n",
       "arm.servos.base.compliance_deg_per_n_m", "number"},
      {"arm: {servos: {base: {initial_us: 3000}}}\n", "arm.servos.base.initial_us", "[500, 2500]"},
      {"arm: {servos: {base: {min_us: 1000, initial_us: 900}}}\n", "arm.servos.base.initial_us",
       "min_us"},
      {"arm: {servos: {base: {deadbnd_us: 2}}}\n", "arm.servos.base.deadbnd_us", ""},
      {"arm: {servos: {thumb: {}}}\n", "arm.servos.thumb", ""},
      {"arm: 5\n", "arm", "map"},
      {"objects: {shape: box}\n", "objects", "list"},
      {"objects: [{shape: cone}]\n", "objects[0].shape", "cylinder"},
      {"objects: [{shape: sphere, size_mm: [1, 2]}]\n", "objects[0].size_mm", "diameter"},
      {"objects: [{shape: box, size_mm: [1, 2, 0]}]\n", "objects[0].size_mm", "(0,"},
      {"objects: [{reflectivity: 1.5}]\n", "objects[0].reflectivity", "[0, 1]"},
      {"objects: [{material: mirror}]\n", "objects[0].material", "retroreflective"},
      {"objects: [{axis: [0, 0, 0]}]\n", "objects[0].axis", "non-zero"},
      {"objects: [{axis: sideways}]\n", "objects[0].axis", "camera"},
      {"objects: [{colour: red}]\n", "objects[0].colour", ""},
      {"objects: [3]\n", "objects[0]", "map"},
      {"table: {size_mm: [100]}\n", "table.size_mm", "2"},
      {"table: {reflectivity: -0.1}\n", "table.reflectivity", "[0, 1]"},
      {"table: {present: maybe}\n", "table.present", ""},
      {"wall: {normal: [0, 0, 0]}\n", "wall.normal", "non-zero"},
      {"wall: {hight_mm: 3}\n", "wall.hight_mm", ""},
      {"objects: [{dynamic: sometimes}]\n", "objects[0].dynamic", ""},
      {"objects: [{dynamic: true, mass_g: 0}]\n", "objects[0].mass_g", "(0,"},
      {"objects: [{friction: -1}]\n", "objects[0].friction", "(0,"},
      {"objects: [{vibration_um: -1}]\n", "objects[0].vibration_um", "[0,"},
      {"objects: [{vibration_correlation_time_s: 0}]\n", "objects[0].vibration_correlation_time_s", "(0,"},
      {"objects: [{mass_kg: 1}]\n", "objects[0].mass_kg", ""},
      {"arm: {gripper: {open_us: 1500, closed_us: 1500}}\n", "arm.gripper.open_us", "closed_us"},
      {"arm: {gripper: {max_opening_mm: 0}}\n", "arm.gripper.max_opening_mm", "(0,"},
      {"arm: {gripper: {max_force_n: -5}}\n", "arm.gripper.max_force_n", "(0,"},
      {"arm: {gripper: {stroke_mm: 5}}\n", "arm.gripper.stroke_mm", ""},
      {"physics: {timestep_ms: 50}\n", "physics.timestep_ms", "[0.01, 10]"},
      {"physics: {kinematic_at_rest: 2}\n", "physics.kinematic_at_rest", ""},
      {"physics: {solver: newton}\n", "physics.solver", ""},
  };
  for (const BadCase& c : cases) {
    const std::string message = ErrorOf(c.yaml);
    EXPECT_NE(message.find("test scene: " + c.key), std::string::npos)
        << "yaml: " << c.yaml << "message: " << message;
    EXPECT_NE(message.find(c.expected), std::string::npos)
        << "yaml: " << c.yaml << "message: " << message << "\nexpected to mention: " << c.expected;
  }
}

TEST(SceneTest, PhysicsGripperAndDynamicObjectKeysAreRead) {
  const Scene def = Parse("");
  EXPECT_FALSE(Parse("objects: [{}]\n").objects[0].dynamic);  // today's fixed objects
  EXPECT_DOUBLE_EQ(def.physics.timestep, 0.001);
  EXPECT_TRUE(def.physics.kinematic_at_rest);
  EXPECT_DOUBLE_EQ(def.arm.gripper.max_opening, 0.03175);
  const Scene s = Parse(
      "physics: {timestep_ms: 0.5, kinematic_at_rest: false}\n"
      "arm: {gripper: {open_us: 2000, closed_us: 1000, max_opening_mm: 40, max_force_n: 3}}\n"
      "objects: [{dynamic: true, mass_g: 12.5, friction: 0.9}]\n");
  EXPECT_DOUBLE_EQ(s.physics.timestep, 0.0005);
  EXPECT_FALSE(s.physics.kinematic_at_rest);
  EXPECT_DOUBLE_EQ(s.arm.gripper.max_force, 3);
  EXPECT_TRUE(s.objects[0].dynamic);
  EXPECT_DOUBLE_EQ(s.objects[0].mass, 0.0125);
  EXPECT_DOUBLE_EQ(s.objects[0].friction, 0.9);
  EXPECT_EQ(Parse("objects: [{}]\n").objects[0].vibration_um, 0);  // still by default
  const Scene v = Parse("objects: [{vibration_um: 120, vibration_correlation_time_s: 5}]\n");
  EXPECT_DOUBLE_EQ(v.objects[0].vibration_um, 120);
  EXPECT_DOUBLE_EQ(v.objects[0].vibration_correlation_time_s, 5);
  // The pulse → opening map: linear from closed to open, clamped.
  EXPECT_DOUBLE_EQ(s.arm.gripper.Opening(1500), 0.02);
  EXPECT_DOUBLE_EQ(s.arm.gripper.Opening(900), 0);
  EXPECT_DOUBLE_EQ(s.arm.gripper.Opening(2400), 0.04);
  // Through the gripper servo's true map (offset 0, 0.09°/µs): 45° is 2000 µs, fully open.
  EXPECT_NEAR(s.arm.GripperOpening(common::DegToRad(45)), 0.04, 1e-12);
  EXPECT_NEAR(def.arm.GripperOpening(0), 0.03175 / 2, 1e-12);
}

// docs/scene.md shows the embedded default scene verbatim.
TEST(SceneTest, DocsShowTheDefaultScene) {
  std::string doc;
  try {
    doc = common::ReadFile("docs/scene.md");
  } catch (const std::runtime_error&) {
    GTEST_SKIP() << "docs/scene.md not found (tests run from the repository root)";
  }
  EXPECT_NE(doc.find("```yaml\n" + DefaultSceneYaml() + "```"), std::string::npos);
}

TEST(SceneTest, LoadSceneFromFileAndMissingFile) {
  EXPECT_THROW(LoadScene("/nonexistent/scene.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace tofarm::sim
