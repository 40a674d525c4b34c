#include "tofarm/markerless/arm_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "tofarm/common/units.h"
#include "tofarm/tof/frame.h"

namespace tofarm::markerless {
namespace {

using common::RigidTransform;
using common::Vector3;

TEST(ShapeDistanceTest, BoxAndCylinderSignedDistances) {
  arm::ShapePrimitive box{"b", arm::ShapeLink::kBase, arm::ShapePrimitive::Kind::kBox, Vector3::Zero(),
                          common::Matrix3::Identity(), Vector3(0.01, 0.02, 0.03)};
  EXPECT_NEAR(arm::PrimitiveDistance(box, Vector3(0.015, 0, 0)), 0.005, 1e-15);
  EXPECT_NEAR(arm::PrimitiveDistance(box, Vector3(0, 0, 0)), -0.01, 1e-15);
  EXPECT_NEAR(arm::PrimitiveDistance(box, Vector3(0.013, 0.024, 0)), 0.005, 1e-15);  // 3-4-5 at the edge
  arm::ShapePrimitive cyl = box;
  cyl.kind = arm::ShapePrimitive::Kind::kCylinder;
  cyl.half = Vector3(0.01, 0.01, 0.05);
  EXPECT_NEAR(arm::PrimitiveDistance(cyl, Vector3(0.006, 0.008, 0.0)), 0.0, 1e-12);
  EXPECT_NEAR(arm::PrimitiveDistance(cyl, Vector3(0, 0, 0.06)), 0.01, 1e-12);
  EXPECT_NEAR(arm::PrimitiveDistance(cyl, Vector3(0, 0, 0.045)), -0.005, 1e-12);
}

// Points spread over every part's surface (uniform by area), in C.
std::vector<Vector3> SampleSurface(const arm::ArmShape& shape, const arm::ArmModel& arm, const arm::PulseWidths& pulses,
                                   const RigidTransform& X_CB, int count, double noise, std::mt19937& rng) {
  const arm::JointAngles q = arm::AnglesFromPulses(arm, pulses);
  const auto links = arm::LinkPoses(arm.geometry, q.base, q.shoulder, q.elbow, q.wrist);
  std::vector<double> areas;
  for (const auto& p : shape.parts) {
    const Vector3& h = p.half;
    areas.push_back(p.kind == arm::ShapePrimitive::Kind::kBox
                        ? 8 * (h.x() * h.y() + h.y() * h.z() + h.x() * h.z())
                        : 2 * common::kPi * h.x() * (2 * h.z()) + 2 * common::kPi * h.x() * h.x());
  }
  std::discrete_distribution<int> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, noise);
  std::vector<Vector3> out;
  for (int k = 0; k < count; ++k) {
    const arm::ShapePrimitive& p = shape.parts[static_cast<std::size_t>(pick(rng))];
    Vector3 local(u(rng) * p.half.x(), u(rng) * p.half.y(), u(rng) * p.half.z());
    if (p.kind == arm::ShapePrimitive::Kind::kBox) {
      const int axis = static_cast<int>((u(rng) + 1) * 1.5) % 3;
      local[axis] = (u(rng) > 0 ? 1 : -1) * p.half[axis];
    } else {
      const double a = (u(rng) + 1) * common::kPi;
      local.x() = p.half.x() * std::cos(a);
      local.y() = p.half.x() * std::sin(a);
    }
    const int l = static_cast<int>(p.link);
    const Vector3 p_B = links.R_BL[static_cast<std::size_t>(l)] * (p.centre + p.R_LP * local) +
                        links.p_BL[static_cast<std::size_t>(l)];
    out.push_back(X_CB * p_B + Vector3(n(rng), n(rng), n(rng)));
  }
  return out;
}

// The fit recovers a known X_CB and servo maps from synthetic clouds of its own model (1 mm
// noise, a table plane in every cloud) from a prior 20 mm and 70° (about z_B) off.
TEST(ArmFitTest, RecoversKnownPoseAndMapsFromSyntheticClouds) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  arm::ArmModel truth = nominal;
  const double dg[4] = {0.04, -0.05, 0.03, -0.06}, doff[4] = {0, 4, -5, 3};
  for (int j = 0; j < 4; ++j) {
    truth.servos[j].gain_deg_per_us *= 1 + dg[j];
    truth.servos[j].offset_deg += doff[j];
  }
  const arm::ArmShape shape = arm::Al5dShape(nominal.geometry, 0.070, 0.03);
  const RigidTransform true_X_CB = common::MakeTransform(
      (Eigen::AngleAxisd(-2.0, Vector3::UnitX()) * Eigen::AngleAxisd(0.4, Vector3::UnitZ())).toRotationMatrix(),
      Vector3(0.05, 0.1, 0.9));
  std::mt19937 rng(7);
  std::vector<PoseCloud> poses;
  auto add = [&](double b, double s, double e, double w) {
    PoseCloud pc;
    pc.pulses = {b, s, e, w, 1500};
    pc.p_C = SampleSurface(shape, truth, pc.pulses, true_X_CB, 300, 0.001, rng);
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    for (int k = 0; k < 200; ++k) pc.p_C.push_back(true_X_CB * Vector3(u(rng), u(rng), -0.070));
    poses.push_back(pc);
  };
  for (double b : {1200.0, 1400.0, 1600.0, 1800.0}) add(b, 1500, 1500, 1500);
  for (double s : {1200.0, 1350.0, 1650.0}) add(1500, s, 1500, 1700);
  for (double e : {1150.0, 1350.0, 1700.0}) add(1500, 1500, e, 1500);
  for (double w : {900.0, 1300.0, 1900.0, 2200.0}) add(1500, 1500, 1500, w);
  const RigidTransform prior = common::MakeTransform(
      true_X_CB.linear() * Eigen::AngleAxisd(common::DegToRad(70), Vector3::UnitZ()).toRotationMatrix(),
      true_X_CB.translation() + Vector3(0.015, -0.01, 0.01));
  const ArmFitResult fit = FitArm(poses, nominal, shape, prior);
  ASSERT_TRUE(fit.converged) << fit.message;
  ASSERT_TRUE(fit.covariance_ok);
  EXPECT_LT(fit.residual_rms_mm, 1.6);
  const Vector3 dt_mm = 1e3 * (fit.X_CB.translation() - true_X_CB.translation());
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(dt_mm[i]), 4 * fit.translation_sigma_mm[i] + 0.05) << i;
  // Gains and offsets (the base offset is the gauge: B turns instead).
  for (int j = 0; j < 4; ++j) {
    const double ge = fit.arm.servos[j].gain_deg_per_us - truth.servos[j].gain_deg_per_us;
    EXPECT_LT(std::abs(ge), 4 * fit.gain_sigma_deg_per_us[j] + 1e-5) << j;
    if (j == 0) continue;
    const double oe = fit.arm.servos[j].offset_deg - truth.servos[j].offset_deg;
    EXPECT_LT(std::abs(oe), 4 * fit.offset_sigma_deg[j] + 0.01) << j;
  }
  // The tool centre point in C agrees for a pose the fit never saw.
  const arm::PulseWidths held{1450, 1380, 1620, 1350, 1500};
  auto tcp = [&](const arm::ArmModel& a, const RigidTransform& X) {
    return X * arm::ForwardKinematics(a.geometry, arm::AnglesFromPulses(a, held)).tcp;
  };
  EXPECT_LT(1e3 * (tcp(fit.arm, fit.X_CB) - tcp(truth, true_X_CB)).norm(), 0.5);
}

// disc_mask_mm: of the model's surface points, those within the mask of a disc's centre (where
// the arm puts the discs: target_offset from the joints, the tool target) are left out, the
// others are counted as before.
TEST(ArmFitTest, DiscMaskLeavesOutThePointsNearTheDiscsOnly) {
  const arm::ArmModel a = arm::Al5dPreset();
  const arm::ArmShape shape = arm::Al5dShape(a.geometry, 0.070, 0.03);
  const RigidTransform X_CB = common::MakeTransform(
      (Eigen::AngleAxisd(-2.0, Vector3::UnitX()) * Eigen::AngleAxisd(0.4, Vector3::UnitZ())).toRotationMatrix(),
      Vector3(0.05, 0.1, 0.9));
  std::mt19937 rng(3);
  PoseCloud near_discs, elsewhere;
  near_discs.pulses = elsewhere.pulses = {1500, 1400, 1600, 1500, 1500};
  const arm::ArmPoints fk = arm::ForwardKinematics(a.geometry, arm::AnglesFromPulses(a, near_discs.pulses));
  ASSERT_TRUE(fk.tool_target.has_value());  // the preset's fourth disc
  // Points on the surface and at the discs' centres themselves (a disc pixel that did not saturate).
  std::vector<Vector3> cloud = SampleSurface(shape, a, near_discs.pulses, X_CB, 6000, 0, rng);
  for (const arm::Target t : arm::kAllTargets) cloud.push_back(X_CB * *fk.target(t));
  const double mask_mm = 20;
  for (const Vector3& p_C : cloud) {
    double nearest = 1e9;
    for (const arm::Target t : arm::kAllTargets) nearest = std::min(nearest, (X_CB.inverse() * p_C - *fk.target(t)).norm());
    if (nearest < common::MmToM(mask_mm) - 1e-4) near_discs.p_C.push_back(p_C);
    if (nearest > common::MmToM(mask_mm) + 1e-4) elsewhere.p_C.push_back(p_C);
  }
  ASSERT_GT(near_discs.p_C.size(), 20u);
  ArmFitConfig config;
  config.fit_base_parts = true;  // count the shoulder's points too
  const CloudResidual all_near = EvaluateFit({near_discs}, a, shape, X_CB, config, 10);
  const CloudResidual all_elsewhere = EvaluateFit({elsewhere}, a, shape, X_CB, config, 10);
  EXPECT_GT(all_near.points, 20);
  config.disc_mask_mm = mask_mm;
  EXPECT_EQ(EvaluateFit({near_discs}, a, shape, X_CB, config, 10).points, 0);
  EXPECT_EQ(EvaluateFit({elsewhere}, a, shape, X_CB, config, 10).points, all_elsewhere.points);
  config.disc_mask_mm = -1;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config.disc_mask_mm = 0;
  config.coarse_gate_mm = -1;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

// A 12 × 10 frame looking at a wall 1.5 m away with a 4 × 4 block 0.9 m away; the block's
// left column is mixed with the wall (1.2 m, a flying pixel). The edge test keeps the block's
// pixels and the wall's away from the block, and drops the flying ones and the wall's beside
// the block (both behind a nearer neighbour).
TEST(CloudFromFrameTest, EdgeStepDropsSilhouettePixels) {
  tof::Frame frame;
  frame.Resize(12, 10);
  for (int r = 0; r < frame.height; ++r) {
    for (int c = 0; c < frame.width; ++c) {
      const std::size_t i = static_cast<std::size_t>(r * frame.width + c);
      const bool block = r >= 3 && r < 7 && c >= 4 && c < 8;
      const bool mixed = block && c == 4;
      const float d = mixed ? 1.2f : block ? 0.9f : 1.5f;
      frame.distance[i] = d;
      frame.x[i] = 0.004f * static_cast<float>(c - 6) * d;
      frame.y[i] = 0.004f * static_cast<float>(r - 5) * d;
      frame.z[i] = d;
      frame.flags[i] = tof::kPixelValid;
    }
  }
  EXPECT_EQ(CloudFromFrame(frame).size(), 120u);
  const std::vector<Vector3> kept = CloudFromFrame(frame, 1, 0.02);
  int near = 0, mixed = 0;
  for (const Vector3& p : kept) {
    if (std::abs(p.z() - 1.2) < 1e-6) ++mixed;
    if (std::abs(p.z() - 0.9) < 1e-6) ++near;
  }
  EXPECT_EQ(mixed, 0);
  EXPECT_EQ(near, 12);
  EXPECT_EQ(kept.size(), 120u - 4 - 16);
  EXPECT_THROW(CloudFromFrame(frame, 1, -0.01), std::invalid_argument);
  // step_behind (every pixel kept, row by row): 0 inside the block and on the far wall, 0.3 m
  // on a mixed pixel (beside the block) and on the wall beside one, 0.6 m on the wall beside
  // the block.
  std::vector<double> step;
  ASSERT_EQ(CloudFromFrame(frame, 1, 0, &step).size(), 120u);
  ASSERT_EQ(step.size(), 120u);
  auto at = [&](int r, int c) { return step[static_cast<std::size_t>(r * 12 + c)]; };
  EXPECT_NEAR(at(4, 6), 0.0, 1e-3);  // the rays fan out: ranges differ by a little within a plane
  EXPECT_NEAR(at(0, 0), 0.0, 1e-3);
  EXPECT_NEAR(at(3, 4), 0.3, 0.01);
  EXPECT_NEAR(at(3, 3), 0.3, 0.01);
  EXPECT_NEAR(at(2, 5), 0.6, 0.01);
  // A valid pixel that saturated in some frame of an average (a disc's edge) is left out.
  frame.flags[5 * frame.width + 6] |= tof::kPixelSaturated;
  EXPECT_EQ(CloudFromFrame(frame).size(), 119u);
}

// The model-predicted silhouette: a box 1 m ahead of the camera (B's axes those of C) is
// seen whole by the pixels inside it, at its outline by the pixel on its edge, and a box in
// front of it makes a range jump. 220 px focal length, half a pixel to each side.
TEST(SeesOutlineTest, EdgesAndRangeJumpsAreOutlines) {
  arm::ArmShape shape;
  shape.parts.push_back({"far", arm::ShapeLink::kBase, arm::ShapePrimitive::Kind::kBox, Vector3(0, 0, 1),
                         common::Matrix3::Identity(), Vector3(0.05, 0.05, 0.01)});
  const arm::ArmModel a = arm::Al5dPreset();
  const arm::JointAngles q{};
  const RigidTransform X_CB = RigidTransform::Identity();
  const double f = 220, px = 0.99 / f;  // a pixel at the front face (0.99 m), m
  auto sees = [&](double x, double y) {
    return SeesOutline(shape, a.geometry, q, X_CB, Vector3(x, y, 0.99), 0.5, f, 0.010);
  };
  EXPECT_FALSE(sees(0, 0));
  EXPECT_FALSE(sees(0.03, -0.02));
  EXPECT_TRUE(sees(0.05 - 0.2 * px, 0));   // the edge within half a pixel
  EXPECT_FALSE(sees(0.05 - 0.7 * px, 0));  // beyond it
  EXPECT_TRUE(sees(0.07, 0));              // off the box
  // A nearer box covering x < 0: the pixels at its edge see both (a 40 mm jump).
  shape.parts.push_back({"near", arm::ShapeLink::kBase, arm::ShapePrimitive::Kind::kBox, Vector3(-0.03, 0, 0.95),
                         common::Matrix3::Identity(), Vector3(0.03, 0.03, 0.005)});
  EXPECT_TRUE(sees(0.2 * px, 0));
  EXPECT_FALSE(sees(0.02, 0));
}

// A frame of the shape posed at `pulses` (no background: a ray that misses is invalid) by a
// 176 × 144 camera of focal length `f` at X_CB: each pixel casts 3 × 3 sub-rays; a pixel all of
// whose sub-rays hit sees the arm at its own ray's hit (pure), one some of whose hit is a
// silhouette's mixed pixel: its range is the hits' mean pulled back by 25 mm times the fraction
// that missed (a mix with a farther background moves a point back along its ray).
tof::Frame RenderWithMixedPixels(const arm::ArmShape& shape, const arm::ArmModel& arm, const arm::PulseWidths& pulses,
                                 const RigidTransform& X_CB, double f, int* mixed) {
  const arm::JointAngles q = arm::AnglesFromPulses(arm, pulses);
  const auto links = arm::LinkPoses(arm.geometry, q.base, q.shoulder, q.elbow, q.wrist);
  const RigidTransform X_BC = X_CB.inverse();
  tof::Frame frame;
  frame.Resize(176, 144);
  auto ray = [&](double u, double v) { return Vector3((u - 88) / f, (v - 72) / f, 1).normalized(); };
  auto hit = [&](const Vector3& d_C) { return arm::ShapeRayHit(shape, links, X_BC.translation(), X_BC.linear() * d_C); };
  std::vector<double> centre(static_cast<std::size_t>(frame.pixel_count()));
  for (int r = 0; r < frame.height; ++r) {
    for (int c = 0; c < frame.width; ++c) centre[static_cast<std::size_t>(r * frame.width + c)] = hit(ray(c, r));
  }
  for (int r = 1; r + 1 < frame.height; ++r) {
    for (int c = 1; c + 1 < frame.width; ++c) {
      const std::size_t i = static_cast<std::size_t>(r * frame.width + c);
      const std::size_t w = static_cast<std::size_t>(frame.width);
      if (!std::isfinite(centre[i]) && !std::isfinite(centre[i - 1]) && !std::isfinite(centre[i + 1]) &&
          !std::isfinite(centre[i - w]) && !std::isfinite(centre[i + w])) {
        continue;
      }
      int hits = 0;
      double sum = 0;
      for (int a = -1; a <= 1; ++a) {
        for (int b = -1; b <= 1; ++b) {
          const double h = hit(ray(c + a / 3.0, r + b / 3.0));
          if (std::isfinite(h)) ++hits, sum += h;
        }
      }
      if (hits == 0) continue;
      double range = std::isfinite(centre[i]) ? centre[i] : sum / hits;
      if (hits < 9) {
        range = sum / hits + 0.025 * (9 - hits) / 9.0;
        ++*mixed;
      }
      const Vector3 p = range * ray(c, r);
      frame.x[i] = static_cast<float>(p.x()), frame.y[i] = static_cast<float>(p.y()),
      frame.z[i] = static_cast<float>(p.z());
      frame.distance[i] = static_cast<float>(range);
      frame.flags[i] = tof::kPixelValid;
    }
  }
  return frame;
}

// The mixed pixels' ray residual (ArmFitConfig::ray_step_mm): with the fit's model the arm's
// own shape and no noise, the silhouette's mixed pixels (behind a nearer neighbour on the image)
// bias the point-to-surface fit; fitted by their rays instead, the same clouds give the
// offsets and the tool centre point back closely.
TEST(ArmFitTest, RayResidualRemovesTheMixedPixelsBias) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  arm::ArmModel truth = nominal;
  const double doff[4] = {0, 3, -4, 3};
  for (int j = 0; j < 4; ++j) truth.servos[j].offset_deg += doff[j];
  const arm::ArmShape shape = arm::Al5dShape(nominal.geometry, 0.070, 0.016);
  const RigidTransform true_X_CB = common::MakeTransform(
      (Eigen::AngleAxisd(-2.0, Vector3::UnitX()) * Eigen::AngleAxisd(0.4, Vector3::UnitZ())).toRotationMatrix(),
      Vector3(0.02, 0.05, 0.85));
  const double f = 220;
  std::vector<PoseCloud> poses;
  int mixed = 0;
  auto add = [&](double b, double s, double e, double w) {
    PoseCloud pc;
    pc.pulses = {b, s, e, w, 1500};
    pc.p_C = CloudFromFrame(RenderWithMixedPixels(shape, truth, pc.pulses, true_X_CB, f, &mixed), 1, 0, &pc.step_behind);
    ASSERT_EQ(pc.step_behind.size(), pc.p_C.size());
    poses.push_back(pc);
  };
  for (double b : {1300.0, 1700.0}) add(b, 1500, 1500, 1500);
  for (double s : {1300.0, 1650.0}) add(1500, s, 1500, 1700);
  for (double e : {1300.0, 1700.0}) add(1500, 1500, e, 1500);
  for (double w : {1100.0, 1300.0, 1800.0, 2000.0}) add(1500, 1500, 1500, w);
  ASSERT_GT(mixed, 500);
  const RigidTransform prior = common::MakeTransform(
      true_X_CB.linear() * Eigen::AngleAxisd(common::DegToRad(1), Vector3::UnitZ()).toRotationMatrix(),
      true_X_CB.translation() + Vector3(0.004, -0.003, 0.003));
  ArmFitConfig config;
  config.coarse_yaw_steps = 0;
  config.compute_covariance = false;
  config.focal_px = f;
  const arm::PulseWidths held{1450, 1380, 1620, 1350, 1500};
  auto errors = [&](const ArmFitResult& fit, double* tcp_mm) {
    EXPECT_TRUE(fit.converged) << fit.message;
    auto tcp = [&](const arm::ArmModel& a, const RigidTransform& X) {
      return X * arm::ForwardKinematics(a.geometry, arm::AnglesFromPulses(a, held)).tcp;
    };
    *tcp_mm = 1e3 * (tcp(fit.arm, fit.X_CB) - tcp(truth, true_X_CB)).norm();
    double worst = 0;
    for (int j = 1; j < 4; ++j) worst = std::max(worst, std::abs(fit.arm.servos[j].offset_deg - truth.servos[j].offset_deg));
    return worst;
  };
  double tcp_point = 0, tcp_ray = 0;
  const ArmFitResult by_point = FitArm(poses, nominal, shape, prior, config);
  const double offset_point = errors(by_point, &tcp_point);
  EXPECT_EQ(by_point.ray_points, 0);
  config.ray_step_mm = 2;
  const ArmFitResult by_ray = FitArm(poses, nominal, shape, prior, config);
  const double offset_ray = errors(by_ray, &tcp_ray);
  EXPECT_GT(by_ray.ray_points, 100);
  std::printf("worst offset error: points %.3f deg, rays %.3f deg; TCP %.3f / %.3f mm; %d mixed pixels, %d of %d by ray\n",
              offset_point, offset_ray, tcp_point, tcp_ray, mixed, by_ray.ray_points, by_ray.points_used);
  // Measured: points 0.144°, 0.906 mm; rays 0.001°, 0.002 mm.
  EXPECT_GT(offset_point, 0.1);
  EXPECT_GT(tcp_point, 0.5);
  EXPECT_LT(offset_ray, 0.02);
  EXPECT_LT(tcp_ray, 0.1);
  config.ray_weight = 0;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

TEST(ArmFitTest, BadInputIsRefused) {
  const arm::ArmModel nominal = arm::Al5dPreset();
  const arm::ArmShape shape = arm::Al5dShape(nominal.geometry, 0.070, 0.03);
  EXPECT_THROW(FitArm({}, nominal, shape, RigidTransform::Identity()), std::invalid_argument);
  ArmFitConfig bad;
  bad.gates_mm = {};
  PoseCloud pc;
  EXPECT_THROW(FitArm({pc}, nominal, shape, RigidTransform::Identity(), bad), std::invalid_argument);
  // No arm in the clouds: an answer with a reason, not an exception.
  pc.p_C = {Vector3(0, 0, 1), Vector3(0.1, 0, 1)};
  const ArmFitResult none = FitArm({pc}, nominal, shape, RigidTransform::Identity());
  EXPECT_FALSE(none.converged);
  EXPECT_NE(none.message.find("too few points"), std::string::npos);
}

}  // namespace
}  // namespace tofarm::markerless
