#include "tofarm/sim/world.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <random>

#include "tofarm/arm/arm_shape.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

using common::DegToRad;
using common::RigidTransform;
using common::Vector3;

Scene EmptyScene() {
  Scene s = DefaultScene();
  s.arm.present = false;
  s.wall.present = false;
  s.table.present = false;
  s.objects.clear();
  return s;
}

// Writes the world's MJCF to a file and loads it with MuJoCo's own compiler (nullptr, with
// the compiler's message as a test failure, when it does not load).
mjModel* LoadWrittenMjcf(const World& world, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    ADD_FAILURE() << "cannot write " << path;
    return nullptr;
  }
  std::fputs(world.mjcf().c_str(), f);
  std::fclose(f);
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) ADD_FAILURE() << error;
  return m;
}

TEST(WorldTest, DefaultSceneLoadsWithDiscsAndTcp) {
  const World world(DefaultScene());
  EXPECT_GT(world.geom_count(), 15);
  EXPECT_NE(world.mjcf().find("<mujoco"), std::string::npos);
  const auto targets = world.Targets();
  ASSERT_EQ(targets.size(), 4u);
  EXPECT_EQ(targets[0].target, arm::Target::kShoulder);
  EXPECT_EQ(targets[3].target, arm::Target::kTool);
  EXPECT_TRUE(world.Tcp_W().has_value());
  // The discs face the camera side (+y of B at zero base yaw).
  for (const auto& t : targets) EXPECT_NEAR(t.normal_W.y(), 1.0, 1e-12);
}

TEST(WorldTest, ThreeDiscsWithoutToolTarget) {
  Scene s = DefaultScene();
  s.arm.model.geometry.tool_target = std::nullopt;
  const World world(s);
  EXPECT_EQ(world.Targets().size(), 3u);
}

TEST(WorldTest, WithoutDiscsTheArmHasNoTarget) {
  Scene s = DefaultScene();
  s.arm.discs = false;
  const World world(s);
  EXPECT_TRUE(world.Targets().empty());
  EXPECT_EQ(world.mjcf().find("target_"), std::string::npos);
  EXPECT_TRUE(world.Tcp_W().has_value());
}

// arm.shape: the links are built from arm::BoxesShape (boxes, the default) or arm::Al5dShape
// (al5d): rays meet its parts where the shape's signed distance says their surfaces are, and
// arm::ShapeRayHit (the disc visibility's and the markerless outline's ray cast) agrees with
// the simulator's cast on every ray that meets a part of the shape.
TEST(WorldTest, TheArmShapeIsWhereItsDistanceSaysOverAGrid) {
  for (const arm::ShapeKind kind : {arm::ShapeKind::kBoxes, arm::ShapeKind::kAl5d}) {
    Scene s = DefaultScene();
    s.arm.shape = kind;
    s.arm.discs = false;
    s.table.present = false;
    s.wall.present = false;
    World world(s);
    EXPECT_NE(world.mjcf().find(kind == arm::ShapeKind::kAl5d ? "forearm_tube" : "forearm_link"), std::string::npos);
    const arm::JointAngles q{0.3, 1.2, -1.1, -0.4};
    world.SetJoints(q, 0);
    const arm::ArmShape shape = arm::MakeArmShape(kind, s.arm.model.geometry, s.arm.base_position_W.z(), -1);
    const common::RigidTransform X_WB = s.arm.X_WB();
    const common::Vector3 down_W = X_WB.linear() * common::Vector3(0, 0, -1);
    const auto links = arm::LinkPoses(s.arm.model.geometry, q.base, q.shoulder, q.elbow, q.wrist);
    int hits = 0, cast_agrees = 0;
    for (double x = -0.05; x <= 0.30; x += 0.01) {
      for (double y = -0.05; y <= 0.12; y += 0.01) {
        const common::Vector3 origin_B(x, y, 0.5);
        const auto hit = world.Cast(X_WB * origin_B, down_W);
        if (!hit) continue;
        const common::Vector3 p_B = origin_B + common::Vector3(0, 0, -hit->distance);
        // The fingers are the simulator's own bodies (not in the shape): their hits do not count.
        double d = 1e9;
        for (const arm::ShapePrimitive& part : shape.parts) d = std::min(d, std::abs(arm::PartDistance(part, links, p_B)));
        if (d >= 1e-6) continue;
        ++hits;
        cast_agrees += std::abs(arm::ShapeRayHit(shape, links, origin_B, common::Vector3(0, 0, -1)) - hit->distance) < 1e-6;
      }
    }
    EXPECT_GT(hits, 60) << arm::ShapeKindName(kind);
    EXPECT_EQ(cast_agrees, hits) << arm::ShapeKindName(kind);
  }
}

TEST(WorldTest, DiscCentresEqualForwardKinematicsInCameraFrame) {
  Scene s = DefaultScene();
  s.arm.base_yaw = DegToRad(25);
  s.arm.base_position_W = Vector3(0.03, -0.02, 0.07);
  World world(s);
  const RigidTransform X_WC = s.camera.X_WC();
  const RigidTransform X_CB = X_WC.inverse() * world.X_WB();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.5, 1.5);
  for (int trial = 0; trial < 25; ++trial) {
    const arm::JointAngles q{angle(rng), angle(rng) + 1.5, angle(rng) - 1.0, angle(rng)};
    world.SetJoints(q, angle(rng));
    const arm::ArmPoints p_C =
        arm::TransformPoints(X_CB, arm::ForwardKinematics(s.arm.model.geometry, q));
    const auto targets = world.Targets();
    ASSERT_EQ(targets.size(), 4u);
    const Vector3 expected[] = {p_C.shoulder_target, p_C.elbow_target, p_C.wrist_target,
                                *p_C.tool_target};
    for (int i = 0; i < 4; ++i) {
      const Vector3 got_C = X_WC.inverse() * targets[static_cast<std::size_t>(i)].p_W;
      EXPECT_LT((got_C - expected[i]).norm(), 1e-9) << arm::TargetName(targets[static_cast<std::size_t>(i)].target);
    }
    EXPECT_LT((X_WC.inverse() * *world.Tcp_W() - p_C.tcp).norm(), 1e-9);
  }
}

TEST(WorldTest, RayHitsTableTopAtKnownDistanceAndNormal) {
  Scene s = EmptyScene();
  s.table.present = true;
  const World world(s);
  const Vector3 origin(0.1, 0.2, 0.5);
  for (const double tilt_deg : {0.0, 20.0, 45.0}) {
    const double t = DegToRad(tilt_deg);
    const Vector3 dir(std::sin(t), 0, -std::cos(t));
    for (const bool mj : {false, true}) {
      const auto hit = mj ? world.CastWithMjRay(origin, dir) : world.Cast(origin, dir);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR(hit->distance, 0.5 / std::cos(t), 1e-12);
      EXPECT_NEAR((hit->normal_W - Vector3::UnitZ()).norm(), 0, 1e-12);
      EXPECT_DOUBLE_EQ(hit->material.reflectivity, s.table.reflectivity);
    }
  }
  // Upwards: nothing.
  EXPECT_FALSE(world.Cast(origin, Vector3::UnitZ()).has_value());
}

TEST(WorldTest, RayHitsWallFacingTheCamera) {
  Scene s = EmptyScene();
  s.wall.present = true;
  const World world(s);
  const Vector3 origin = s.camera.position_W;
  const Vector3 dir = Vector3(0.05, -1, 0.1).normalized();
  const auto hit = world.Cast(origin, dir);
  ASSERT_TRUE(hit.has_value());
  const double expected = (origin.y() - s.wall.position_W.y()) / -dir.y();
  EXPECT_NEAR(hit->distance, expected, 1e-12);
  EXPECT_NEAR((hit->normal_W - Vector3::UnitY()).norm(), 0, 1e-12);
}

TEST(WorldTest, NormalsPerShape) {
  Scene s = EmptyScene();
  SceneObject sphere;
  sphere.name = "ball";
  sphere.shape = SceneObject::Shape::kSphere;
  sphere.size = Vector3(0.1, 0, 0);
  sphere.position_W = Vector3(0, 0, 0.3);
  SceneObject cyl;
  cyl.name = "can";
  cyl.shape = SceneObject::Shape::kCylinder;
  cyl.size = Vector3(0.06, 0.1, 0);
  cyl.position_W = Vector3(0.5, 0, 0.3);
  cyl.material.kind = Material::Kind::kRetroReflective;
  cyl.material.reflectivity = 30;
  s.objects = {sphere, cyl};
  const World world(s);
  // Sphere, hit off-centre from above: normal = (p − c)/r.
  const Vector3 o(0.02, 0.01, 1.0);
  const auto hs = world.Cast(o, -Vector3::UnitZ());
  ASSERT_TRUE(hs.has_value());
  const Vector3 p = o - hs->distance * Vector3::UnitZ();
  EXPECT_NEAR((p - sphere.position_W).norm(), 0.05, 1e-12);
  EXPECT_NEAR((hs->normal_W - (p - sphere.position_W) / 0.05).norm(), 0, 1e-9);
  // Cylinder (axis W's z): the cap from above, the side from the front.
  const auto cap = world.Cast(Vector3(0.51, 0, 1.0), -Vector3::UnitZ());
  ASSERT_TRUE(cap.has_value());
  EXPECT_NEAR(cap->distance, 1.0 - 0.35, 1e-12);
  EXPECT_NEAR((cap->normal_W - Vector3::UnitZ()).norm(), 0, 1e-12);
  EXPECT_EQ(cap->material.kind, Material::Kind::kRetroReflective);
  EXPECT_DOUBLE_EQ(cap->material.reflectivity, 30);
  const auto side = world.Cast(Vector3(0.5, -1.0, 0.3), Vector3::UnitY());
  ASSERT_TRUE(side.has_value());
  EXPECT_NEAR(side->distance, 1.0 - 0.03, 1e-12);
  EXPECT_NEAR((side->normal_W + Vector3::UnitY()).norm(), 0, 1e-12);
}

// The viewpoint's candidate grid must never change what a ray hits: compare it with one
// mj_ray over the whole model for every pixel's ray plus jittered sub-pixel rays.
TEST(WorldTest, GridCastEqualsMjRayOverTheImage) {
  Scene s = DefaultScene();
  SceneObject disc;
  disc.name = "disc";
  disc.shape = SceneObject::Shape::kCylinder;
  disc.size = Vector3(0.028, 0.002, 0);
  disc.position_W = Vector3(0.35, 0.1, 0.12);
  disc.R_WO = common::Matrix3::Identity();
  s.objects = {disc};
  World world(s);
  const tof::CameraModel camera(s.camera.model);
  const RigidTransform X_WC = s.camera.X_WC();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  for (const double shoulder : {1.2, 0.6}) {
    world.SetJoints({0.3, shoulder, -1.2, 0.4}, 0.0);
    int hits = 0;
    for (int i = 0; i < camera.pixel_count(); ++i) {
      const int u = i % camera.width(), v = i / camera.width();
      const Vector3 ray_C = camera.Unproject({u + jitter(rng), v + jitter(rng)});
      const Vector3 dir = X_WC.linear() * ray_C;
      const auto a = world.Cast(X_WC.translation(), dir);
      const auto b = world.CastWithMjRay(X_WC.translation(), dir);
      ASSERT_EQ(a.has_value(), b.has_value()) << "pixel " << i;
      if (!a) continue;
      ++hits;
      ASSERT_NEAR(a->distance, b->distance, 1e-12) << "pixel " << i;
      ASSERT_NEAR((a->normal_W - b->normal_W).norm(), 0, 1e-9) << "pixel " << i;
    }
    EXPECT_GT(hits, camera.pixel_count() * 9 / 10);
  }
}

TEST(WorldTest, RaysFromOtherOriginsTestEveryGeom) {
  World world(DefaultScene());
  const Vector3 origin(0.3, 0.3, 0.3);
  EXPECT_FALSE(world.UsesGrid(origin));
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 500; ++k) {
    const Vector3 dir = Vector3(n(rng), n(rng), n(rng)).normalized();
    const auto a = world.Cast(origin, dir);
    const auto b = world.CastWithMjRay(origin, dir);
    ASSERT_EQ(a.has_value(), b.has_value());
    if (a) {
      EXPECT_NEAR(a->distance, b->distance, 1e-12);
    }
  }
}

TEST(WorldTest, MjcfLoadsFromAFileToo) {
  const World world(DefaultScene());
  mjModel* m = LoadWrittenMjcf(world, "world_test_scene.xml");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->ngeom, world.geom_count());
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "tof"), 0);
  mj_deleteModel(m);
}

// The written model is the physical one, and MuJoCo's own compiler loads it from a file:
// masses, the servo and finger actuators, the finger gear, contacts for a dynamic object.
TEST(WorldTest, PhysicalMjcfLoadsWithBodiesJointsActuatorsAndContacts) {
  Scene scene = DefaultScene();
  SceneObject box;
  box.name = "cube";
  box.size = Vector3(0.02, 0.02, 0.02);
  box.position_W = Vector3(0.3, 0.2, 0.01);
  box.dynamic = true;
  box.mass = 0.01;
  scene.objects.push_back(box);
  const World world(scene);
  mjModel* m = LoadWrittenMjcf(world, "world_test_physical.xml");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->nu, 6);    // four servos, two fingers
  EXPECT_EQ(m->neq, 1);   // the fingers' gear
  EXPECT_EQ(m->opt.cone, mjCONE_ELLIPTIC);
  EXPECT_GE(m->opt.impratio, 10);
  const int cube = mj_name2id(m, mjOBJ_BODY, "cube");
  ASSERT_GE(cube, 0);
  EXPECT_NEAR(m->body_mass[cube], 0.01, 1e-12);
  EXPECT_EQ(m->jnt_type[m->body_jntadr[cube]], mjJNT_FREE);
  // The arm's moving bodies carry the nominal masses (0.15 + 0.18 + 0.10 + 0.10 kg).
  double arm_mass = 0;
  const int arm_base = mj_name2id(m, mjOBJ_BODY, "arm_base");  // fixed: its mass plays no part
  for (int b = 0; b < m->nbody; ++b) {
    if (b != arm_base && m->body_rootid[b] == arm_base) arm_mass += m->body_mass[b];
  }
  EXPECT_NEAR(arm_mass, 0.53, 1e-9);
  const int finger = mj_name2id(m, mjOBJ_ACTUATOR, "finger_left");
  ASSERT_GE(finger, 0);
  EXPECT_TRUE(m->actuator_forcelimited[finger]);
  EXPECT_DOUBLE_EQ(m->actuator_forcerange[2 * finger + 1], scene.arm.gripper.max_force);
  // Pads: several small boxes per finger.
  int pads = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (name && std::string(name).find("_pad") != std::string::npos) ++pads;
  }
  EXPECT_EQ(pads, 12);
  // The cube touches the table when it rests on it; the arm never touches the table.
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  const int table = mj_name2id(m, mjOBJ_GEOM, "table");
  bool cube_on_table = false;
  for (int c = 0; c < d->ncon; ++c) {
    const int g1 = d->contact[c].geom1, g2 = d->contact[c].geom2;
    if ((g1 == table || g2 == table) && (m->geom_bodyid[g1] == cube || m->geom_bodyid[g2] == cube))
      cube_on_table = true;
    EXPECT_TRUE(m->geom_bodyid[g1] == cube || m->geom_bodyid[g2] == cube);
  }
  EXPECT_TRUE(cube_on_table);
  mj_deleteData(d);
  mj_deleteModel(m);
}

}  // namespace
}  // namespace tofarm::sim
