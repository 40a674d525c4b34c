#include "tofarm/targets/centroid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "tofarm/targets/segmentation.h"
#include "tofarm/targets/test/synthetic_disc.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {
namespace {

using common::Vector2;
using common::Vector3;

const tof::CameraModel& Camera() {
  static const tof::CameraModel camera(tof::Sr4000Config());
  return camera;
}

TargetObservation EstimateFirst(const tof::Frame& f, const CentroidConfig& cfg) {
  Segmenter seg;
  const Segmentation s = seg.Segment(f);
  EXPECT_FALSE(s.components.empty());
  CentroidEstimator est(Camera(), cfg);
  return est.Estimate(f, s, s.components.at(0));
}

TargetObservation EstimateFirst(const tof::Frame& f, CentroidMethod method) {
  CentroidConfig cfg;
  cfg.method = method;
  return EstimateFirst(f, cfg);
}

// A disc painted on a wall facing the camera, centred on the optical axis: every estimator
// must return its centre exactly (up to the frame's float storage).
TEST(CentroidTest, NoiseFreeSymmetricDiscGivesItsExactCentre) {
  testing::SyntheticScene scene;
  testing::SyntheticDisc d;
  d.center_C = Vector3(0, 0, 0.9);
  scene.discs = {d};
  scene.background_point_C = Vector3(0, 0, 0.9);  // the disc wins the tie
  // One sample per pixel, so each pixel's range is exactly its centre ray's (a supersampled
  // pixel integrates the range over its footprint, 1.4 µm longer here).
  scene.supersample = 1;
  const tof::Frame f = testing::RenderSyntheticFrame(Camera(), scene);
  Segmenter seg;
  const Segmentation s = seg.Segment(f);
  ASSERT_EQ(s.components.size(), 1u);
  const Component& c = s.components[0];
  const Vector2 pixel = PixelCentroidEq5(c, 0);
  EXPECT_NEAR(pixel.x(), Camera().intrinsics().cx, 1e-9);
  EXPECT_NEAR(pixel.y(), Camera().intrinsics().cy, 1e-9);
  const auto eq6 = CentroidEq6(f, s, c);
  ASSERT_TRUE(eq6.has_value());
  EXPECT_NEAR(eq6->x(), 0, 1e-9);
  EXPECT_NEAR(eq6->y(), 0, 1e-9);
  EXPECT_NEAR(eq6->z(), 0.9, 2e-7);
  for (CentroidMethod m : {CentroidMethod::kEq6, CentroidMethod::kRayPlane,
                           CentroidMethod::kFilledEq6, CentroidMethod::kPlaneArea}) {
    const TargetObservation o = EstimateFirst(f, m);
    EXPECT_TRUE(o.has_position);
    EXPECT_LT((o.p_C - d.center_C).norm(), 5e-7) << CentroidMethodName(m);
    EXPECT_EQ(o.pixels, c.area);
    EXPECT_EQ(o.nan_pixels, 0);
  }
}

struct PoseCase {
  Vector3 center;
  Vector3 normal;
};

std::vector<PoseCase> RandomPoses(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<PoseCase> poses;
  for (int k = 0; k < n; ++k) {
    const double z = 0.7 + 0.4 * uni(rng);
    const Vector3 c((uni(rng) - 0.5) * 0.6 * z, (uni(rng) - 0.5) * 0.5 * z, z);
    poses.push_back({c, testing::TiltedNormal(common::DegToRad(50 * uni(rng)), 6.283 * uni(rng))});
  }
  return poses;
}

// One disc at `pose` in front of a background 150 mm behind it.
testing::SyntheticScene DiscScene(const PoseCase& pose, double radius = 0.014) {
  testing::SyntheticScene scene;
  testing::SyntheticDisc d;
  d.center_C = pose.center;
  d.normal_C = pose.normal;
  d.radius = radius;
  scene.discs = {d};
  scene.background_point_C = pose.center + Vector3(0, 0, 0.15);
  return scene;
}

tof::Frame RenderDisc(const PoseCase& pose, double radius = 0.014) {
  return testing::RenderSyntheticFrame(Camera(), DiscScene(pose, radius));
}

// Tilted, off-axis discs with flying edge pixels: the plane-area estimator stays within
// 0.2 mm of the truth while plain Eq. 6 is pulled back by the mixed edge pixels.
TEST(CentroidTest, PlaneAreaEstimatorIsAccurateOnTiltedDiscs) {
  for (const PoseCase& pose : RandomPoses(12, 5)) {
    const tof::Frame f = RenderDisc(pose);
    const TargetObservation robust = EstimateFirst(f, CentroidMethod::kPlaneArea);
    EXPECT_LT((robust.p_C - pose.center).norm(), 0.2e-3) << pose.center.transpose();
    EXPECT_TRUE(robust.plane.fitted);
    EXPECT_GT(std::abs(robust.plane.normal_C.dot(pose.normal)), 0.995);
    const TargetObservation eq6 = EstimateFirst(f, CentroidMethod::kEq6);
    EXPECT_GT((eq6.p_C - pose.center).norm(), (robust.p_C - pose.center).norm());
  }
}

// The plane-area weights' second moments: a whole disc's are r²/4 (within 3 %) in every
// direction, tilted up to 50° and 0.7–1.1 m away (with the footprint's own moment left in, a
// disc of 3 pixels' radius would come out about 4 % high); a disc whose lower
// 15 % of the diameter a dark plate in front hides (91 % of it visible) has the smaller one
// near the 0.79 r²/4 of a disc cut by a chord at 0.7 r, the other near the 1.06 r²/4.
TEST(CentroidTest, PlaneMomentsTellAWholeDiscFromACutOne) {
  const double r = 0.014, whole = 0.25 * r * r;
  for (const PoseCase& pose : RandomPoses(12, 5)) {
    const TargetObservation o = EstimateFirst(RenderDisc(pose), CentroidMethod::kPlaneArea);
    EXPECT_NEAR(o.moments.x() / whole, 1.0, 0.03) << pose.center.transpose();
    EXPECT_NEAR(o.moments.y() / whole, 1.0, 0.03) << pose.center.transpose();
  }
  for (double tilt : {0.0, 0.4}) {
    testing::SyntheticScene scene = DiscScene({Vector3(0.05, 0.02, 0.9), testing::TiltedNormal(tilt, 0.3)});
    testing::SyntheticDisc cover;  // dark, 20 mm nearer, its edge 0.7 r below the centre
    cover.radius = 0.030;
    cover.center_C = (scene.discs[0].center_C + Vector3(0, 0.7 * r + cover.radius, 0)) * (0.88 / 0.9);
    cover.amplitude_at_1m = 40;
    scene.discs.push_back(cover);
    const TargetObservation o =
        EstimateFirst(testing::RenderSyntheticFrame(Camera(), scene), CentroidMethod::kPlaneArea);
    EXPECT_NEAR(o.moments.x() / whole, 0.79, 0.03) << "tilt " << tilt;
    EXPECT_NEAR(o.moments.y() / whole, 1.06, 0.03) << "tilt " << tilt;
  }
  // Only the plane-area estimator weighs the face: NaN for the others.
  const TargetObservation eq6 = EstimateFirst(RenderDisc(RandomPoses(1, 5)[0]), CentroidMethod::kEq6);
  EXPECT_TRUE(std::isnan(eq6.moments.x()));
}

// A background twice as bright on one side of the disc as on the other (a step along a pixel
// column through the disc's centre: a link on one side, the wall on the other; the step is
// 15 % of a covered pixel's amplitude): each edge pixel's background is the one around it,
// so the centre moves less than 0.2 mm from where the uniform background puts it, and on
// the whole less than with one median background for the whole ring (the pixels next to a
// step through the disc's middle still see both sides; on the study's oblique views the
// local background took the in-plane bias from +0.09 mm to 0: issue #18).
TEST(CentroidTest, StepInTheBackgroundDoesNotMoveTheCentre) {
  constexpr double kLocalMm = 0.2;
  double sum_local = 0, sum_global = 0;
  for (const PoseCase& pose : RandomPoses(6, 11)) {
    testing::SyntheticScene scene = DiscScene(pose);
    scene.discs[0].amplitude_at_1m = 2000;
    scene.background_amplitude_at_1m = 100;
    const tof::Frame dark = testing::RenderSyntheticFrame(Camera(), scene);
    scene.background_amplitude_at_1m = 400;
    const tof::Frame bright = testing::RenderSyntheticFrame(Camera(), scene);
    // Pixels are rendered independently, so taking whole pixels from either frame gives a
    // background whose brightness steps at a pixel boundary.
    const auto centre = Camera().Project(pose.center);
    ASSERT_TRUE(centre.has_value());
    const int split = static_cast<int>(std::lround(centre->x()));
    tof::Frame f = dark;
    for (int v = 0; v < f.height; ++v) {
      for (int u = split; u < f.width; ++u) {
        const int i = v * f.width + u;
        f.amplitude[i] = bright.amplitude[i];
        f.offset[i] = bright.offset[i];
        f.flags[i] = bright.flags[i];
        f.distance[i] = bright.distance[i];
        f.x[i] = bright.x[i];
        f.y[i] = bright.y[i];
        f.z[i] = bright.z[i];
      }
    }
    auto estimate = [&](const tof::Frame& frame, bool local) {
      Segmenter seg;
      const Segmentation s = seg.Segment(frame);
      CentroidConfig cfg;
      cfg.local_background = local;
      CentroidEstimator est(Camera(), cfg);
      return est.Estimate(frame, s, s.components.at(0)).p_C;
    };
    // The local background moves only the coverage: the range fit's core pixels, and so the
    // plane, are the same either way (a dark patch beside an edge pixel once let mixed pixels in).
    {
      Segmenter seg;
      const Segmentation s = seg.Segment(f);
      CentroidConfig on, off;
      on.local_background = true;
      off.local_background = false;
      CentroidEstimator est_on(Camera(), on), est_off(Camera(), off);
      const DiscPlane a = est_on.FitPlane(f, s, s.components.at(0));
      const DiscPlane b = est_off.FitPlane(f, s, s.components.at(0));
      EXPECT_EQ(a.points_used, b.points_used);
      EXPECT_EQ(a.point_C, b.point_C);
      EXPECT_EQ(a.normal_C, b.normal_C);
    }
    const Vector3 uniform = estimate(dark, true);
    const double local = (estimate(f, true) - uniform).norm();
    const double global = (estimate(f, false) - uniform).norm();
    std::printf("step moves the centre %.3f mm (one background: %.3f mm)\n", local * 1e3, global * 1e3);
    EXPECT_LT(local, kLocalMm * 1e-3) << pose.center.transpose();
    sum_local += local;
    sum_global += global;
  }
  // Measured: 0.10–0.16 mm against 0.12–0.22 mm with one background (sum 0.76 vs 1.04 mm).
  EXPECT_LT(sum_local, 0.8 * sum_global);
}

// Saturating 1–3 interior pixels (NaN x, y, z) leaves the robust estimate within 0.05 mm of
// where it was (the plane fit loses a few points), while plain Eq. 6 moves.
TEST(CentroidTest, NanPixelsDoNotMoveTheRobustEstimate) {
  std::mt19937_64 rng(9);
  for (const PoseCase& pose : RandomPoses(8, 21)) {
    const tof::Frame clean = RenderDisc(pose);
    const TargetObservation base = EstimateFirst(clean, CentroidMethod::kPlaneArea);
    const TargetObservation base_eq6 = EstimateFirst(clean, CentroidMethod::kEq6);
    Segmenter seg;
    const Segmentation s = seg.Segment(clean);
    const Component& c = s.components[0];
    // Interior pixels: the brightest ones, where saturation happens.
    std::vector<int> bright;
    for (int k = 0; k < c.area; ++k) {
      const int i = s.pixels[c.first_pixel + k];
      if (clean.amplitude[i] > 0.95 * c.peak_amplitude) bright.push_back(i);
    }
    ASSERT_GE(bright.size(), 3u);
    std::shuffle(bright.begin(), bright.end(), rng);
    double eq6_shift_max = 0;
    for (int nan = 1; nan <= 3; ++nan) {
      tof::Frame f = clean;
      for (int q = 0; q < nan; ++q) testing::Saturate(f, bright[q] % f.width, bright[q] / f.width, 50.0f);
      const TargetObservation o = EstimateFirst(f, CentroidMethod::kPlaneArea);
      EXPECT_EQ(o.nan_pixels, nan);
      EXPECT_LT((o.p_C - base.p_C).norm(), 0.05e-3) << nan << " NaN at " << pose.center.transpose();
      const TargetObservation e = EstimateFirst(f, CentroidMethod::kEq6);
      eq6_shift_max = std::max(eq6_shift_max, (e.p_C - base_eq6.p_C).norm());
    }
    EXPECT_GT(eq6_shift_max, 0.05e-3);  // plain Eq. 6 does move
  }
}

// The reported 1σ matches the scatter of repeated noisy measurements.
TEST(CentroidTest, ReportedSigmaMatchesTheScatter) {
  const PoseCase pose{Vector3(0.08, -0.05, 0.9), testing::TiltedNormal(0.3, 1.0)};
  testing::SyntheticScene scene;
  testing::SyntheticDisc d;
  d.center_C = pose.center;
  d.normal_C = pose.normal;
  scene.discs = {d};
  scene.background_point_C = pose.center + Vector3(0, 0, 0.15);
  scene.range_sigma = 0.004;
  const tof::Frame clean = testing::RenderSyntheticFrame(Camera(), scene);
  std::mt19937_64 rng(17);
  for (int average : {1, 50}) {
    std::vector<Vector3> p;
    Vector3 sigma = Vector3::Zero();
    const int trials = 40;
    for (int t = 0; t < trials; ++t) {
      const tof::Frame f = testing::NoisyFrame(clean, Camera(), scene, rng, average);
      const TargetObservation o = EstimateFirst(f, CentroidMethod::kPlaneArea);
      p.push_back(o.p_C);
      sigma += o.sigma_C / trials;
    }
    Vector3 mean = Vector3::Zero();
    for (const auto& q : p) mean += q / trials;
    Vector3 var = Vector3::Zero();
    for (const auto& q : p) var += (q - mean).cwiseAbs2() / (trials - 1);
    for (int a = 0; a < 3; ++a) {
      const double ratio = std::sqrt(var(a)) / sigma(a);
      EXPECT_GT(ratio, 0.6) << "axis " << a << " average " << average;
      EXPECT_LT(ratio, 1.6) << "axis " << a << " average " << average;
    }
  }
}

// Discs cut by the image's edges and corners: the rings around them reach outside the image,
// which must be neither read nor written (ASan checks it in the sanitizer build).
TEST(CentroidTest, DiscsAtTheImageBorderAreEstimated) {
  const double z = 0.9;
  const auto& in = Camera().intrinsics();
  // Pixel (u, v) → a point at depth z on its ray.
  auto at_pixel = [&](double u, double v) {
    return Vector3((u - in.cx) / in.fx * z, (v - in.cy) / in.fy * z, z);
  };
  const Vector2 corners[] = {{1, 1}, {174, 1}, {1, 142}, {174, 142}, {87, 0.5}, {0.5, 71}};
  for (const Vector2& c : corners) {
    testing::SyntheticScene scene;
    testing::SyntheticDisc d;
    d.center_C = at_pixel(c.x(), c.y());
    scene.discs = {d};
    const tof::Frame f = testing::RenderSyntheticFrame(Camera(), scene);
    Segmenter seg;
    const Segmentation s = seg.Segment(f);
    ASSERT_FALSE(s.components.empty()) << c.transpose();
    for (CentroidMethod m : {CentroidMethod::kEq6, CentroidMethod::kRayPlane,
                             CentroidMethod::kFilledEq6, CentroidMethod::kPlaneArea}) {
      CentroidConfig cfg;
      cfg.method = m;
      CentroidEstimator est(Camera(), cfg);
      const TargetObservation o = est.Estimate(f, s, s.components[0]);
      // A cut disc's centroid is biased inwards, but it is found, near its true place.
      ASSERT_TRUE(o.has_position) << c.transpose() << " " << CentroidMethodName(m);
      EXPECT_TRUE(o.p_C.allFinite()) << c.transpose() << " " << CentroidMethodName(m);
      EXPECT_LT((o.p_C - d.center_C).norm(), 0.02) << c.transpose() << " " << CentroidMethodName(m);
    }
  }
}

TEST(CentroidTest, NamesRoundTripAndBadConfigThrows) {
  for (CentroidMethod m : {CentroidMethod::kEq6, CentroidMethod::kRayPlane,
                           CentroidMethod::kFilledEq6, CentroidMethod::kPlaneArea}) {
    EXPECT_EQ(CentroidMethodFromName(CentroidMethodName(m)), m);
  }
  EXPECT_THROW(CentroidMethodFromName("mean"), std::invalid_argument);
  CentroidConfig cfg;
  cfg.core_fraction = 0;
  EXPECT_THROW(CentroidEstimator(Camera(), cfg), std::invalid_argument);
}

// A disc mounted on a dark plate that covers its surroundings on one side only, a bright wall
// 0.4 m behind it on the other (the wrist and tool discs on the hand, calibration_bench --trace):
// one background level for the whole ring (its median) is too bright for the rim pixels beside
// the plate and too dark for the ring pixels that see the wall, so the centre moves towards the
// wall. The two-surface background solves each rim pixel for the disc's, the plate's and the
// wall's shares from its amplitude and phase.
TEST(CentroidTest, TwoSurfaceBackgroundRemovesTheShiftTowardsABrightFarWall) {
  double worst_off = 0, worst_on = 0;
  for (const Vector2& offset : {Vector2(0, 0), Vector2(0.0013, 0.0007), Vector2(-0.0021, 0.0016)}) {
    testing::SyntheticScene scene;
    scene.background_point_C = Vector3(0, 0, 1.3);
    scene.background_amplitude_at_1m = 400;  // the wall: 237 at 1.3 m, a tenth of the disc
    testing::SyntheticDisc disc;
    disc.center_C = Vector3(offset.x(), offset.y(), 0.9);
    disc.radius = 0.014;
    disc.amplitude_at_1m = 2000;
    testing::SyntheticDisc plate;  // dark, 1 cm behind, reaching 16 mm past the disc on the left
    plate.center_C = Vector3(offset.x() - 0.028, offset.y(), 0.91);
    plate.radius = 0.030;
    plate.amplitude_at_1m = 30;
    // The estimate with the plate, across the ray from the same disc's on the wall alone (which
    // holds the sampling's own error, up to 0.03 mm here; one surface: both modes agree).
    auto estimate = [&](const std::vector<testing::SyntheticDisc>& discs, bool two_surface) {
      testing::SyntheticScene sc = scene;
      sc.discs = discs;
      CentroidConfig cfg;
      cfg.two_surface_background = two_surface;
      return EstimateFirst(testing::RenderSyntheticFrame(Camera(), sc), cfg).p_C;
    };
    const Vector3 alone = estimate({disc}, false);
    EXPECT_EQ(alone, estimate({disc}, true));
    const Vector3 ray = disc.center_C.normalized();
    auto across = [&](const Vector3& p) {
      const Vector3 e = p - alone;
      return (e - e.dot(ray) * ray).norm();
    };
    const double off = across(estimate({disc, plate}, false)), on = across(estimate({disc, plate}, true));
    std::printf("disc at %+.4f %+.4f: the plate moves it %.3f mm across the ray with one background, "
                "%.3f mm with two surfaces\n", offset.x(), offset.y(), off * 1e3, on * 1e3);
    worst_off = std::max(worst_off, off);
    worst_on = std::max(worst_on, on);
  }
  EXPECT_LT(worst_on, 0.025e-3);
  EXPECT_GT(worst_off, 0.08e-3);  // the bias the option removes
}

}  // namespace
}  // namespace tofarm::targets
