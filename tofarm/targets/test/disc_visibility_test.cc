// PredictDiscVisibility: an arm seen square from the discs' side shows every disc whole; a
// part put in front of a disc hides it (wholly, or the half it covers; one just clear of its
// edge only when the disc is grown by edge_margin); a disc facing away is
// NaN; a disc below the table's top is hidden from a camera above it; bad configs throw.
#include "tofarm/targets/disc_visibility.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tofarm::targets {
namespace {

using common::Matrix3;
using common::RigidTransform;
using common::Vector3;

arm::ArmGeometry Geometry() { return arm::Al5dPreset().geometry; }

// A camera at p_B looking at `at_B` (C's z along the view, any roll): X_CB.
RigidTransform CameraAt(const Vector3& p_B, const Vector3& at_B) {
  const Vector3 z = (at_B - p_B).normalized();
  const Vector3 x = common::AnyOrthogonal(z).normalized();
  Matrix3 R_BC;
  R_BC.col(0) = x;
  R_BC.col(1) = z.cross(x);
  R_BC.col(2) = z;
  RigidTransform X_BC = RigidTransform::Identity();
  X_BC.linear() = R_BC;
  X_BC.translation() = p_B;
  return X_BC.inverse();
}

// The arm raised (shoulder 60°, elbow −60°, wrist 0) at base yaw 0: the discs face B's +y.
const arm::JointAngles kRaised{0, 1.047, -1.047, 0};

TEST(DiscVisibilityTest, AnArmSeenFromTheDiscsSideShowsEveryDiscWhole) {
  const arm::ArmGeometry g = Geometry();
  const arm::ArmShape shape = arm::BoxesShape(g, 0.070, 0.02);
  for (const double side : {0.0, 0.5, -0.5}) {  // square on, and 27° to either side
    const RigidTransform X_CB = CameraAt(Vector3(0.15 + side, 1.0, 0.15), Vector3(0.15, 0, 0.15));
    const std::vector<double> v = PredictDiscVisibility(g, shape, kRaised, X_CB);
    ASSERT_EQ(v.size(), 4u);
    for (double f : v) EXPECT_DOUBLE_EQ(f, 1.0) << "side " << side;
  }
}

TEST(DiscVisibilityTest, APartInFrontOfADiscHidesIt) {
  const arm::ArmGeometry g = Geometry();
  // Square on to the shoulder disc (B's origin + target_offset along y).
  const RigidTransform X_CB = CameraAt(Vector3(0, 1.0, 0), Vector3(0, 0, 0));
  // A plate on the upper arm 20 mm in front of the shoulder disc (at the link's origin,
  // target_offset along y): the whole disc behind it, then only the half with x > 0.
  arm::ArmShape shape = arm::BoxesShape(g, 0.070, 0.02);
  arm::ShapePrimitive plate;
  plate.name = "plate";
  plate.link = arm::ShapeLink::kUpperArm;
  plate.centre = Vector3(0, g.target_offset + 0.020, 0);
  plate.half = Vector3(0.030, 0.001, 0.030);
  shape.parts.push_back(plate);
  std::vector<double> v = PredictDiscVisibility(g, shape, kRaised, X_CB);
  EXPECT_DOUBLE_EQ(v[0], 0.0);
  for (int k = 1; k < 4; ++k) EXPECT_DOUBLE_EQ(v[static_cast<std::size_t>(k)], 1.0);
  // The camera 0.96 m away on the disc's axis: 20 mm in front moves the plate's shadow's edge
  // by 0.3 mm at most.
  shape.parts.back().centre.x() = 0.030;
  v = PredictDiscVisibility(g, shape, kRaised, X_CB);
  EXPECT_NEAR(v[0], 0.5, 0.08);
  // The plate's edge 1.2 mm beyond the samples' outer ring (0.97 r; its shadow on the disc's
  // plane 0.3 mm farther out): clear of the disc grown by the default 1 mm; grown by 2 mm
  // (edge_margin), partly hidden.
  shape.parts.back().centre.x() = 0.97 * 0.5 * g.target_diameter + 0.0012 + 0.030;
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(g, shape, kRaised, X_CB)[0], 1.0);
  DiscVisibilityConfig grown;
  grown.edge_margin = 0.002;
  const double v_grown = PredictDiscVisibility(g, shape, kRaised, X_CB, grown)[0];
  EXPECT_LT(v_grown, 1.0);
  EXPECT_GT(v_grown, 0.8);
  // Without the plate the disc is whole again: the hidden share is the plate's, not a default.
  shape.parts.pop_back();
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(g, shape, kRaised, X_CB)[0], 1.0);
}

TEST(DiscVisibilityTest, ADiscFacingAwayIsNotKnownAndOneBelowTheTableIsHidden) {
  const arm::ArmGeometry g = Geometry();
  const arm::ArmShape shape = arm::BoxesShape(g, 0.070, 0.02);
  // From behind (B's −y): every disc faces away.
  const RigidTransform behind = CameraAt(Vector3(0.15, -1.0, 0.15), Vector3(0.15, 0, 0.15));
  for (double f : PredictDiscVisibility(g, shape, kRaised, behind)) EXPECT_TRUE(std::isnan(f));
  // The arm reaching down, its tool disc below the table's top 70 mm below B, the camera above.
  const arm::JointAngles down{0, 0.0, -0.9, -0.6};
  const arm::ArmPoints p = arm::ForwardKinematics(g, down);
  ASSERT_LT(p.tool_target->z(), -0.070 - 0.5 * g.target_diameter);
  const RigidTransform above = CameraAt(Vector3(0.15, 1.0, 0.40), Vector3(0.15, 0, 0));
  DiscVisibilityConfig with_table;
  with_table.table_below_base = 0.070;
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(g, shape, down, above, with_table)[3], 0.0);
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(g, shape, down, above)[3], 1.0);
}

// The ArmModel overloads: arm::MakeArmShape(kind, model) is the shape of the model's geometry
// down to its workspace's table, without fingers; PredictDiscVisibility(model, ...) takes the
// workspace's table unless the config names one.
TEST(DiscVisibilityTest, TheArmModelOverloadsTakeTheWorkspacesTable) {
  arm::ArmModel a = arm::Al5dPreset();
  a.workspace.table_below_base = 0.070;
  for (const arm::ShapeKind kind : {arm::ShapeKind::kBoxes, arm::ShapeKind::kAl5d}) {
    EXPECT_EQ(arm::ShapeKindFromName(arm::ShapeKindName(kind)), kind);
    const arm::ArmShape from_model = arm::MakeArmShape(kind, a);
    const arm::ArmShape expected = arm::MakeArmShape(kind, a.geometry, 0.070, -1);
    ASSERT_EQ(from_model.parts.size(), expected.parts.size());
    for (std::size_t i = 0; i < expected.parts.size(); ++i) {
      EXPECT_EQ(from_model.parts[i].name, expected.parts[i].name);
      EXPECT_EQ(from_model.parts[i].centre, expected.parts[i].centre) << expected.parts[i].name;
      EXPECT_EQ(from_model.parts[i].half, expected.parts[i].half) << expected.parts[i].name;
    }
  }
  EXPECT_FALSE(arm::ShapeKindFromName("cubes"));
  // The tool disc below the table's top, the camera above (as in the geometry's test).
  const arm::JointAngles down{0, 0.0, -0.9, -0.6};
  const arm::PulsesResult pulses = arm::PulsesFromAngles(a, down);
  ASSERT_TRUE(pulses.pulses);
  const arm::ArmShape shape = arm::MakeArmShape(arm::ShapeKind::kBoxes, a);
  const RigidTransform above = CameraAt(Vector3(0.15, 1.0, 0.40), Vector3(0.15, 0, 0));
  EXPECT_LT(PredictDiscVisibility(a, shape, *pulses.pulses, above)[3], 0.5);
  DiscVisibilityConfig deeper;
  deeper.table_below_base = 0.5;
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(a, shape, *pulses.pulses, above, deeper)[3], 1.0);
  a.workspace.table_below_base.reset();
  EXPECT_DOUBLE_EQ(PredictDiscVisibility(a, shape, *pulses.pulses, above)[3], 1.0);
}

TEST(DiscVisibilityTest, ThePulsesGoThroughTheServoMapsAndBadConfigsThrow) {
  const arm::ArmModel a = arm::Al5dPreset();
  const arm::ArmShape shape = arm::BoxesShape(a.geometry, 0.070, 0.02);
  const RigidTransform X_CB = CameraAt(Vector3(0.15, 1.0, 0.15), Vector3(0.15, 0, 0.15));
  const arm::PulseWidths pulses = {1500, 1600, 1400, 1500, 1500};
  EXPECT_EQ(PredictDiscVisibility(a, shape, pulses, X_CB),
            PredictDiscVisibility(a.geometry, shape, arm::AnglesFromPulses(a, pulses), X_CB));
  arm::ArmGeometry three = a.geometry;
  three.tool_target.reset();
  EXPECT_EQ(PredictDiscVisibility(three, shape, kRaised, X_CB).size(), 3u);
  DiscVisibilityConfig bad;
  bad.rings = 0;
  EXPECT_THROW(PredictDiscVisibility(a.geometry, shape, kRaised, X_CB, bad), std::invalid_argument);
  bad = {};
  bad.edge_margin = -0.001;
  EXPECT_THROW(PredictDiscVisibility(a.geometry, shape, kRaised, X_CB, bad), std::invalid_argument);
  bad = {};
  bad.tolerance = -1;
  EXPECT_THROW(PredictDiscVisibility(a.geometry, shape, kRaised, X_CB, bad), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::targets
