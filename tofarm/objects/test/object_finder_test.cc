// Change detection and object location on the simulator, against its truth.
#include <gtest/gtest.h>

#include <cmath>

#include "tofarm/objects/arm_volume.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/objects/change_detection.h"
#include "tofarm/objects/object_finder.h"
#include "tofarm/objects/object_location.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::objects {
namespace {

using common::Vector3;

constexpr int kFrames = 50;

sim::SceneObject Cylinder(const std::string& name, double x_mm, double y_mm) {
  sim::SceneObject o;
  o.name = name;
  o.shape = sim::SceneObject::Shape::kCylinder;
  o.size = {0.020, 0.040, 0};
  o.position_W = {x_mm * 1e-3, y_mm * 1e-3, 0.020};
  o.dynamic = true;
  o.mass = 0.009;
  return o;
}

// Taken at another time than the scene: its noise is independent of the scene's frames.
BackgroundModel Background(sim::Scene empty) {
  empty.seed += 1000;
  sim::Simulation s(empty);
  return BackgroundFromFrame(s.camera().CaptureAveraged(kFrames), kFrames);
}

struct Found {
  ChangeResult changes;
  std::vector<ObjectEstimate> objects;
  sim::SimTruth truth;
};

Found Find(const BackgroundModel& bg, const sim::Scene& scene) {
  sim::Simulation s(scene);
  s.clock().Advance(0.5);  // let the objects settle on the table
  Found r;
  const tof::Frame f = s.camera().CaptureAveraged(kFrames);
  r.changes = DetectChanges(bg, f, kFrames, ChangeConfig{});
  for (const ChangeSegment& seg : r.changes.segments) {
    std::string why;
    const auto e = LocateObject(bg, f, seg, &why);
    EXPECT_TRUE(e.has_value()) << why;
    if (e) r.objects.push_back(*e);
  }
  r.truth = s.Truth();
  return r;
}

TEST(ObjectFinder, EmptySceneHasNoObject) {
  const sim::Scene scene = sim::DefaultScene();
  const Found r = Find(Background(scene), scene);
  EXPECT_TRUE(r.changes.reason.empty());
  EXPECT_TRUE(r.changes.segments.empty());
  EXPECT_LT(r.changes.changed_fraction, 0.01);
}

TEST(ObjectFinder, CylinderAxisWithinTwoMillimetres) {
  const sim::Scene empty = sim::DefaultScene();
  const BackgroundModel bg = Background(empty);
  for (const auto& [x, y] : {std::pair{150.0, 100.0}, {250.0, 50.0}, {0.0, 200.0}, {200.0, 180.0}}) {
    sim::Scene scene = empty;
    scene.objects.push_back(Cylinder("cylinder", x, y));
    const Found r = Find(bg, scene);
    ASSERT_EQ(r.objects.size(), 1u) << x << " " << y;
    const ObjectEstimate& e = r.objects[0];
    const Vector3 truth = r.truth.objects[0].X_CO.translation();
    const double surface_error = (e.surface_C - truth).norm();
    const double axis_error = (e.axis_C - truth).norm();
    std::printf("at (%.0f, %.0f) mm: %d px, axis error %.2f mm, surface centroid %.2f mm from the axis, width %.1f "
                "mm, height %.1f mm\n",
                x, y, e.pixels, axis_error * 1e3, surface_error * 1e3, e.width * 1e3, e.height * 1e3);
    {
      const Vector3 n = e.table.normal_C;
      Vector3 sight = e.surface_C - n.dot(e.surface_C) * n;
      sight.normalize();
      const Vector3 across = n.cross(sight);
      const Vector3 d = e.axis_C - truth;
      std::printf("  error up %.2f sight %.2f across %.2f mm\n", n.dot(d) * 1e3, sight.dot(d) * 1e3, across.dot(d) * 1e3);
    }
    EXPECT_LT(axis_error, 0.002);
    EXPECT_LT(axis_error, surface_error);  // the axis estimate corrects the surface centroid
    EXPECT_NEAR(e.width, 0.020, 0.004);
    EXPECT_NEAR(e.height, 0.040, 0.004);
  }
}

TEST(ObjectFinder, TwoObjectsLargestFirst) {
  const sim::Scene empty = sim::DefaultScene();
  sim::Scene scene = empty;
  scene.objects.push_back(Cylinder("small", 150, 100));
  sim::SceneObject cube;
  cube.name = "cube";
  cube.size = {0.030, 0.030, 0.030};
  cube.position_W = {0.000, 0.150, 0.015};
  cube.dynamic = true;
  cube.mass = 0.02;
  scene.objects.push_back(cube);
  const Found r = Find(Background(empty), scene);
  ASSERT_EQ(r.changes.segments.size(), 2u);
  EXPECT_GE(r.changes.segments[0].pixels.size(), r.changes.segments[1].pixels.size());
  ASSERT_EQ(r.objects.size(), 2u);
  // The larger is the cube.
  const Vector3 cube_C = r.truth.objects[1].X_CO.translation();
  EXPECT_LT((r.objects[0].axis_C - cube_C).norm(), 0.008);
}

TEST(ObjectFinder, BackgroundFromAnotherCameraPoseIsReported) {
  const sim::Scene empty = sim::DefaultScene();
  const BackgroundModel bg = Background(empty);
  sim::Scene moved = empty;
  moved.camera.position_W += Vector3(0.0, -0.2, 0.15);
  const Found r = Find(bg, moved);
  EXPECT_FALSE(r.changes.reason.empty());
  EXPECT_NE(r.changes.reason.find("another camera pose"), std::string::npos) << r.changes.reason;
}

TEST(ObjectFinder, ExclusionMaskRemovesObject) {
  const sim::Scene empty = sim::DefaultScene();
  const BackgroundModel bg = Background(empty);
  sim::Scene scene = empty;
  scene.objects.push_back(Cylinder("cylinder", 150, 100));
  sim::Simulation s(scene);
  s.clock().Advance(0.5);
  const tof::Frame f = s.camera().CaptureAveraged(kFrames);
  const ChangeResult all = DetectChanges(bg, f, kFrames, ChangeConfig{});
  ASSERT_EQ(all.segments.size(), 1u);
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(f.pixel_count()), 0);
  for (const int i : all.segments[0].pixels) mask[static_cast<std::size_t>(i)] = 1;
  EXPECT_TRUE(DetectChanges(bg, f, kFrames, ChangeConfig{}, mask).segments.empty());
}

// At 1.3 m the paper's cylinder is 2–4 pixels across and dim: its lower part, near the
// table, differs from the background by less than 6σ. The hysteresis keeps it: without it
// (grow_k_sigma = k_sigma) the segment is smaller, at some placements below the minimum size.
TEST(ObjectFinder, DimCylinderAtOnePointThreeMetresIsFoundWhole) {
  sim::Scene empty = sim::DefaultScene();
  const Vector3 base_W = empty.arm.X_WB().translation();
  const Vector3 d = empty.camera.position_W - base_W;
  empty.camera.position_W = base_W + d * (1.3 / d.norm());
  const BackgroundModel bg = Background(empty);
  for (const auto& [x, y] : {std::pair{127.0, 117.0}, {152.0, 117.0}, {200.0, 0.0}, {108.0, 110.0}}) {
    sim::Scene scene = empty;
    scene.objects.push_back(Cylinder("cylinder", x, y));
    sim::Simulation s(scene);
    s.clock().Advance(0.5);
    const tof::Frame f = s.camera().CaptureAveraged(kFrames);
    const ChangeResult with = DetectChanges(bg, f, kFrames, ChangeConfig{});
    ChangeConfig single;
    single.grow_k_sigma = single.k_sigma;
    single.min_pixels = 1;
    const ChangeResult without = DetectChanges(bg, f, kFrames, single);
    ASSERT_EQ(with.segments.size(), 1u) << x << " " << y;
    const std::size_t strong = without.segments.empty() ? 0 : without.segments[0].pixels.size();
    std::printf("at (%.0f, %.0f) mm: %zu pixels with the hysteresis, %zu without\n", x, y,
                with.segments[0].pixels.size(), strong);
    EXPECT_GT(with.segments[0].pixels.size(), strong);
    std::string why;
    const auto e = LocateObject(bg, f, with.segments[0], &why);
    ASSERT_TRUE(e.has_value()) << why;
    // One placement's error: the 50-frame average's range noise there is about 12 mm a pixel
    // over some 20 pixels (the axis fit weighted against its prior: 0.9-3.3 mm here; the fit
    // alone once put one 11.9 mm off). The RMS over placements (bar 2 mm) is pick_bench's.
    const double error = (e->axis_C - s.Truth().objects[0].X_CO.translation()).norm();
    std::printf("  axis error %.2f mm, width %.1f mm, height %.1f mm\n", error * 1e3, e->width * 1e3, e->height * 1e3);
    EXPECT_LT(error, 0.005);
    EXPECT_NEAR(e->height, 0.040, 0.006);
  }
}

// The arm volume, from the true model and pose: an object against the base touches the arm,
// one 150 mm out does not; an arm parked 40 µs away from where it was for the background is
// a change without the volume's mask and none with it.
TEST(ObjectFinder, ArmVolumeMasksTheArmAndMarksAnObjectTouchingIt) {
  const sim::Scene empty = sim::DefaultScene();
  const BackgroundModel bg = Background(empty);
  const sim::SimTruth truth = sim::Simulation(empty).Truth();
  const ArmVolume volume(empty.arm.model, truth.X_CB(), empty.arm.initial_pulses_us);
  auto find = [&](const sim::Scene& scene, const ArmVolume* arm) {
    sim::Simulation s(scene);
    s.clock().Advance(0.5);
    return FindObjects(bg, s.camera().CaptureAveraged(kFrames), kFrames, ChangeConfig{}, arm);
  };
  {
    sim::Scene scene = empty;
    // The base housing is 47 mm in radius: the cylinder's side 3 mm from it, beside the base
    // as the camera sees it (so against the table, not the housing).
    const Vector3 base_W = empty.arm.X_WB().translation();
    scene.objects.push_back(Cylinder("beside_base", base_W.x() * 1e3 - 60, base_W.y() * 1e3 + 7));
    const FindResult r = find(scene, &volume);
    ASSERT_FALSE(r.objects.empty());
    EXPECT_TRUE(r.objects[0].touches_arm()) << r.objects[0].pixels_touching_arm;
  }
  {
    sim::Scene scene = empty;
    scene.objects.push_back(Cylinder("away", 150, 100));
    const FindResult r = find(scene, &volume);
    ASSERT_EQ(r.objects.size(), 1u);
    EXPECT_FALSE(r.objects[0].touches_arm()) << r.objects[0].pixels_touching_arm;
  }
  {
    sim::Scene moved = empty;
    moved.arm.initial_pulses_us[1] += 40;  // the shoulder
    moved.arm.initial_pulses_us[2] -= 40;  // the elbow
    EXPECT_FALSE(find(moved, nullptr).objects.empty());
    EXPECT_TRUE(find(moved, &volume).objects.empty());
  }
}

}  // namespace
}  // namespace tofarm::objects
