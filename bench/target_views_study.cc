// Targets off the default view (issue #18): random cameras 0–45° off the arm plane's normal,
// 0.8–1.3 m from the arm, looking down 0–30°, random arm poses, 50-frame averages, against
// the simulator's truth. Per scene, per pose:
// - each named target's error and its error per axis in units of the σ it reports;
// - which discs the arm's own links partly hide (truth: rays from the camera to 64 points of
//   the disc's face, a point hidden when something is hit 1 mm or more before it) and
//   whether the finder flagged them;
// - per pose hiding part of a disc, each such disc's visible fraction, area ratio and second-
//   moment ratio (TargetFinder's two "partly hidden" tests) and whether it was flagged, left
//   unnamed or reported as whole; and the whole discs flagged partly hidden (false alarms);
// - with --integration-ms, every scene also starts from each of those integration times and
//   lets the exposure control choose (targets::ChooseIntegrationTime).
//
// Prints the figures and their bars: median error <= 0.1 mm, 95th percentile <= 0.3 mm,
// >= 95 % of the reported targets within 3σ on every axis, >= 99 % of the poses with a partly
// hidden disc detected, targets found and named from every start time.
//
// --breakdown prints what drives the error: the reported targets binned by the disc's tilt
// from its view ray, its range, its core (plane-fit) pixels, the integration time and the
// target, each bin's median / 95th pct error and its parts along and across the view ray, and
// the targets above the 95th percentile one by one. --repeats R captures every pose R times
// more (other noise) and splits each target's error into its bias (the mean over the R + 1
// captures) and its noise (the scatter about it), along and across the ray; only the first
// capture enters the figures above.
//
// --fold N folds the elbow on every Nth pose (default 3; 1: every pose, to gather poses that
// hide part of a disc). --min-moment-ratio M sets TargetFinderConfig::min_moment_ratio (its
// default otherwise; 0 turns the shape test off). --area-sigmas K sets
// TargetFinderConfig::area_sigmas (0: the area test's fixed min_area_ratio alone). --discs prints
// one line per named disc (visible fraction, pixels, tilt, area ratio and its 1σ, the area the
// simulator's sub-rays render and the visible face's (RenderedAreaRatio), whether the plane was
// fitted, moment ratios, error, doubt), for choosing limits.
//
// --predicted-visibility off|truth|estimate|calibration (default calibration) gives the finder each disc's
// visible fraction as the arm's model predicts it (targets::PredictDiscVisibility: rays from the
// camera's centre to 80 points of each face against arm::MakeArmShape of the scene's shape):
// "estimate" from the pose a user would have, the true X_CB and the angles the true servo maps
// give the pulses commanded (no droop), each moved by a calibration's typical error, 1σ
// --pose-error MM,DEG,JOINT_DEG per axis (B's shift and turn about its origin, in B) and per joint
// (default 0.3,0.1,0.2); "truth" from the true
// X_CB and joint angles (droop included); "calibration" from a calibration of each view
// (studies::CalibrateInSimulation from the AL5D preset, its own scene seed): its X_CB, servo
// maps and geometry at the pulses commanded; "off": the image-only tests as before.
// --min-predicted-visible V sets TargetFinderConfig::min_predicted_visible; --visibility-margin-mm M
// grows each disc by M for the estimate's prediction (DiscVisibilityConfig::edge_margin, default 1).
//
// Usage: target_views_study [--scenes N] [--poses N] [--average N] [--seed S]
//                           [--integration-ms 0.3,1,2,4,8] [--background-albedo A]
//                           [--local-background] [--one-background] [--exposure] [--breakdown] [--repeats R]
//                           [--supersampling N] [--edge-supersampling M] [--headroom H] [--fold N]
//                           [--min-moment-ratio M] [--area-sigmas K] [--discs] [--verbose]
//                           [--predicted-visibility off|truth|estimate|calibration] [--pose-error MM,DEG,JOINT_DEG]
//                           [--min-predicted-visible V] [--visibility-margin-mm M]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/simulated_calibration.h"
#include "tofarm/targets/disc_visibility.h"
#include "tofarm/targets/exposure.h"
#include "tofarm/targets/precise_capture.h"
#include "tofarm/targets/target_finder.h"

namespace {

using tofarm::common::Vector3;
namespace arm = tofarm::arm;
namespace sim = tofarm::sim;
namespace targets = tofarm::targets;
namespace tof = tofarm::tof;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double x = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(x);
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (x - static_cast<double>(i)) * (v[i + 1] - v[i]);
}

struct View {
  double off_plane_deg, distance, down_deg;
};

// The scene seen from `view`: the camera looks at the middle of the arm's reach from the
// discs' side (B's +y at zero base yaw), turned `off_plane_deg` about W's z.
// A background albedo >= 0 (--background-albedo) gives the table, the wall and the arm's links
// that one reflectivity: a uniform background around the discs.
double g_background_albedo = -1;
// --local-background: CentroidConfig::local_background on (off by default, docs/targets.md).
bool g_local_background = false;
// --one-background: CentroidConfig::two_surface_background off (on by default, docs/targets.md).
bool g_two_surface = targets::CentroidConfig{}.two_surface_background;
// --exposure: each pose's capture at the integration time targets::ChooseIntegrationTime
// picks, as the calibration and goto capture (off: the scene's 0.5 ms).
bool g_exposure = false;
// --target-sigma-mm S [--max-frames N] [--probe-frames N]: each pose captured by
// targets::CapturePrecise (frames averaged until every named target's 1σ along its view ray
// is at most S, within [probe, N]) instead of --average frames.
double g_target_sigma_mm = 0;
int g_max_frames = 400, g_probe_frames = 20;
// --supersampling N: the simulator's sub-rays per pixel along each axis (the scene's 4 when 0).
// Its coverage of a disc's edge is sampled on that regular grid, so a disc's rendered
// centroid differs from its true one by an aliasing error that shrinks with N.
int g_supersampling = 0;
// --edge-supersampling M: the simulator's edge refinement (SensorConfig::edge_supersampling):
// the pixels on an edge (a disc's rim among them) cast again with M × M sub-rays (-1: the scene's).
int g_edge_supersampling = -1;
// --headroom H: ExposureConfig::headroom of the exposure control (its default when <= 0).
double g_headroom = 0;
// --min-moment-ratio M: TargetFinderConfig::min_moment_ratio (its default when < 0).
double g_min_moment_ratio = -1;
// --area-sigmas K: TargetFinderConfig::area_sigmas (its default when < 0; 0: min_area_ratio alone).
double g_area_sigmas = -1;
// --predicted-visibility: 0 off, 1 truth, 2 estimate, 3 calibration; --pose-error;
// --min-predicted-visible.
int g_visibility = 3;
double g_pose_error_mm = 0.3, g_pose_error_deg = 0.1, g_joint_error_deg = 0.2;
double g_min_predicted_visible = -1;
// --visibility-margin-mm: DiscVisibilityConfig::edge_margin of the estimate's prediction.
double g_visibility_margin_mm = 1;
targets::ExposureConfig Exposure() {
  targets::ExposureConfig c;
  if (g_headroom > 0) c.headroom = g_headroom;
  return c;
}

sim::Scene MakeScene(const View& view, std::uint64_t seed) {
  sim::Scene scene = sim::DefaultScene();
  scene.seed = seed;
  if (g_supersampling > 0) scene.camera.sensor.supersampling = g_supersampling;
  if (g_edge_supersampling >= 0) scene.camera.sensor.edge_supersampling = g_edge_supersampling;
  if (g_background_albedo >= 0) {
    scene.table.reflectivity = scene.wall.reflectivity = scene.arm.reflectivity = g_background_albedo;
  }
  const Vector3 look_at(0.150, 0.0, 0.200);
  const double a = tofarm::common::DegToRad(view.off_plane_deg);
  const double e = tofarm::common::DegToRad(view.down_deg);
  const Vector3 dir(std::sin(a) * std::cos(e), std::cos(a) * std::cos(e), std::sin(e));
  scene.camera.position_W = look_at + view.distance * dir;
  scene.camera.look_at_W = look_at;
  return scene;
}

// Fraction of each target disc's face that the camera sees (1: whole; NaN: facing away).
std::vector<double> VisibleFractions(sim::Simulation& s) {
  const tofarm::common::RigidTransform X_WC = s.camera().X_WC();
  const Vector3 o = X_WC.translation();
  const double r = 0.5 * s.scene().arm.model.geometry.target_diameter;
  std::vector<double> out;
  for (const sim::TargetTruth& t : s.world().Targets()) {
    const Vector3 n = t.normal_W;
    if (n.dot(o - t.p_W) <= 0) {
      out.push_back(NAN);
      continue;
    }
    const Vector3 e1 = tofarm::common::AnyOrthogonal(n), e2 = n.cross(e1);
    int seen = 0, all = 0;
    for (int ring = 1; ring <= 4; ++ring) {
      const int count = 4 * ring * 2;
      for (int k = 0; k < count; ++k) {
        const double phi = 2 * tofarm::common::kPi * (k + 0.5 * ring) / count;
        const double rho = 0.97 * r * ring / 4.0;
        const Vector3 p = t.p_W + rho * (std::cos(phi) * e1 + std::sin(phi) * e2) + 1e-4 * n;
        const Vector3 d = (p - o).normalized();
        const auto hit = s.world().Cast(o, d);
        ++all;
        seen += !hit || hit->distance >= (p - o).norm() - 1e-3;
      }
    }
    out.push_back(static_cast<double>(seen) / all);
  }
  return out;
}

// The area of target `k`'s face that the simulator's n × n sub-rays per pixel see (each sub-ray
// that reaches the face, not hidden, stands for its share of its pixel's footprint on the face's
// plane, t² rz³ / (|n·d| fx fy n²)), over a whole disc's π r². With the scene's own n it is the
// area the rendered image holds, with n large the visible face itself.
double RenderedAreaRatio(sim::Simulation& s, std::size_t k, int n) {
  const tofarm::common::RigidTransform X_WC = s.camera().X_WC();
  const tof::CameraModel& camera = s.camera().model();
  const sim::TargetTruth t = s.world().Targets()[k];
  const Vector3 o = X_WC.translation();
  const double r = 0.5 * s.scene().arm.model.geometry.target_diameter;
  const Vector3 c_C = X_WC.inverse() * t.p_W;
  const auto centre = camera.Project(c_C);
  if (!centre || t.normal_W.dot(o - t.p_W) <= 0) return NAN;
  const double reach = r / c_C.z() * camera.intrinsics().fx + 3;
  const double fxfy = camera.intrinsics().fx * camera.intrinsics().fy;
  double area = 0;
  for (int v = static_cast<int>(centre->y() - reach); v <= static_cast<int>(centre->y() + reach); ++v) {
    for (int u = static_cast<int>(centre->x() - reach); u <= static_cast<int>(centre->x() + reach); ++u) {
      if (u < 0 || v < 0 || u >= camera.width() || v >= camera.height()) continue;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const Vector3 d_C = camera.Unproject(tofarm::common::Vector2(u - 0.5 + (i + 0.5) / n, v - 0.5 + (j + 0.5) / n));
          const Vector3 d = X_WC.linear() * d_C;
          const double nd = t.normal_W.dot(d);
          if (std::abs(nd) < 1e-9) continue;
          const double dist = t.normal_W.dot(t.p_W - o) / nd;
          if (!(dist > 0) || (o + dist * d - t.p_W).norm() > r) continue;
          const auto hit = s.world().Cast(o, d);
          if (hit && hit->distance < dist - 1e-3) continue;
          const double rz = d_C.z();
          area += dist * dist * rz * rz * rz / (std::abs(nd) * fxfy * n * n);
        }
      }
    }
  }
  return area / (tofarm::common::kPi * r * r);
}

targets::TargetFinderConfig FinderConfig(const sim::Scene& scene) {
  targets::TargetFinderConfig cfg;
  const auto& g = scene.arm.model.geometry;
  cfg.identification.separations.shoulder_elbow = g.shoulder_elbow;
  cfg.identification.separations.elbow_wrist = g.elbow_wrist;
  cfg.identification.separations.wrist_tool = g.tool_target;
  cfg.disc_diameter = g.target_diameter;
  cfg.centroid.common_mode_range_sigma = tofarm::common::MmToM(scene.camera.sensor.range_jitter_mm);
  cfg.centroid.model_sigma_px = targets::CentroidConfig::kModelSigmaPx;
  cfg.centroid.local_background = g_local_background;
  cfg.centroid.two_surface_background = g_two_surface;
  if (g_min_moment_ratio >= 0) cfg.min_moment_ratio = g_min_moment_ratio;
  if (g_area_sigmas >= 0) cfg.area_sigmas = g_area_sigmas;
  if (g_min_predicted_visible >= 0) cfg.min_predicted_visible = g_min_predicted_visible;
  return cfg;
}

std::vector<double> ParseList(const char* s) {
  std::vector<double> v;
  for (const char* p = s; *p;) {
    char* end = nullptr;
    v.push_back(std::strtod(p, &end));
    if (end == p) break;
    p = *end == ',' ? end + 1 : end;
  }
  return v;
}

// One reported (trusted) target, for --breakdown.
struct Record {
  int scene, pose;
  int name;
  double tilt_deg;     // between the disc's normal and the view ray
  double range;        // camera to the disc's centre, m
  int pixels, core;    // the component's pixels; those in the plane fit
  double time_ms;      // integration time of the capture
  double along_mm;     // signed error along the view ray (+: too far)
  double across_mm;    // error across it
  double error_mm;
  double sigma_along_mm;  // reported 1σ along the ray
};

// Median and 95th pct of the error and the median |along|, across and reported σ along, of
// the records `in` selects.
template <typename Pred>
void PrintBin(const char* label, const std::vector<Record>& records, Pred in) {
  std::vector<double> e, along, across, sigma;
  for (const Record& r : records) {
    if (!in(r)) continue;
    e.push_back(r.error_mm);
    along.push_back(std::abs(r.along_mm));
    across.push_back(r.across_mm);
    sigma.push_back(r.sigma_along_mm);
  }
  if (e.empty()) return;
  std::printf("    %-22s %4zu  %.3f / %.3f   %.3f / %.3f   %.3f / %.3f   %.3f\n", label, e.size(),
              Percentile(e, 0.5), Percentile(e, 0.95), Percentile(along, 0.5), Percentile(along, 0.95),
              Percentile(across, 0.5), Percentile(across, 0.95), Percentile(sigma, 0.5));
}

void PrintBreakdown(const std::vector<Record>& records) {
  std::printf("breakdown of the %zu reported targets (mm): count, error median / 95th, |along the ray| "
              "median / 95th, across median / 95th, reported 1 sigma along (median)\n",
              records.size());
  struct Edge {
    const char* label;
    double lo, hi;
  };
  std::printf("  by tilt of the disc from its view ray:\n");
  for (Edge b : {Edge{"tilt 0-20 deg", 0, 20}, Edge{"tilt 20-40 deg", 20, 40}, Edge{"tilt 40-55 deg", 40, 55},
                 Edge{"tilt 55-90 deg", 55, 90}}) {
    PrintBin(b.label, records, [&](const Record& r) { return r.tilt_deg >= b.lo && r.tilt_deg < b.hi; });
  }
  std::printf("  by range:\n");
  for (Edge b : {Edge{"range < 0.9 m", 0, 0.9}, Edge{"range 0.9-1.1 m", 0.9, 1.1}, Edge{"range 1.1-1.3 m", 1.1, 1.3},
                 Edge{"range >= 1.3 m", 1.3, 99}}) {
    PrintBin(b.label, records, [&](const Record& r) { return r.range >= b.lo && r.range < b.hi; });
  }
  std::printf("  by core (plane-fit) pixels:\n");
  for (Edge b : {Edge{"core < 10", 0, 10}, Edge{"core 10-19", 10, 20}, Edge{"core 20-29", 20, 30},
                 Edge{"core >= 30", 30, 1e9}}) {
    PrintBin(b.label, records, [&](const Record& r) { return r.core >= b.lo && r.core < b.hi; });
  }
  std::printf("  by integration time:\n");
  for (Edge b : {Edge{"< 0.45 ms", 0, 0.45}, Edge{"0.45-0.75 ms", 0.45, 0.75}, Edge{"0.75-1.5 ms", 0.75, 1.5},
                 Edge{">= 1.5 ms", 1.5, 1e9}}) {
    PrintBin(b.label, records, [&](const Record& r) { return r.time_ms >= b.lo && r.time_ms < b.hi; });
  }
  std::printf("  by target:\n");
  for (int n = 0; n < 4; ++n) {
    const std::string label(arm::TargetName(static_cast<targets::Target>(n)));
    PrintBin(label.c_str(), records, [&](const Record& r) { return r.name == n; });
  }
  std::vector<double> e;
  for (const Record& r : records) e.push_back(r.error_mm);
  const double p95 = Percentile(e, 0.95);
  double along2 = 0, all2 = 0, along2_top = 0, all2_top = 0, signed_along = 0;
  int top = 0;
  for (const Record& r : records) {
    along2 += r.along_mm * r.along_mm;
    all2 += r.error_mm * r.error_mm;
    signed_along += r.along_mm;
    if (r.error_mm < p95) continue;
    ++top;
    along2_top += r.along_mm * r.along_mm;
    all2_top += r.error_mm * r.error_mm;
  }
  std::printf("  share of the squared error along the view ray: all %.0f %%, the %d at or above the 95th pct %.0f %%; "
              "mean signed error along the ray %+.3f mm\n",
              100 * along2 / all2, top, 100 * along2_top / all2_top, signed_along / static_cast<double>(records.size()));
  std::printf("  at or above the 95th pct (%.3f mm):\n", p95);
  for (const Record& r : records) {
    if (r.error_mm < p95) continue;
    std::printf("    scene %d pose %d %-8s: %.3f mm (along %+.3f, across %.3f; sigma along %.3f), tilt %.0f deg, "
                "%.2f m, %d px (%d core), %.1f ms\n",
                r.scene, r.pose, std::string(arm::TargetName(static_cast<targets::Target>(r.name))).c_str(),
                r.error_mm, r.along_mm, r.across_mm, r.sigma_along_mm, r.tilt_deg, r.range, r.pixels, r.core,
                r.time_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int scene_count = 8, pose_count = 10, average = 50;
  std::uint64_t seed = 18;
  bool verbose = false, breakdown = false, discs = false;
  int repeats = 0, fold_every = 3;
  std::vector<double> start_times_ms;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--scenes") && a + 1 < argc) scene_count = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--poses") && a + 1 < argc) pose_count = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--average") && a + 1 < argc) average = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--seed") && a + 1 < argc) seed = std::strtoull(argv[++a], nullptr, 10);
    else if (!std::strcmp(argv[a], "--integration-ms") && a + 1 < argc) start_times_ms = ParseList(argv[++a]);
    else if (!std::strcmp(argv[a], "--verbose")) verbose = true;
    else if (!std::strcmp(argv[a], "--local-background")) g_local_background = true;
    else if (!std::strcmp(argv[a], "--one-background")) g_two_surface = false;
    else if (!std::strcmp(argv[a], "--exposure")) g_exposure = true;
    else if (!std::strcmp(argv[a], "--target-sigma-mm") && a + 1 < argc) g_target_sigma_mm = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--max-frames") && a + 1 < argc) g_max_frames = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--probe-frames") && a + 1 < argc) g_probe_frames = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--breakdown")) breakdown = true;
    else if (!std::strcmp(argv[a], "--supersampling") && a + 1 < argc) g_supersampling = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--edge-supersampling") && a + 1 < argc) g_edge_supersampling = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--headroom") && a + 1 < argc) g_headroom = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--repeats") && a + 1 < argc) repeats = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--fold") && a + 1 < argc) fold_every = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--min-moment-ratio") && a + 1 < argc) g_min_moment_ratio = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--area-sigmas") && a + 1 < argc) g_area_sigmas = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--discs")) discs = true;
    else if (!std::strcmp(argv[a], "--min-predicted-visible") && a + 1 < argc) g_min_predicted_visible = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--visibility-margin-mm") && a + 1 < argc) g_visibility_margin_mm = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--predicted-visibility") && a + 1 < argc) {
      const std::string m = argv[++a];
      g_visibility = m == "off" ? 0 : m == "truth" ? 1 : m == "estimate" ? 2 : m == "calibration" ? 3 : -1;
      if (g_visibility < 0) {
        std::fprintf(stderr,
                     "target_views_study: --predicted-visibility must be off, truth, estimate or calibration, not %s\n",
                     m.c_str());
        return 2;
      }
    } else if (!std::strcmp(argv[a], "--pose-error") && a + 1 < argc) {
      const std::vector<double> e = ParseList(argv[++a]);
      if (e.size() != 3 || !(e[0] >= 0 && e[1] >= 0 && e[2] >= 0)) {
        std::fprintf(stderr, "target_views_study: --pose-error takes three numbers >= 0: MM,DEG,JOINT_DEG\n");
        return 2;
      }
      g_pose_error_mm = e[0], g_pose_error_deg = e[1], g_joint_error_deg = e[2];
    }

    else if (!std::strcmp(argv[a], "--background-albedo") && a + 1 < argc) g_background_albedo = std::atof(argv[++a]);
    else {
      std::fprintf(stderr, "usage: target_views_study [--scenes N] [--poses N] [--average N] [--seed S] "
                           "[--integration-ms LIST] [--background-albedo A] [--local-background] [--one-background] [--exposure] "
                           "[--target-sigma-mm S] [--max-frames N] [--probe-frames N] "
                           "[--breakdown] [--repeats R] [--supersampling N] [--edge-supersampling M] [--headroom H] [--fold N] "
                           "[--min-moment-ratio M] [--area-sigmas K] [--discs] [--verbose] [--predicted-visibility off|truth|estimate|calibration] "
                           "[--pose-error MM,DEG,JOINT_DEG] [--min-predicted-visible V] [--visibility-margin-mm M]\n");
      return 2;
    }
  }
  if (fold_every < 1 || scene_count < 1 || pose_count < 1 || average < 1 || g_min_moment_ratio >= 1 ||
      g_min_predicted_visible > 1 || !(g_visibility_margin_mm >= 0 && g_visibility_margin_mm < 100)) {
    std::fprintf(stderr, "target_views_study: --scenes, --poses, --average and --fold must be >= 1, "
                         "--min-moment-ratio < 1, --min-predicted-visible <= 1, --visibility-margin-mm in [0, 100)\n");
    return 2;
  }
  {
    sim::SensorConfig sensor = sim::DefaultScene().camera.sensor;
    if (g_supersampling != 0) sensor.supersampling = g_supersampling;
    if (g_edge_supersampling >= 0) sensor.edge_supersampling = g_edge_supersampling;
    try {
      sensor.Validate();
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "target_views_study: --supersampling / --edge-supersampling: %s\n", e.what());
      return 2;
    }
  }
  std::mt19937_64 rng(seed);
  // The pose estimate's errors draw from their own stream: the views and poses stay those of
  // every other setting.
  std::mt19937_64 pose_rng(seed ^ 0x5eed5eedULL);
  std::normal_distribution<double> gauss(0, 1);
  // The model's prediction against the truth's ray test (both at the true pose), per disc
  // facing the camera: the largest difference and the discs where one says partly hidden
  // (< 97 %) and the other not.
  double model_worst = 0;
  int model_discs = 0, model_disagree = 0;
  // Predicted visible fraction (by the mode's pose) of the partly hidden and whole named discs.
  std::vector<double> predicted_hidden, predicted_whole;
  int calibrations_refused = 0;
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<double> errors_mm, errors_axis_mm[3], normal_mm, in_plane_mm, along_ray_mm, across_ray_mm;
  int reported = 0, within3[3] = {0, 0, 0}, within3_all = 0;
  int poses = 0, identified = 0, hidden_poses = 0, hidden_detected = 0, false_partial = 0, whole_discs = 0;
  int excluded_whole = 0, false_alarms = 0, hidden_discs = 0, hidden_flagged = 0, hidden_unnamed = 0;
  // The smaller second moment over a whole disc's, of the named whole discs.
  std::vector<double> whole_moment;
  std::vector<View> views;
  std::vector<Record> records;
  std::vector<double> frames_used, frames_captured;  // --target-sigma-mm: per pose
  int capped = 0;
  // (visible fraction, area ratio, its 1σ) of every named disc, whole or partly hidden.
  std::vector<std::array<double, 3>> whole_area, hidden_area;
  // --repeats: per (scene, pose, target) the errors along and across the ray of each capture.
  struct Repeated {
    std::vector<Vector3> errors;
    Vector3 ray;
  };
  std::vector<Repeated> repeated;
  for (int sc = 0; sc < scene_count; ++sc) {
    const View view{(uni(rng) < 0.5 ? -1 : 1) * 45 * uni(rng), 0.8 + 0.5 * uni(rng), 30 * uni(rng)};
    views.push_back(view);
    // --predicted-visibility calibration: this view's calibration, as a user would run it.
    std::optional<tofarm::calib::Calibration> calibration;
    if (g_visibility == 3) {
      sim::Simulation cal_sim(MakeScene(view, seed * 1000 + sc * 100 + 98));
      const tofarm::calib::CalibrationRun run = tofarm::studies::CalibrateInSimulation(cal_sim, arm::Al5dPreset());
      const tofarm::common::RigidTransform X_CB_true = cal_sim.Truth().X_CB();
      if (run.estimate.accepted) {
        calibration = run.estimate.calibration;
        const Vector3 camera_error = calibration->X_CB.inverse().translation() - X_CB_true.inverse().translation();
        std::printf("  scene %d calibration: accepted, base point error %.3f mm, camera centre in B off by %.2f mm, "
                    "validation rms %.3f mm\n",
                    sc, 1e3 * (calibration->X_CB.translation() - X_CB_true.translation()).norm(),
                    1e3 * camera_error.norm(), calibration->validation_rms_mm);
      } else {
        ++calibrations_refused;
        std::printf("  scene %d calibration refused (no prediction on its poses): %s\n", sc,
                    run.estimate.refusals.empty() ? "" : run.estimate.refusals.front().c_str());
      }
    }
    for (int pose = 0; pose < pose_count; ++pose) {
      sim::Scene scene = MakeScene(view, seed * 1000 + sc * 100 + pose);
      auto& p = scene.arm.initial_pulses_us;
      if (pose > 0) {
        p[0] = arm::kNeutralPulseUs + 150 * (2 * uni(rng) - 1);
        p[1] = arm::kNeutralPulseUs + 250 * (2 * uni(rng) - 1);
        // Every third pose folds the elbow far (towards -128°), where the links hide discs.
        p[2] = pose % fold_every == 0 ? arm::kNeutralPulseUs - 300 - 200 * uni(rng)
                             : arm::kNeutralPulseUs + 250 * (2 * uni(rng) - 1);
        p[3] = arm::kNeutralPulseUs + 300 * (2 * uni(rng) - 1);
      }
      sim::Simulation s(scene);
      targets::TargetFinder finder(s.camera().model(), FinderConfig(scene));
      if (g_exposure) targets::ChooseIntegrationTime(s.camera(), finder, Exposure());
      const double time_ms = s.camera().integration_time_ms().value_or(NAN);
      tof::Frame frame;
      if (g_target_sigma_mm > 0) {
        targets::PreciseCaptureConfig precise;
        precise.target_sigma_mm = g_target_sigma_mm;
        precise.probe_frames = g_probe_frames;
        precise.max_frames = g_max_frames;
        targets::PreciseCaptureResult r = targets::CapturePrecise(s.camera(), finder, precise);
        frame = std::move(r.frame);
        frames_used.push_back(r.frames);
        frames_captured.push_back(r.frames_captured);
        capped += r.problem.rfind("the least precise", 0) == 0;
      } else {
        frame = s.camera().CaptureAveraged(average);
      }
      const sim::SimTruth truth = s.Truth();
      const std::vector<double> visible = VisibleFractions(s);
      // The arm's model at the true pose (checks the model against the truth) and at the pose
      // the mode gives the finder.
      const arm::ArmGeometry& geometry = scene.arm.model.geometry;
      const arm::ArmShape shape =
          arm::MakeArmShape(scene.arm.shape, geometry, scene.arm.base_position_W.z(), truth.gripper_opening);
      targets::DiscVisibilityConfig vis_config;
      vis_config.table_below_base = scene.arm.base_position_W.z();
      vis_config.edge_margin = 0;  // the face itself, as the truth's test
      std::vector<std::string> hidden_by;
      const std::vector<double> model_at_truth =
          targets::PredictDiscVisibility(geometry, shape, truth.joints, truth.X_CB(), vis_config, &hidden_by);
      for (std::size_t k = 0; k < visible.size() && k < model_at_truth.size(); ++k) {
        if (!std::isfinite(visible[k]) || !std::isfinite(model_at_truth[k])) continue;
        ++model_discs;
        const double d = std::abs(model_at_truth[k] - visible[k]);
        model_worst = std::max(model_worst, d);
        if ((visible[k] < 0.97) != (model_at_truth[k] < 0.97)) {
          ++model_disagree;
          const arm::ArmPoints fk = arm::ForwardKinematics(geometry, truth.joints);
          std::printf("  model vs truth: scene %d pose %d %-8s truth %.3f model %.3f (behind %s; disc centre z_B %.1f mm, "
                      "gripper %.1f mm)\n",
                      sc, pose, std::string(arm::TargetName(static_cast<targets::Target>(k))).c_str(), visible[k],
                      model_at_truth[k], hidden_by[k].empty() ? "nothing" : hidden_by[k].c_str(),
                      1e3 * fk.target(static_cast<targets::Target>(k))->z(), 1e3 * truth.gripper_opening);
        }
      }
      std::optional<std::vector<double>> predicted_visible;
      if (g_visibility == 1) predicted_visible = model_at_truth;
      if (g_visibility == 2) {
        arm::JointAngles q = arm::AnglesFromPulses(scene.arm.model, p);
        const double js = tofarm::common::DegToRad(g_joint_error_deg);
        q.base += js * gauss(pose_rng), q.shoulder += js * gauss(pose_rng);
        q.elbow += js * gauss(pose_rng), q.wrist += js * gauss(pose_rng);
        const Vector3 turn(gauss(pose_rng), gauss(pose_rng), gauss(pose_rng));
        const Vector3 shift(gauss(pose_rng), gauss(pose_rng), gauss(pose_rng));
        // B's pose error, in B (a turn about B's origin and a shift): what moves the camera's
        // centre relative to the arm (a turn about C's origin would not change what it sees).
        tofarm::common::RigidTransform error_B = tofarm::common::RigidTransform::Identity();
        const Vector3 w = tofarm::common::DegToRad(g_pose_error_deg) * turn;
        if (w.norm() > 0) error_B.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
        error_B.translation() = tofarm::common::MmToM(g_pose_error_mm) * shift;
        const tofarm::common::RigidTransform X_CB = truth.X_CB() * error_B;
        targets::DiscVisibilityConfig grown = vis_config;
        grown.edge_margin = tofarm::common::MmToM(g_visibility_margin_mm);
        predicted_visible = targets::PredictDiscVisibility(geometry, shape, q, X_CB, grown);
      }
      if (g_visibility == 3 && calibration) {
        const arm::ArmModel& cal_arm = calibration->arm;
        targets::DiscVisibilityConfig grown = vis_config;
        grown.edge_margin = tofarm::common::MmToM(g_visibility_margin_mm);
        grown.table_below_base = arm::Al5dPreset().workspace.table_below_base;
        const arm::ArmShape cal_shape =
            arm::MakeArmShape(scene.arm.shape, cal_arm.geometry, *grown.table_below_base, truth.gripper_opening);
        predicted_visible = targets::PredictDiscVisibility(cal_arm, cal_shape, p, calibration->X_CB, grown);
      }
      const tofarm::common::RigidTransform X_CW = s.camera().X_WC().inverse();
      std::vector<Vector3> truth_normals;
      for (const sim::TargetTruth& tt : s.world().Targets()) truth_normals.push_back(tt.normal_W);
      const targets::FoundTargets& found = finder.Find(frame, std::nullopt, predicted_visible);
      ++poses;
      identified += found.identification.identified();
      bool hidden = false, detected = false;
      for (std::size_t k = 0; k < visible.size(); ++k) hidden |= visible[k] > 0.05 && visible[k] < 0.97;
      std::vector<bool> named(visible.size(), false);
      std::string hiding;  // this pose's partly hidden discs, for the per-pose line
      char line[320];
      for (const targets::FoundTarget& t : found.targets) {
        if (!t.name) continue;
        const double vis = visible[static_cast<std::size_t>(*t.name)];
        named[static_cast<std::size_t>(*t.name)] = true;
        const bool is_hidden = vis < 0.97;
        const auto p_true = truth.Target(*t.name);
        const Vector3 err = t.observation.p_C - *p_true;
        if (is_hidden && !t.trusted()) detected = true;
        if (vis > 0.05) (is_hidden ? hidden_area : whole_area).push_back({vis, t.area_ratio, t.area_ratio_sigma});
        const bool partly = t.doubt.rfind("partly hidden", 0) == 0;
        const double r = 0.5 * scene.arm.model.geometry.target_diameter;
        const double moment_max = t.observation.moments.y() / (0.25 * r * r);
        const double pred = predicted_visible && static_cast<std::size_t>(*t.name) < predicted_visible->size()
                                ? (*predicted_visible)[static_cast<std::size_t>(*t.name)]
                                : NAN;
        if (vis > 0.05 && std::isfinite(pred)) (is_hidden ? predicted_hidden : predicted_whole).push_back(pred);
        if (!is_hidden) {
          ++whole_discs;
          if (!t.trusted()) ++excluded_whole;
          false_alarms += partly;
          if (std::isfinite(t.moment_ratio)) whole_moment.push_back(t.moment_ratio);
          if (partly) {
            std::printf("  false alarm: scene %d pose %d %-8s vis %.3f predicted %.3f, %d px, area %.2f, moments %.2f / "
                        "%.2f: %s\n",
                        sc, pose, std::string(arm::TargetName(*t.name)).c_str(), vis, pred, t.observation.pixels,
                        t.area_ratio, t.moment_ratio, moment_max, t.doubt.c_str());
          }
        } else if (vis > 0.05) {
          ++hidden_discs;
          hidden_flagged += !t.trusted();
          std::snprintf(line, sizeof line, " %s vis %.2f predicted %.3f %d px area %.2f moments %.2f / %.2f err %.2f mm %s;",
                        std::string(arm::TargetName(*t.name)).c_str(), vis, pred, t.observation.pixels, t.area_ratio,
                        t.moment_ratio, moment_max, err.norm() * 1e3,
                        t.trusted() ? "REPORTED AS WHOLE" : ("flagged [" + t.doubt + "]").c_str());
          hiding += line;
        }
        if (discs && vis > 0.05) {
          const Vector3 n_C = X_CW.linear() * truth_normals[static_cast<std::size_t>(*t.name)];
          const double tilt =
              tofarm::common::RadToDeg(std::acos(std::min(1.0, std::abs(p_true->normalized().dot(n_C)))));
          const std::string& behind = hidden_by[static_cast<std::size_t>(*t.name)];
          const int n_render = scene.camera.sensor.supersampling;
          std::printf("  disc scene %d pose %d %-8s vis %.3f predicted %.3f behind %s px %d tilt %.0f area %.3f "
                      "(1 sigma %.3f) rendered %.3f face %.3f plane %d moments %.3f %.3f err %.3f trusted %d %s\n",
                      sc, pose, std::string(arm::TargetName(*t.name)).c_str(), vis, pred,
                      behind.empty() ? "-" : behind.c_str(), t.observation.pixels, tilt, t.area_ratio,
                      t.area_ratio_sigma, RenderedAreaRatio(s, static_cast<std::size_t>(*t.name), n_render),
                      RenderedAreaRatio(s, static_cast<std::size_t>(*t.name), 32), t.observation.plane.fitted ? 1 : 0,
                      t.moment_ratio, moment_max,
                      err.norm() * 1e3, t.trusted() ? 1 : 0, t.doubt.c_str());
        }
        if (verbose) {
          const Vector3 ray = p_true->normalized();
          const Vector3 lateral = err - err.dot(ray) * ray;
          const Vector3 n_C = X_CW.linear() * truth_normals[static_cast<std::size_t>(*t.name)];
          const double normal_err = err.dot(n_C);
          const Vector3 in_plane = err - normal_err * n_C;
          // The in-plane error along the view ray's projection onto the disc (the foreshortened
          // direction) and across it.
          Vector3 fore = ray - ray.dot(n_C) * n_C;
          const double tilt = tofarm::common::RadToDeg(std::acos(std::min(1.0, std::abs(ray.dot(n_C)))));
          fore = fore.norm() > 1e-9 ? fore.normalized() : tofarm::common::AnyOrthogonal(n_C);
          std::printf("    DIAG tilt %.1f deg px %d (plane %d): normal %.3f mm, in-plane fore %.3f side %.3f mm\n",
                      tilt, t.observation.pixels, t.observation.plane.points_used, normal_err * 1e3, in_plane.dot(fore) * 1e3,
                      in_plane.dot(n_C.cross(fore)) * 1e3);
          std::printf("    along ray %.3f mm, across %.3f mm; plane normal err %.1f deg\n", err.dot(ray) * 1e3,
                      lateral.norm() * 1e3,
                      tofarm::common::RadToDeg(std::acos(std::min(
                          1.0, std::abs(t.observation.plane.normal_C.dot(
                                   X_CW.linear() * truth_normals[static_cast<std::size_t>(*t.name)]))))));
        }
        if (verbose || (t.trusted() && err.norm() > 0.3e-3)) {
          std::printf("  scene %d (%.0f deg off, %.2f m, %.0f deg down) pose %d %-8s: %2d px (%d NaN) vis %.2f "
                      "err %6.3f mm (x %6.3f y %6.3f z %6.3f; sigma %.3f %.3f %.3f) area %.2f %s\n",
                      sc, view.off_plane_deg, view.distance, view.down_deg, pose,
                      std::string(arm::TargetName(*t.name)).c_str(), t.observation.pixels, t.observation.nan_pixels, vis,
                      err.norm() * 1e3, err.x() * 1e3, err.y() * 1e3, err.z() * 1e3,
                      t.observation.sigma_C.x() * 1e3, t.observation.sigma_C.y() * 1e3,
                      t.observation.sigma_C.z() * 1e3, t.area_ratio,
                      t.trusted() ? "" : ("[" + t.doubt + "]").c_str());
        }
        if (!t.trusted()) continue;
        if (is_hidden) ++false_partial;  // a hidden disc reported as whole
        ++reported;
        errors_mm.push_back(err.norm() * 1e3);
        {
          const Vector3 n_C = X_CW.linear() * truth_normals[static_cast<std::size_t>(*t.name)];
          normal_mm.push_back(std::abs(err.dot(n_C)) * 1e3);
          in_plane_mm.push_back((err - err.dot(n_C) * n_C).norm() * 1e3);
          const Vector3 ray = p_true->normalized();
          along_ray_mm.push_back(std::abs(err.dot(ray)) * 1e3);
          across_ray_mm.push_back((err - err.dot(ray) * ray).norm() * 1e3);
          const double tilt = tofarm::common::RadToDeg(std::acos(std::min(1.0, std::abs(ray.dot(n_C)))));
          const double sigma_along = std::sqrt(std::max(ray.dot(t.observation.covariance_C * ray), 0.0));
          records.push_back({sc, pose, static_cast<int>(*t.name), tilt, p_true->norm(), t.observation.pixels,
                             t.observation.plane.points_used, time_ms, err.dot(ray) * 1e3,
                             (err - err.dot(ray) * ray).norm() * 1e3, err.norm() * 1e3, sigma_along * 1e3});
        }
        bool all = true;
        for (int a = 0; a < 3; ++a) {
          errors_axis_mm[a].push_back(std::abs(err(a)) * 1e3);
          const bool in = std::abs(err(a)) <= 3 * t.observation.sigma_C(a);
          within3[a] += in;
          all = all && in;
        }
        within3_all += all;
      }
      for (std::size_t k = 0; k < visible.size(); ++k) {
        if (!(visible[k] > 0.05 && visible[k] < 0.97) || named[k]) continue;
        ++hidden_discs;
        ++hidden_unnamed;
        std::snprintf(line, sizeof line, " %s vis %.2f not named;",
                      std::string(arm::TargetName(static_cast<targets::Target>(k))).c_str(), visible[k]);
        hiding += line;
      }
      if (hidden) {
        std::printf("  hiding pose: scene %d pose %d:%s\n", sc, pose, hiding.c_str());
        ++hidden_poses;
        hidden_detected += detected;
        if (!detected && verbose) std::printf("  scene %d pose %d: a partly hidden disc not flagged\n", sc, pose);
      }
      if (!found.identification.identified()) {
        std::printf("  scene %d pose %d (base %.0f shoulder %.0f elbow %.0f wrist %.0f us): not identified: %s\n",
                    sc, pose, p[0], p[1], p[2], p[3], found.identification.reason.c_str());
        if (verbose) {
          for (const targets::FoundTarget& t : found.targets) {
            std::printf("    component: %d px (%d NaN), area %.2f, %s\n", t.observation.pixels, t.observation.nan_pixels,
                        t.area_ratio, t.doubt.c_str());
          }
          std::printf("    threshold %.1f, %d components; visible fractions:", found.threshold, found.components);
          for (double v : visible) std::printf(" %.2f", v);
          std::printf("\n");
        }
      }
      if (repeats > 0) {
        // The same pose under other noise: the trusted targets of this capture and of R more.
        std::vector<Repeated> here(4);
        auto add = [&](const targets::FoundTargets& f) {
          for (const targets::FoundTarget& t : f.targets) {
            if (!t.name || !t.trusted()) continue;
            const auto p_true = truth.Target(*t.name);
            here[static_cast<std::size_t>(*t.name)].errors.push_back(t.observation.p_C - *p_true);
            here[static_cast<std::size_t>(*t.name)].ray = p_true->normalized();
          }
        };
        add(found);
        for (int r = 0; r < repeats; ++r) add(finder.Find(s.camera().CaptureAveraged(average)));
        for (Repeated& h : here) {
          if (h.errors.size() >= 2) repeated.push_back(std::move(h));
        }
      }
    }
  }
  std::printf("target views study: %d scenes x %d poses (0-45 deg off the arm plane, 0.8-1.3 m, 0-30 deg down), "
              "%d-frame averages, seed %llu\n",
              scene_count, pose_count, average, static_cast<unsigned long long>(seed));
  for (std::size_t k = 0; k < views.size(); ++k) {
    std::printf("  scene %zu: %5.1f deg off the plane, %.2f m, %4.1f deg down\n", k, views[k].off_plane_deg,
                views[k].distance, views[k].down_deg);
  }
  const double med = Percentile(errors_mm, 0.5), p95 = Percentile(errors_mm, 0.95);
  std::printf("identified %d of %d poses; %d targets reported (trusted)\n", identified, poses, reported);
  if (!frames_used.empty()) {
    double captured = 0;
    for (double f : frames_captured) captured += f;
    captured /= static_cast<double>(frames_captured.size());
    std::printf("frames a pose for %.3f mm along the ray (probe %d, cap %d): median %.0f, 95th pct %.0f, max %.0f; "
                "captured with the probe: mean %.1f (%.1f s at 30 frames/s); capped on %d of %zu poses\n",
                g_target_sigma_mm, g_probe_frames, g_max_frames, Percentile(frames_used, 0.5),
                Percentile(frames_used, 0.95), Percentile(frames_used, 1.0), captured, captured / 30.0, capped,
                frames_used.size());
  }
  std::printf("error vs truth: median %.3f mm (bar 0.1: %s), 95th pct %.3f mm (bar 0.3: %s), max %.3f mm\n", med,
              med <= 0.1 ? "pass" : "FAIL", p95, p95 <= 0.3 ? "pass" : "FAIL", Percentile(errors_mm, 1.0));
  std::printf("  along the disc's normal median / 95th pct %.3f / %.3f mm, in its plane %.3f / %.3f mm\n",
              Percentile(normal_mm, 0.5), Percentile(normal_mm, 0.95), Percentile(in_plane_mm, 0.5),
              Percentile(in_plane_mm, 0.95));
  std::printf("  along the view ray median / 95th pct %.3f / %.3f mm, across it %.3f / %.3f mm\n",
              Percentile(along_ray_mm, 0.5), Percentile(along_ray_mm, 0.95), Percentile(across_ray_mm, 0.5),
              Percentile(across_ray_mm, 0.95));
  std::printf("  per axis median / 95th pct mm: x %.3f / %.3f, y %.3f / %.3f, z %.3f / %.3f\n",
              Percentile(errors_axis_mm[0], 0.5), Percentile(errors_axis_mm[0], 0.95),
              Percentile(errors_axis_mm[1], 0.5), Percentile(errors_axis_mm[1], 0.95),
              Percentile(errors_axis_mm[2], 0.5), Percentile(errors_axis_mm[2], 0.95));
  {
    // The floor the noise alone sets: each reported target's error drawn from a normal with its
    // reported 1σ along the view ray (the noise there, docs/targets.md "What drives the error"),
    // nothing across it and no bias. Both percentiles scale as 1/√frames.
    std::mt19937_64 floor_rng(12345);
    std::normal_distribution<double> unit;
    std::vector<double> floor_mm;
    for (const Record& r : records) {
      for (int d = 0; d < 200; ++d) floor_mm.push_back(std::abs(r.sigma_along_mm * unit(floor_rng)));
    }
    if (!floor_mm.empty()) {
      const double floor_med = Percentile(floor_mm, 0.5), floor_95 = Percentile(floor_mm, 0.95);
      const double needed = average * std::max(std::pow(floor_med / 0.1, 2), std::pow(floor_95 / 0.3, 2));
      std::printf("  the along-ray noise alone (reported 1 sigma, unbiased): median / 95th pct %.3f / %.3f mm", floor_med,
                  floor_95);
      if (g_target_sigma_mm > 0) std::printf("\n");
      else std::printf("; both bars need at least %.0f frames by it\n", std::ceil(needed));
    }
  }
  auto share = [&](int n) { return reported ? 100.0 * n / reported : NAN; };
  const double worst = std::min({share(within3[0]), share(within3[1]), share(within3[2])});
  std::printf("within 3 reported sigma: x %.1f %%, y %.1f %%, z %.1f %%, all three %.1f %% (bar >= 95 %% per axis: %s)\n",
              share(within3[0]), share(within3[1]), share(within3[2]), share(within3_all),
              worst >= 95 ? "pass" : "FAIL");
  const double detected_share = hidden_poses ? 100.0 * hidden_detected / hidden_poses : NAN;
  std::printf("poses hiding part of a disc: %d, detected in %d (%.1f %%; bar >= 99 %%: %s); hidden discs "
              "reported as whole: %d; whole discs left out: %d of %d\n",
              hidden_poses, hidden_detected, detected_share,
              hidden_poses == 0 || detected_share >= 99 ? "pass" : "FAIL", false_partial, excluded_whole,
              whole_discs);
  std::printf("partly hidden discs (5-97 %% visible): %d, flagged %d, not named %d, reported as whole %d; "
              "whole discs flagged partly hidden (false alarms): %d of %d\n",
              hidden_discs, hidden_flagged, hidden_unnamed, false_partial, false_alarms, whole_discs);
  char pose_error[96] = "";
  if (g_visibility == 2) {
    std::snprintf(pose_error, sizeof pose_error, " (pose error 1 sigma %.2f mm, %.2f deg, joints %.2f deg)",
                  g_pose_error_mm, g_pose_error_deg, g_joint_error_deg);
  }
  std::printf("predicted visibility %s%s; the arm's model at "
              "the true pose against the truth's ray test: %d discs facing the camera, worst difference %.3f, %d on the "
              "other side of 97 %%\n",
              g_visibility == 0   ? "off"
              : g_visibility == 1 ? "at the true pose"
              : g_visibility == 2 ? "at the estimate"
                                  : "by each view's calibration",
              pose_error, model_discs, model_worst, model_disagree);
  if (g_visibility == 3) std::printf("  calibrations refused: %d of %d\n", calibrations_refused, scene_count);
  if (g_visibility != 0 && !predicted_hidden.empty() && !predicted_whole.empty()) {
    std::printf("  predicted visible of the named partly hidden discs max / median %.3f / %.3f; of the whole ones "
                "0.1st / 1st pct / min %.3f / %.3f / %.3f\n",
                Percentile(predicted_hidden, 1.0), Percentile(predicted_hidden, 0.5), Percentile(predicted_whole, 0.001),
                Percentile(predicted_whole, 0.01), Percentile(predicted_whole, 0.0));
  }
  if (!whole_moment.empty()) {
    std::printf("named whole discs' smaller second moment over a whole disc's: 0.1st / 1st / 5th pct / median "
                "%.3f / %.3f / %.3f / %.3f\n",
                Percentile(whole_moment, 0.001), Percentile(whole_moment, 0.01), Percentile(whole_moment, 0.05),
                Percentile(whole_moment, 0.5));
  }

  if (breakdown && !records.empty()) PrintBreakdown(records);
  if (breakdown && !whole_area.empty()) {
    // The area limit (TargetFinderConfig::min_area_ratio) against what it must separate.
    std::vector<double> area;
    for (const auto& w : whole_area) area.push_back(w[1]);
    std::printf("named whole discs (%zu): area ratio 1st / 5th pct / median %.3f / %.3f / %.3f; partly hidden "
                "(visible, area):",
                area.size(), Percentile(area, 0.01), Percentile(area, 0.05), Percentile(area, 0.5));
    for (const auto& h : hidden_area) std::printf(" (%.2f, %.2f)", h[0], h[1]);
    std::printf("\n");
    // The area's shortfall in units of its own 1σ (TargetFinderConfig::area_sigmas), of the
    // whole discs whose plane was fitted (a 1σ > 0), and how many fall below each limit.
    std::vector<double> z, z_hidden;
    int below_fixed = 0, below_sigma = 0;
    const targets::TargetFinderConfig defaults;
    for (const auto& w : whole_area) {
      below_fixed += w[1] < defaults.min_area_ratio;
      below_sigma += w[1] < defaults.AreaLimit(w[2]);
      if (w[2] > 0) z.push_back((1 - w[1]) / w[2]);
    }
    for (const auto& h : hidden_area) {
      if (h[2] > 0) z_hidden.push_back((1 - h[1]) / h[2]);
    }
    std::printf("  whole discs' (1 - area ratio) / its 1 sigma (%zu with a fitted plane): 50th / 95th / 99th pct / max "
                "%.2f / %.2f / %.2f / %.2f; below %.2f: %d, below the default limit (%.0f sigma, not below %.2f): %d; of the "
                "partly hidden: median %.2f, min %.2f\n",
                z.size(), Percentile(z, 0.5), Percentile(z, 0.95), Percentile(z, 0.99), Percentile(z, 1.0),
                defaults.min_area_ratio, below_fixed, defaults.area_sigmas, defaults.lowest_area_ratio, below_sigma,
                Percentile(z_hidden, 0.5), Percentile(z_hidden, 0.0));
  }
  if (!repeated.empty()) {
    // Bias: the mean error over the captures of a target; noise: the scatter about it (the
    // sample standard deviation); along and across the view ray.
    std::vector<double> bias_along, bias_across, noise_along, noise_across;
    double mean_n = 0;
    for (const Repeated& h : repeated) {
      Vector3 mean = Vector3::Zero();
      for (const Vector3& e : h.errors) mean += e;
      mean /= static_cast<double>(h.errors.size());
      double va = 0, vc = 0;
      for (const Vector3& e : h.errors) {
        const Vector3 d = e - mean;
        const double a = d.dot(h.ray);
        va += a * a;
        vc += (d - a * h.ray).squaredNorm();
      }
      const double dof = static_cast<double>(h.errors.size() - 1);
      const double a = mean.dot(h.ray);
      bias_along.push_back(std::abs(a) * 1e3);
      bias_across.push_back((mean - a * h.ray).norm() * 1e3);
      noise_along.push_back(std::sqrt(va / dof) * 1e3);
      noise_across.push_back(std::sqrt(vc / dof) * 1e3);
      mean_n += static_cast<double>(h.errors.size());
    }
    mean_n /= static_cast<double>(repeated.size());
    std::printf("bias vs noise (%zu targets, %.1f captures each of %d frames): |bias| along the ray median / 95th "
                "%.3f / %.3f mm, across %.3f / %.3f mm; noise 1 sigma along %.3f / %.3f mm, across %.3f / %.3f mm "
                "(the bias includes the noise / sqrt(captures))\n",
                repeated.size(), mean_n, average, Percentile(bias_along, 0.5), Percentile(bias_along, 0.95),
                Percentile(bias_across, 0.5), Percentile(bias_across, 0.95), Percentile(noise_along, 0.5),
                Percentile(noise_along, 0.95), Percentile(noise_across, 0.5), Percentile(noise_across, 0.95));
  }

  if (!start_times_ms.empty()) {
    int runs = 0, named = 0;
    std::vector<double> start_errors;
    for (std::size_t sc = 0; sc < views.size(); ++sc) {
      for (double t0 : start_times_ms) {
        sim::Scene scene = MakeScene(views[sc], seed * 1000 + sc * 100 + 99);
        scene.camera.sensor.integration_time_ms = t0;
        sim::Simulation s(scene);
        targets::TargetFinder finder(s.camera().model(), FinderConfig(scene));
        const targets::ExposureResult exposure = targets::ChooseIntegrationTime(s.camera(), finder, Exposure());
        const tof::Frame frame = s.camera().CaptureAveraged(average);
        const sim::SimTruth truth = s.Truth();
        const targets::FoundTargets& found = finder.Find(frame);
        ++runs;
        double worst_mm = 0;
        int trusted = 0;
        std::string doubts;
        for (const targets::FoundTarget& t : found.targets) {
          if (t.name && !t.trusted()) doubts += " " + std::string(arm::TargetName(*t.name)) + ": " + t.doubt + ";";
          if (!t.name || !t.trusted()) continue;
          ++trusted;
          const double e = (t.observation.p_C - *truth.Target(*t.name)).norm() * 1e3;
          worst_mm = std::max(worst_mm, e);
          start_errors.push_back(e);
        }
        const bool ok = found.identification.identified() && trusted == static_cast<int>(found.identification.observation_of_name.size());
        named += ok;
        std::printf("  scene %zu from %.1f ms: chose %.1f ms in %d frames; %s, %d trusted, worst error %.3f mm%s\n", sc,
                    t0, exposure.integration_time_ms, exposure.frames, ok ? "named" : "NOT NAMED", trusted, worst_mm,
                    ok ? "" : (" (" + found.identification.reason + doubts + ")").c_str());
      }
    }
    std::printf("from integration times %s ms: named on %d of %d runs (bar: all: %s); error median %.3f mm, "
                "95th pct %.3f mm\n",
                argv[0] ? "given" : "", named, runs, named == runs ? "pass" : "FAIL",
                Percentile(start_errors, 0.5), Percentile(start_errors, 0.95));
  }
  return 0;
}
