#include "tofarm/sim/analytic_caster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace tofarm::sim {
namespace {

using common::Vector3;

const Material kGrey{Material::Kind::kLambertian, 0.5};
const Material kRetro{Material::Kind::kRetroReflective, 3.0};

TEST(AnalyticCasterTest, PlaneHitFromEitherSideWithNormalFacingTheRay) {
  AnalyticCaster world;
  world.AddPlane({0, 0, 2}, {0, 0, 3}, kGrey);
  const Vector3 d = Vector3(0.3, -0.2, 1).normalized();
  const auto hit = world.Cast({0, 0, 0}, d);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 2 / d.z(), 1e-12);
  EXPECT_LT(hit->normal_W.dot(d), 0);
  EXPECT_NEAR(hit->normal_W.norm(), 1, 1e-12);
  const auto back = world.Cast({0, 0, 5}, -d);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->distance, 3 / d.z(), 1e-12);
  EXPECT_LT(back->normal_W.dot(-d), 0);
  // Parallel and receding rays miss.
  EXPECT_FALSE(world.Cast({0, 0, 0}, {1, 0, 0}));
  EXPECT_FALSE(world.Cast({0, 0, 0}, -d));
}

TEST(AnalyticCasterTest, NearestOfSeveralAndBoundsOfRectanglesAndDiscs) {
  AnalyticCaster world;
  world.AddPlane({0, 0, 3}, {0, 0, 1}, kGrey);
  world.AddRectangle({0.5, 0, 2}, {0, 0, 1}, {1, 0, 0}, 0.25, 0.1, kGrey);
  world.AddDisc({-0.5, 0, 1}, {0, 0, 1}, 0.1, kRetro);
  EXPECT_EQ(world.surface_count(), 3);
  auto depth = [&](double x, double y) {
    const Vector3 d = Vector3(x, y, 1).normalized();
    return world.Cast({0, 0, 0}, d)->distance * d.z();
  };
  EXPECT_NEAR(depth(0.36 / 2, 0), 2, 1e-12);        // inside the rectangle (x = 0.36 at z = 2)
  EXPECT_NEAR(depth(0.8 / 2, 0), 3, 1e-12);         // beyond its half size 0.25 along x
  EXPECT_NEAR(depth(0.5 / 2, 0.12 / 2), 3, 1e-12);  // beyond its half size 0.1 along y
  EXPECT_NEAR(depth(-0.45, 0.05), 1, 1e-12);        // on the disc
  EXPECT_NEAR(depth(-0.45, 0.095), 3, 1e-12);       // off the disc (radius 0.1 at z = 1)
  const Vector3 d = Vector3(-0.5, 0, 1).normalized();
  EXPECT_EQ(world.Cast({0, 0, 0}, d)->material.kind, Material::Kind::kRetroReflective);
}

TEST(AnalyticCasterTest, RejectsDegenerateSurfaces) {
  AnalyticCaster world;
  EXPECT_THROW(world.AddPlane({0, 0, 0}, {0, 0, 0}, kGrey), std::invalid_argument);
  EXPECT_THROW(world.AddRectangle({0, 0, 0}, {0, 0, 1}, {0, 0, 2}, 1, 1, kGrey),
               std::invalid_argument);
  EXPECT_THROW(world.AddRectangle({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 0, 1, kGrey),
               std::invalid_argument);
  EXPECT_THROW(world.AddDisc({0, 0, 0}, {0, 0, 1}, -1, kGrey), std::invalid_argument);
}

}  // namespace
}  // namespace tofarm::sim
