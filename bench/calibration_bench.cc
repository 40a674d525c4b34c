// The calibration's accuracy bar (issue #6): calibrate on the default scene and on five
// more seeded scenes with other camera poses, the true servo maps perturbed by up to ±8% in
// gain and ±8° in offset from nominal, once without deadband and backlash and once with
// 4 µs and 0.3° on every servo; evaluate each against the simulator's truth
// (tofarm/studies/simulated_calibration.h), with every move from the calibrated side and,
// with deadband and backlash, also straight; print every figure with its ratio to its bar
// (issue #16's bars) and the real-hardware time by the procedure's timing model; for both
// plans (the paper's sweeps and the designed poses, pose_design.h) in one run, and the worst
// figures side by side with their ratio designed / paper.
//
//   calibration_bench [--quick]   (--quick: the default scene only)
//   calibration_bench --seeds N   (the reported 1σ against the scatter over N seeds, seeds
//                                  1 + S … N + S with --seed S)
//   calibration_bench --seeds N --monte-carlo M   (and the first seed's data estimated again
//                                  under M draws of the noise its targets report)
//   --seed N                      (every scene's sensor-noise seed shifted by N: another draw)
//   --no-probe, --fixed-exposure  (the plan centred at 1500 µs without a probe; the camera's
//                                  integration time as it is: what varies with the seed then
//                                  is the sensor's noise alone)
//   --plan paper|designed         (one plan only)
//   --min-frames N, --settle-s S  (the procedure's first average and settle, to compare)
//   --centre-step-us S            (the step the plan's centre is rounded to; 1: to the µs, as before)
//   --frames N                    (the most frames a pose averages)
//   --designed-poses N, --designed-frames N  (the designed plan's most fit poses, its frames a pose)
//   --weighting isotropic|covariance, --bias-floor-mm S  (the refinement's weighting of the
//                                  targets and its systematic floor: RefinementConfig)
//   --tool-wrist-correlation R    (the tool and wrist discs' systematic errors correlated by R:
//                                  RefinementConfig::tool_wrist_correlation)
//   --base-span-us N              (both plans' base rotation over ±N µs about the centre: the
//                                  paper plan's seven poses (default ±300, base_offsets_us), the
//                                  designed plan's candidates (default ±375,
//                                  designed_base_half_span_us))
//   --designed-wrist-fraction F   (the wrist's excursion in the designed plan's shoulder and
//                                  elbow sweep candidates, a fraction of its half span:
//                                  ProcedureConfig::designed_wrist_fraction, default 0.5)
//   --predicted-visibility        (the procedure leaves out the targets the arm's shape hides
//                                  by its estimate: calib::ProcedureConfig::arm_shape)
//   --supersampling N             (the simulated camera's n × n sub-rays per pixel, [1, 16]; the
//                                  scene's 4 when not given: how much of the errors is the
//                                  simulator's quantised edge coverage, issues #16 and #18)
//   --edge-supersampling M        (the simulated camera's edge refinement: the edge pixels cast
//                                  again with M × M sub-rays, SensorConfig::edge_supersampling;
//                                  0 or above the supersampling, at most 32)
//   --background-albedo A         (the table, the wall and the arm all of albedo A, as
//                                  target_views_study's: a disc's surroundings then no brighter
//                                  on one side than on the other, whatever the links around it)
//   --wall-albedo A, --table-albedo A  (the wall's or the table's albedo alone, after
//                                  --background-albedo: which surface behind the arm matters)
//   --local-background            (the finder's centroid takes each rim pixel's background from
//                                  the ring pixels near it: targets::CentroidConfig::
//                                  local_background; not with --seeds)
//   --trace FILE                  (with ideal servos, per capture: the wrist and tool discs'
//                                  centroid errors against the truth and, per pixel of each
//                                  disc's component and ring, the measured amplitude, the
//                                  background subtracted, the estimated and the true coverage
//                                  (a noise-free render of the discs alone) and the geoms its
//                                  sub-rays see; with --quick --plan paper, one scene)
//   --one-background              (the finder's centroid takes one background level for a disc's
//                                  rim pixels, as before 2026-12-25, instead of solving each as a
//                                  mix of the disc and the near and far surfaces of its ring:
//                                  targets::CentroidConfig::two_surface_background off)
//   --truth                       (with ideal servos, per scene: each target's centroid error
//                                  against the simulator's true disc centre, the wrist's lever
//                                  angle errors against the wrist pulse, and the gains and
//                                  offsets the same estimator gives from the true centres and
//                                  from the true centres plus noise drawn from the reported
//                                  covariances: which part of the errors the centroids' bias is)

#include <Eigen/Eigenvalues>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofarm/arm/arm_shape.h"
#include "tofarm/calib/estimator.h"
#include "tofarm/studies/bench_scenes.h"
#include "tofarm/studies/simulated_calibration.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"
#include "tofarm/sim/tof_sensor.h"
#include "tofarm/targets/target_finder.h"

#include <map>
#include <mujoco/mujoco.h>

namespace {

using namespace tofarm;

using Variant = studies::NamedScene;

// What --truth measures on one run (ideal servos).
struct TruthStudy {
  bool done = false;
  /// Per target over the fit poses: measured − true centre, mm: mean along the view ray, RMS
  /// along it, RMS across it, and the reported 1σ along and across (RMS).
  std::array<double, arm::kTargetCount> along_mean{}, along_rms{}, across_rms{}, sigma_along{}, sigma_across{};
  std::array<int, arm::kTargetCount> count{};
  /// The true disc centres against the true model's FK at the commanded pulses, mm (RMS, max).
  double model_rms_mm = 0, model_max_mm = 0;
  /// Over the wrist sweep: the measured lever angles' errors (tool − wrist, wrist − elbow, in
  /// the true arm plane) against the wrist pulse, as a line: its slope as a gain error of the
  /// wrist (%, slope / true gain) and its value at 1500 µs (deg).
  double tool_lever_gain_percent = 0, tool_lever_offset_deg = 0;
  double forearm_lever_gain_percent = 0, forearm_lever_offset_deg = 0;
  /// The estimator on the same poses with the true centres, and with the true centres plus
  /// noise drawn from each target's reported covariance (and the capture's common mode).
  calib::CalibrationErrors with_truth, with_truth_and_noise;
  /// The estimator on the true centres with the measured error put back on a part of the
  /// measurements only: named by `parts` ("across the ray", "tool target", "wrist sweep" …).
  std::vector<std::string> parts;
  std::vector<calib::CalibrationErrors> with_part;
};

struct Row {
  std::string scene;
  bool accepted = false;
  std::string refusal;
  calib::CalibrationErrors errors;           ///< moves from the calibrated side
  calib::CalibrationErrors straight_errors;  ///< moves straight to each pose
  double validation_rms_mm = 0;
  double wall_s = 0;
  calib::ProcedureRun procedure;
  TruthStudy truth;
};

// The procedure's settings under test (the defaults unless --min-frames / --settle-s).
calib::ProcedureConfig g_procedure;
// Added to every scene's sensor-noise seed (--seed N), to see how the figures move with it.
std::uint64_t g_seed_shift = 0;
// The estimator's settings under test (the defaults unless --weighting / --bias-floor-mm).
calib::EstimatorConfig g_estimator;
// --truth: the TruthStudy of every ideal-servo run.
bool g_truth = false;
// --predicted-visibility: the procedure leaves out the targets its estimate predicts partly
// hidden by the arm's shape (calib::ProcedureConfig::arm_shape: the scene's kind of shape
// for the nominal geometry and table).
bool g_predicted_visibility = false;
// --supersampling N: the simulated camera's sub-rays per pixel along each axis (0: the scene's).
int g_supersampling = 0;
// --edge-supersampling M: the simulated camera's edge refinement (-1: the scene's).
int g_edge_supersampling = -1;
// --background-albedo A: every Lambertian surface of the scene (table, wall, arm) of albedo A
// (-1: the scene's own).
double g_background_albedo = -1;
// --wall-albedo A, --table-albedo A: that surface's albedo alone (-1: as above).
double g_wall_albedo = -1, g_table_albedo = -1;
// --local-background: CentroidConfig::local_background in the finder.
bool g_local_background = false;
// CentroidConfig::two_surface_background in the finder (on by default; --one-background: off).
bool g_two_surface = targets::CentroidConfig{}.two_surface_background;

// --trace FILE: per capture of the ideal-servo runs, the wrist and tool discs' centroid errors
// against the simulator's truth and, per pixel of each disc's component and ring, what the
// plane-area coverage was made of (issues #16, #18: the wrist gain's bias, traced pixel by pixel).
std::FILE* g_trace = nullptr;

// The world with only its retro-reflective surfaces (the target discs): every other hit is a
// miss, so a render of it gives each pixel's light from the discs alone.
class DiscsOnly final : public sim::RayCaster {
 public:
  explicit DiscsOnly(const sim::World& world) : world_(world) {}
  std::optional<sim::RayHit> Cast(const common::Vector3& origin_W, const common::Vector3& direction_W) const override {
    std::optional<sim::RayHit> hit = world_.Cast(origin_W, direction_W);
    if (hit && hit->material.kind != sim::Material::Kind::kRetroReflective) return std::nullopt;
    return hit;
  }

 private:
  const sim::World& world_;
};

// The name of the geom the ray from the camera through sub-pixel (u, v) meets first ("-": none).
std::string GeomSeen(const sim::World& world, const common::RigidTransform& X_WC, const tof::CameraModel& camera,
                     double u, double v, double* distance) {
  const common::Vector3 dir = X_WC.linear() * camera.Unproject(common::Vector2(u, v));
  const common::Vector3 p = X_WC.translation();
  const mjtNum pnt[3] = {p.x(), p.y(), p.z()}, vec[3] = {dir.x(), dir.y(), dir.z()};
  int geom = -1;
  const mjtNum d = mj_ray(world.model(), world.data(), pnt, vec, nullptr, 1, -1, &geom);
  *distance = d;
  if (geom < 0 || d < 0) return "-";
  const char* name = mj_id2name(world.model(), mjOBJ_GEOM, geom);
  const std::string g = name != nullptr ? name : "geom" + std::to_string(geom);
  if (g == "wall" || g == "table" || g.rfind("target_", 0) == 0) return g;
  // The arm's other geoms by their body (hand, finger_left, forearm …).
  const char* body = mj_id2name(world.model(), mjOBJ_BODY, world.model()->geom_bodyid[geom]);
  return body != nullptr ? body : g;
}

void TraceCapture(sim::Simulation& simulation, const tof::Frame& frame, const calib::FoundPositions& found,
                  int capture) {
  sim::World& world = simulation.world();
  sim::SimCamera& cam = simulation.camera();
  const tof::CameraModel& camera = cam.model();
  const common::RigidTransform X_WC = cam.X_WC();
  const sim::SimTruth truth = simulation.Truth();
  // The discs' own light: the same sensor's noise-free render of the discs alone.
  sim::TofSensor discs(camera, cam.sensor().config(), 1);
  discs.Render(DiscsOnly(world), X_WC);
  const std::vector<sim::PixelSignal>& full = cam.sensor().effective_signals();
  const std::vector<sim::PixelSignal>& own = discs.signals();
  const double cd = cam.sensor().config().demodulation_contrast;
  const int n_sub = cam.sensor().config().supersampling;
  targets::TargetFinderConfig finder_config;
  finder_config.centroid.local_background = g_local_background;
  finder_config.centroid.two_surface_background = g_two_surface;
  targets::TargetFinder finder(camera, finder_config);
  finder.Find(frame);
  const targets::Segmentation& seg = finder.segmentation();
  targets::CentroidEstimator estimator(camera, finder_config.centroid);
  estimator.set_record_pixels(true);
  // The arm plane's normal (the pitch axes) in C.
  const double yaw = truth.joints.base;
  const common::Vector3 n_arm = truth.X_CB().linear() * common::Vector3(-std::sin(yaw), std::cos(yaw), 0);
  const auto wrist_true = truth.Target(arm::Target::kWrist), tool_true = truth.Target(arm::Target::kTool);
  const sim::SimServoController& servos = simulation.controller();
  std::fprintf(g_trace, "capture %d pulses base %.0f shoulder %.0f elbow %.0f wrist %.0f us; integration %.2f ms\n",
               capture, servos.servo(arm::Joint::kBase).commanded_pulse_us(),
               servos.servo(arm::Joint::kShoulder).commanded_pulse_us(),
               servos.servo(arm::Joint::kElbow).commanded_pulse_us(),
               servos.servo(arm::Joint::kWrist).commanded_pulse_us(), cam.sensor().config().integration_time_ms);
  for (const arm::Target target : {arm::Target::kWrist, arm::Target::kTool}) {
    const auto p_true = truth.Target(target);
    if (!p_true) continue;
    const auto uv = camera.Project(*p_true);
    if (!uv) continue;
    // The component nearest the true centre's pixel.
    const targets::Component* best = nullptr;
    double best_d = 4;  // px
    for (const targets::Component& c : seg.components) {
      const common::Vector2 centre = targets::PixelCentroidEq5(c, seg.frame_peak_amplitude);
      const double d = (centre - *uv).norm();
      if (d < best_d) {
        best_d = d;
        best = &c;
      }
    }
    const std::string name(arm::TargetName(target));
    if (best == nullptr) {
      std::fprintf(g_trace, "  %s: no component within 4 px of the true centre\n", name.c_str());
      continue;
    }
    const targets::TargetObservation obs = estimator.Estimate(frame, seg, *best);
    const auto& px = estimator.LastPixelWeights();
    // Directions: along the ray, across it in the arm plane, across it along the plane's normal;
    // across the gripper (in the arm plane, perpendicular to wrist → tool).
    const common::Vector3 ray = p_true->normalized();
    const common::Vector3 in_plane = ray.cross(n_arm).normalized();
    const common::Vector3 perp = ray.cross(in_plane).normalized();
    common::Vector3 across_gripper = in_plane;
    if (wrist_true && tool_true) across_gripper = n_arm.cross((*tool_true - *wrist_true).normalized()).normalized();
    const common::Vector3 e = (obs.p_C - *p_true) * 1e3;
    const int k = static_cast<int>(target);
    const std::string finder_note =
        found.p_CT[k] ? common::FormatFixed((*found.p_CT[k] - obs.p_C).norm() * 1e3, 4) + " mm from the finder's" : "not named by the finder";
    // The amplitude scale (counts per electron of c_d·|Z|) from the component's pixels.
    double sa = 0, se = 0;
    for (const auto& p : px) {
      if (!p.in_component || p.saturated) continue;
      const sim::PixelSignal& s = full[static_cast<std::size_t>(p.v * camera.width() + p.u)];
      sa += p.amplitude;
      se += cd * std::hypot(s.re, s.im);
    }
    const double scale = se > 0 ? sa / se : 0;
    double interior_background = 0;
    // The true coverage is the discs' own light over a fully covered pixel's: the estimator's
    // level is background-subtracted, so it is put back to the discs' scale by the interior
    // pixels (fully covered: their own light over the level, median).
    std::vector<double> ratio;
    for (const auto& p : px) {
      if (!p.interior || p.saturated || !(p.level > 0)) continue;
      interior_background = p.background;
      const std::size_t i = static_cast<std::size_t>(p.v * camera.width() + p.u);
      ratio.push_back(scale * cd * std::hypot(own[i].re, own[i].im) * p.t * p.t / p.level);
    }
    double level_scale = 1;
    if (!ratio.empty()) {
      std::nth_element(ratio.begin(), ratio.begin() + static_cast<std::ptrdiff_t>(ratio.size() / 2), ratio.end());
      level_scale = ratio[ratio.size() / 2];
    }
    // The estimate from the true coverage (the discs' own light over the same level).
    common::Vector3 s_true = common::Vector3::Zero(), s_est = common::Vector3::Zero();
    double w_true = 0, w_est = 0;
    struct Tally {
      double shift_in_plane = 0, shift_gripper = 0, shift_perp = 0;
      int pixels = 0;
    };
    std::map<std::string, Tally> by_surface;
    std::string rows;
    for (const auto& p : px) {
      const std::size_t i = static_cast<std::size_t>(p.v * camera.width() + p.u);
      const double a_full = scale * cd * std::hypot(full[i].re, full[i].im);
      const double a_disc = scale * cd * std::hypot(own[i].re, own[i].im);
      const double f_true = p.level > 0 ? a_disc * p.t * p.t / (p.level * level_scale) : 0;
      // What the pixel's uncovered part returns, per fully uncovered pixel (its true background).
      const double b_true = f_true < 0.98 ? (a_full - a_disc) / (1 - f_true) : 0;
      w_true += f_true * p.footprint;
      s_true += f_true * p.footprint * p.q_C;
      w_est += p.coverage * p.footprint;
      s_est += p.coverage * p.footprint * p.q_C;
      // What its sub-rays see.
      std::map<std::string, int> seen;
      double bg_range = 0;
      int bg_n = 0;
      for (int j = 0; j < n_sub; ++j) {
        for (int m = 0; m < n_sub; ++m) {
          double d = 0;
          const std::string g = GeomSeen(world, X_WC, camera, p.u - 0.5 + (m + 0.5) / n_sub, p.v - 0.5 + (j + 0.5) / n_sub, &d);
          ++seen[g];
          if (g.rfind("target_", 0) != 0 && d > 0) {
            bg_range += d;
            ++bg_n;
          }
        }
      }
      std::string what, dominant = "-";
      int dominant_n = -1;
      for (const auto& [g, c] : seen) {
        what += (what.empty() ? "" : ",") + g + ":" + std::to_string(c);
        if (g != "target_" + name && c > dominant_n) {
          dominant_n = c;
          dominant = g;
        }
      }
      if (dominant_n <= 0) dominant = "(disc)";
      const double df = p.coverage - f_true;  // coverage error
      Tally& t = by_surface[dominant];
      ++t.pixels;
      // Its first-order share of the centroid's shift, mm (summed after the loop's Σω is known).
      t.shift_in_plane += df * p.footprint * (p.q_C - obs.p_C).dot(in_plane);
      t.shift_gripper += df * p.footprint * (p.q_C - obs.p_C).dot(across_gripper);
      t.shift_perp += df * p.footprint * (p.q_C - obs.p_C).dot(perp);
      char line[512];
      std::snprintf(line, sizeof line,
                    "    px %3d %3d %s%s A %8.1f (noise-free %8.1f) disc %8.1f true bg %7.1f (per uncovered px %7.1f) subtracted %7.1f"
                    " f est %6.3f true %6.3f err %+6.3f  x_plane %+6.2f mm  bg range %.3f m  sees %s\n",
                    p.u, p.v, p.in_component ? (p.interior ? "I" : "C") : "R", p.saturated ? "s" : " ", p.amplitude,
                    a_full, a_disc, a_full - a_disc, b_true, p.background, p.coverage, f_true, df,
                    (p.q_C - obs.p_C).dot(in_plane) * 1e3, bg_n > 0 ? bg_range / bg_n : 0.0, what.c_str());
      rows += line;
    }
    const common::Vector3 p_from_true = s_true / w_true;
    const common::Vector3 e_true = (p_from_true - *p_true) * 1e3;
    std::fprintf(g_trace,
                 "  %s: %d px, error mm ray %+.3f across-in-plane %+.3f perp %+.3f across-gripper %+.3f (%s);"
                 " from the true coverage: ray %+.3f in-plane %+.3f perp %+.3f gripper %+.3f; background median %.1f, scale %.4f\n",
                 name.c_str(), obs.pixels, e.dot(ray), e.dot(in_plane), e.dot(perp), e.dot(across_gripper),
                 finder_note.c_str(), e_true.dot(ray), e_true.dot(in_plane), e_true.dot(perp),
                 e_true.dot(across_gripper), interior_background, scale);
    for (const auto& [g, t] : by_surface) {
      std::fprintf(g_trace, "    coverage errors of the pixels mostly beside %-10s (%2d px): shift in-plane %+.3f gripper %+.3f perp %+.3f mm\n",
                   g.c_str(), t.pixels, t.shift_in_plane / w_est * 1e3, t.shift_gripper / w_est * 1e3,
                   t.shift_perp / w_est * 1e3);
    }
    std::fputs(rows.c_str(), g_trace);
  }
  std::fflush(g_trace);
}

// The scene options of the command line (--supersampling, --edge-supersampling, the albedos).
void ApplySceneOptions(sim::Scene& scene) {
  if (g_supersampling > 0) scene.camera.sensor.supersampling = g_supersampling;
  if (g_edge_supersampling >= 0) scene.camera.sensor.edge_supersampling = g_edge_supersampling;
  if (g_background_albedo >= 0) {
    scene.table.reflectivity = scene.wall.reflectivity = scene.arm.reflectivity = g_background_albedo;
  }
  if (g_wall_albedo >= 0) scene.wall.reflectivity = g_wall_albedo;
  if (g_table_albedo >= 0) scene.table.reflectivity = g_table_albedo;
}

// Least-squares line y = a + b·x: {a, b}.
std::array<double, 2> FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return {(sy - b * sx) / n, b};
}

// The TruthStudy of `data` (its poses captured when the simulator's truth was `truths`, one
// per pose) for the scene's true arm and X_CB.
TruthStudy StudyTruth(const calib::CalibrationData& data, const std::vector<sim::SimTruth>& truths,
                      const arm::ArmModel& truth_arm, const common::RigidTransform& true_X_CB, std::uint64_t seed) {
  TruthStudy s;
  s.done = true;
  const arm::ArmModel nominal = arm::Al5dPreset();
  calib::CalibrationData true_data = data, noisy_data = data;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  double model2 = 0;
  int model_n = 0;
  std::vector<double> wrist_pulse, tool_lever_error, forearm_lever_error;
  for (std::size_t i = 0; i < data.poses.size(); ++i) {
    const calib::PoseObservation& pose = data.poses[i];
    const sim::SimTruth& t = truths[i];
    const double cm = std::sqrt(pose.common_mode_range_variance) * normal(rng);
    std::array<std::optional<common::Vector3>, arm::kTargetCount> true_p;
    for (int k = 0; k < arm::kTargetCount; ++k) {
      const auto target = static_cast<arm::Target>(k);
      true_p[k] = t.Target(target);
      if (!true_p[k] || !pose.p_CT[k]) continue;
      true_data.poses[i].p_CT[k] = *true_p[k];
      common::Vector3 noisy = *true_p[k] + cm * true_p[k]->normalized();
      if (pose.covariance_CT[k]) {
        // Each covariance holds the common mode's share: the rest drawn independently.
        const common::Vector3 ray = true_p[k]->normalized();
        common::Matrix3 own = *pose.covariance_CT[k] - pose.common_mode_range_variance * ray * ray.transpose();
        const Eigen::SelfAdjointEigenSolver<common::Matrix3> eig(own);
        for (int a = 0; a < 3; ++a) {
          noisy += std::sqrt(std::max(0.0, eig.eigenvalues()[a])) * normal(rng) * eig.eigenvectors().col(a);
        }
      }
      noisy_data.poses[i].p_CT[k] = noisy;
      if (pose.role == calib::PoseRole::kProbe || pose.role == calib::PoseRole::kValidation) continue;
      const common::Vector3 e = (*pose.p_CT[k] - *true_p[k]) * 1e3;
      const common::Vector3 ray = true_p[k]->normalized();
      const double along = e.dot(ray);
      s.along_mean[k] += along;
      s.along_rms[k] += along * along;
      s.across_rms[k] += (e - along * ray).squaredNorm();
      if (pose.covariance_CT[k]) {
        const common::Matrix3 c = *pose.covariance_CT[k] * 1e6;
        const double ca = ray.dot(c * ray);
        s.sigma_along[k] += ca;
        s.sigma_across[k] += c.trace() - ca;
      }
      ++s.count[k];
      if (const auto fk = arm::PredictTarget(truth_arm, true_X_CB, pose.pulses, target)) {
        const double d = (*fk - *true_p[k]).norm() * 1e3;
        model2 += d * d;
        s.model_max_mm = std::max(s.model_max_mm, d);
        ++model_n;
      }
    }
    // The wrist's levers in the true arm plane (normal n = the pitch axes in C).
    if (pose.role == calib::PoseRole::kSweep && pose.swept == arm::Joint::kWrist && pose.p_CT[1] && pose.p_CT[2] &&
        pose.p_CT[3] && true_p[1] && true_p[2] && true_p[3]) {
      const double yaw = t.joints.base;
      const common::Vector3 n = true_X_CB.linear() * common::Vector3(-std::sin(yaw), std::cos(yaw), 0);
      auto angle_error = [&](const common::Vector3& measured, const common::Vector3& truth) {
        const common::Vector3 m = measured - measured.dot(n) * n, u = truth - truth.dot(n) * n;
        return common::RadToDeg(std::atan2(n.dot(u.cross(m)), u.dot(m)));
      };
      wrist_pulse.push_back(pose.pulses[static_cast<int>(arm::Joint::kWrist)]);
      tool_lever_error.push_back(angle_error(*pose.p_CT[3] - *pose.p_CT[2], *true_p[3] - *true_p[2]));
      forearm_lever_error.push_back(angle_error(*pose.p_CT[2] - *pose.p_CT[1], *true_p[2] - *true_p[1]));
    }
  }
  for (int k = 0; k < arm::kTargetCount; ++k) {
    if (s.count[k] == 0) continue;
    s.along_mean[k] /= s.count[k];
    s.along_rms[k] = std::sqrt(s.along_rms[k] / s.count[k]);
    s.across_rms[k] = std::sqrt(s.across_rms[k] / s.count[k]);
    s.sigma_along[k] = std::sqrt(s.sigma_along[k] / s.count[k]);
    s.sigma_across[k] = std::sqrt(s.sigma_across[k] / s.count[k]);
  }
  s.model_rms_mm = model_n > 0 ? std::sqrt(model2 / model_n) : 0;
  if (wrist_pulse.size() >= 2) {
    const double gain = truth_arm.servo(arm::Joint::kWrist).gain_deg_per_us;
    const auto tool = FitLine(wrist_pulse, tool_lever_error);
    const auto forearm = FitLine(wrist_pulse, forearm_lever_error);
    // The wrist angle is the tool lever's angle less the forearm's.
    s.tool_lever_gain_percent = 100 * tool[1] / gain;
    s.tool_lever_offset_deg = tool[0] + tool[1] * arm::kNeutralPulseUs;
    s.forearm_lever_gain_percent = 100 * forearm[1] / gain;
    s.forearm_lever_offset_deg = forearm[0] + forearm[1] * arm::kNeutralPulseUs;
  }
  // The measured errors put back on a part only: along / across the ray, per target, per phase.
  auto with_error_of = [&](const std::string& name, const std::function<common::Vector3(std::size_t, int)>& error) {
    calib::CalibrationData d = true_data;
    for (std::size_t i = 0; i < d.poses.size(); ++i) {
      for (int k = 0; k < arm::kTargetCount; ++k) {
        if (d.poses[i].p_CT[k] && data.poses[i].p_CT[k]) *d.poses[i].p_CT[k] += error(i, k);
      }
    }
    s.parts.push_back(name);
    s.with_part.push_back(calib::CompareWithTruth(calib::EstimateCalibration(d, nominal, g_estimator).calibration,
                                                  truth_arm, true_X_CB, {}));
  };
  auto error_of = [&](std::size_t i, int k) -> common::Vector3 {
    return *data.poses[i].p_CT[k] - *true_data.poses[i].p_CT[k];
  };
  auto along = [&](std::size_t i, int k) -> common::Vector3 {
    const common::Vector3 ray = true_data.poses[i].p_CT[k]->normalized();
    return ray * ray.dot(error_of(i, k));
  };
  with_error_of("only along the ray", along);
  with_error_of("only across the ray", [&](std::size_t i, int k) -> common::Vector3 { return error_of(i, k) - along(i, k); });
  const char* target_names[] = {"shoulder", "elbow", "wrist", "tool"};
  for (int target = 0; target < arm::kTargetCount; ++target) {
    with_error_of(std::string("only the ") + target_names[target] + " target", [&](std::size_t i, int k) -> common::Vector3 {
      return k == target ? error_of(i, k) : common::Vector3::Zero();
    });
  }
  // The tool target's error in the true arm's frame: along the gripper (from the wrist to the
  // tool target), across it in the arm plane, along the discs' normal n.
  auto tool_part = [&](std::size_t i, int k, int axis) -> common::Vector3 {
    if (k != static_cast<int>(arm::Target::kTool) || !true_data.poses[i].p_CT[2]) return common::Vector3::Zero();
    const double yaw = truths[i].joints.base;
    const common::Vector3 n = true_X_CB.linear() * common::Vector3(-std::sin(yaw), std::cos(yaw), 0);
    const common::Vector3 d = (*true_data.poses[i].p_CT[3] - *true_data.poses[i].p_CT[2]).normalized();
    const common::Vector3 u = n.cross(d);
    const common::Vector3 dir = axis == 0 ? d : axis == 1 ? u : n;
    return dir * dir.dot(error_of(i, k));
  };
  with_error_of("only the tool target along the gripper", [&](std::size_t i, int k) { return tool_part(i, k, 0); });
  with_error_of("only the tool target across the gripper", [&](std::size_t i, int k) { return tool_part(i, k, 1); });
  with_error_of("only the tool target along n", [&](std::size_t i, int k) { return tool_part(i, k, 2); });
  for (const auto& [role, joint] : std::vector<std::pair<calib::PoseRole, arm::Joint>>{
           {calib::PoseRole::kBase, arm::Joint::kBase},
           {calib::PoseRole::kSweep, arm::Joint::kShoulder},
           {calib::PoseRole::kSweep, arm::Joint::kElbow},
           {calib::PoseRole::kSweep, arm::Joint::kWrist}}) {
    const std::string phase = calib::PhaseName(role, joint);
    with_error_of("only the " + phase, [&, role = role, joint = joint](std::size_t i, int k) -> common::Vector3 {
      const calib::PoseObservation& pose = data.poses[i];
      const bool in = pose.role == role && (role == calib::PoseRole::kBase || pose.swept == joint);
      return in ? error_of(i, k) : common::Vector3::Zero();
    });
  }
  // The true arm's errors need only its maps: no TCP poses.
  s.with_truth = calib::CompareWithTruth(calib::EstimateCalibration(true_data, nominal, g_estimator).calibration, truth_arm,
                                         true_X_CB, {});
  s.with_truth_and_noise = calib::CompareWithTruth(calib::EstimateCalibration(noisy_data, nominal, g_estimator).calibration,
                                                   truth_arm, true_X_CB, {});
  return s;
}

Row Run(const Variant& variant, bool ideal_servos) {
  sim::Scene scene = variant.scene;
  scene.seed += g_seed_shift;
  ApplySceneOptions(scene);
  studies::SetServoPlay(scene, ideal_servos ? 0.0 : 4.0, ideal_servos ? 0.0 : 0.3);
  if (g_predicted_visibility) {
    g_procedure.arm_shape = arm::MakeArmShape(scene.arm.shape, arm::Al5dPreset());
  }
  Row row;
  row.scene = variant.name;
  const auto start = std::chrono::steady_clock::now();
  sim::Simulation simulation(scene);
  const bool study_truth = g_truth && ideal_servos;
  std::vector<sim::SimTruth> truths;
  targets::TargetFinderConfig finder_config;
  finder_config.centroid.local_background = g_local_background;
  finder_config.centroid.two_surface_background = g_two_surface;
  calib::FindTargetsFn find = studies::SimulatedTargetFinder(simulation, arm::Al5dPreset(), finder_config);
  if (g_trace != nullptr && ideal_servos) {
    std::fprintf(g_trace, "===== %s plan, %s scene, seed shift %d\n", calib::PlanName(g_procedure.plan).c_str(),
                 variant.name.c_str(), static_cast<int>(g_seed_shift));
    find = [&simulation, inner = find, capture = 0](const tof::Frame& frame,
                                                    const std::optional<std::vector<common::Vector3>>& predicted) mutable {
      const calib::FoundPositions found = inner(frame, predicted);
      TraceCapture(simulation, frame, found, capture++);
      return found;
    };
  }
  if (study_truth) {
    find = [&simulation, &truths, inner = find](const tof::Frame& frame,
                                                const std::optional<std::vector<common::Vector3>>& predicted) {
      truths.push_back(simulation.Truth());
      return inner(frame, predicted);
    };
  }
  const calib::CalibrationRun run =
      calib::Calibrate(simulation.controller(), simulation.camera(), arm::Al5dPreset(), find, g_procedure, g_estimator);
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.accepted = run.estimate.accepted;
  if (!row.accepted) row.refusal = run.estimate.refusals.front();
  row.validation_rms_mm = run.estimate.calibration.validation_rms_mm;
  row.procedure = run.procedure;
  row.errors = studies::EvaluateInSimulation(simulation, run.estimate.calibration, 100, 7);
  if (!ideal_servos) {
    row.straight_errors =
        studies::EvaluateInSimulation(simulation, run.estimate.calibration, 100, 7, /*calibrated_side=*/false);
  }
  if (study_truth) {
    row.truth = StudyTruth(run.procedure.data, truths, scene.arm.model, simulation.Truth().X_CB(), scene.seed);
  }
  return row;
}

// The real-hardware time of the first row's calibration by the timing model, per phase.
void PrintTiming(const Row& r) {
  std::printf("\nreal-hardware time by the timing model (%s scene): %.1f s, %d moves, %d captures "
              "(bar 60 s: %.2f); simulated clock %.1f s\n",
              r.scene.c_str(), r.procedure.real_hardware_s, r.procedure.moves, r.procedure.captures,
              r.procedure.real_hardware_s / 60.0, r.procedure.controller_time_s);
  for (const calib::PhaseTiming& p : r.procedure.phases) {
    std::printf("  %-15s %2d poses %3d moves %5.1f s, settle %5.1f s, %4d frames %5.1f s: %5.1f s\n",
                p.name.c_str(), p.poses, p.moves, p.move_s, p.settle_s, p.frames, p.capture_s, p.total_s());
  }
}

// The worst figures of a plan's rows.
struct Worst {
  double tcp_rms = 0, tcp_max = 0, gain = 0, offset = 0, real_tcp_rms = 0, real_hw = 0, wall = 0;
  int captures = 0, refused = 0;
};

Worst WorstOf(const std::vector<Row>& ideal, const std::vector<Row>& real) {
  Worst w;
  for (const Row& r : ideal) {
    w.tcp_rms = std::max(w.tcp_rms, r.errors.tcp_rms_mm);
    w.tcp_max = std::max(w.tcp_max, r.errors.tcp_max_mm);
    w.gain = std::max(w.gain, r.errors.worst_gain_error_percent());
    w.offset = std::max(w.offset, r.errors.worst_offset_error_deg());
  }
  for (const auto* rows : {&ideal, &real}) {
    for (const Row& r : *rows) {
      w.real_hw = std::max(w.real_hw, r.procedure.real_hardware_s);
      w.wall = std::max(w.wall, r.wall_s);
      w.captures = std::max(w.captures, r.procedure.captures);
      w.refused += !r.accepted;
    }
  }
  for (const Row& r : real) w.real_tcp_rms = std::max(w.real_tcp_rms, r.errors.tcp_rms_mm);
  return w;
}

// Both plans' worst figures side by side, with their bars and the ratio designed / paper.
void PrintSideBySide(const Worst& paper, const Worst& designed) {
  std::printf("\nboth plans, worst over the scenes (ratio designed / paper; bar: issue #16)\n");
  std::printf("%-44s %10s %10s %8s %8s\n", "figure", "paper", "designed", "ratio", "bar");
  auto line = [](const char* name, double p, double d, double bar) {
    std::printf("%-44s %10.3f %10.3f %8.2f %8.3g  %s\n", name, p, d, p > 0 ? d / p : 0.0, bar,
                d <= bar ? "designed meets it" : "designed misses it");
  };
  line("TCP rms, ideal servos (mm)", paper.tcp_rms, designed.tcp_rms, 0.6);
  line("TCP max, ideal servos (mm)", paper.tcp_max, designed.tcp_max, 1.2);
  line("gain error, ideal servos (% worst)", paper.gain, designed.gain, 0.2);
  line("offset error, ideal servos (deg worst)", paper.offset, designed.offset, 0.1);
  line("TCP rms, deadband+backlash, calibrated side", paper.real_tcp_rms, designed.real_tcp_rms, 1.5);
  line("real-hardware time by the model (s)", paper.real_hw, designed.real_hw, 60);
  line("wall time in the simulator (s)", paper.wall, designed.wall, 30);
  std::printf("%-44s %10d %10d %8.2f\n", "captures (most of a run)", paper.captures, designed.captures,
              paper.captures > 0 ? static_cast<double>(designed.captures) / paper.captures : 0.0);
  std::printf("%-44s %10d %10d\n", "runs refused", paper.refused, designed.refused);
}

void PrintTruth(const TruthStudy& t) {
  std::printf("    truth: measured - true centre (fit poses), mm: along the ray mean / rms (reported 1 sigma), across rms (1 sigma):");
  const char* names[] = {"shoulder", "elbow", "wrist", "tool"};
  for (int k = 0; k < arm::kTargetCount; ++k) {
    if (t.count[k] == 0) continue;
    std::printf(" %s %+.3f / %.3f (%.3f), %.3f (%.3f);", names[k], t.along_mean[k], t.along_rms[k], t.sigma_along[k],
                t.across_rms[k], t.sigma_across[k]);
  }
  std::printf("\n    truth: true discs against the true model's FK rms %.4f mm, max %.4f; wrist sweep's lever angle errors "
              "as a wrist gain / offset: tool-wrist %+.3f %% / %+.3f deg, wrist-elbow %+.3f %% / %+.3f deg\n",
              t.model_rms_mm, t.model_max_mm, t.tool_lever_gain_percent, t.tool_lever_offset_deg,
              t.forearm_lever_gain_percent, t.forearm_lever_offset_deg);
  auto maps = [](const char* what, const calib::CalibrationErrors& e) {
    std::printf("    %s: gain %% [%+.3f %+.3f %+.3f %+.3f]  offset deg [%+.3f %+.3f %+.3f %+.3f]\n", what,
                e.gain_error_percent[0], e.gain_error_percent[1], e.gain_error_percent[2], e.gain_error_percent[3],
                e.offset_error_deg[0], e.offset_error_deg[1], e.offset_error_deg[2], e.offset_error_deg[3]);
  };
  maps("estimated from the true centres         ", t.with_truth);
  maps("from the true centres + reported noise  ", t.with_truth_and_noise);
  for (std::size_t i = 0; i < t.parts.size(); ++i) {
    maps(("true centres, measured errors " + t.parts[i]).c_str(), t.with_part[i]);
  }
}

void PrintTable(const char* title, const std::vector<Row>& rows, double bar_rms, double bar_max,
                bool check_maps) {
  std::printf("\n%s\n", title);
  std::printf("%-26s %-8s %9s %9s %10s %11s %9s %8s %8s\n", "scene", "result", "TCP rms", "TCP max",
              "gain err", "offset err", "base err", "wall", "real hw");
  std::printf("%-26s %-8s %9s %9s %10s %11s %9s %8s %8s\n", "", "", "mm", "mm", "% worst", "deg worst",
              "mm", "s", "s");
  double worst_rms = 0, worst_max = 0, worst_gain = 0, worst_offset = 0, worst_wall = 0, worst_real = 0;
  for (const Row& r : rows) {
    std::printf("%-26s %-8s %9.3f %9.3f %10.3f %11.3f %9.3f %8.2f %8.1f\n", r.scene.c_str(),
                r.accepted ? "accepted" : "REFUSED", r.errors.tcp_rms_mm, r.errors.tcp_max_mm,
                r.errors.worst_gain_error_percent(), r.errors.worst_offset_error_deg(),
                r.errors.base_point_error_mm, r.wall_s, r.procedure.real_hardware_s);
    if (g_predicted_visibility) {
      std::printf("    targets left out as predicted partly hidden: %zu", r.procedure.predicted_hidden.size());
      for (const std::string& h : r.procedure.predicted_hidden) std::printf("; %s", h.c_str());
      std::printf("\n");
    }
    if (r.straight_errors.poses > 0) {
      std::printf("    moved straight to each pose instead (the backlash shows): TCP rms %.3f mm, max %.3f mm\n",
                  r.straight_errors.tcp_rms_mm, r.straight_errors.tcp_max_mm);
    }
    std::printf("    per joint (base, shoulder, elbow, wrist): gain %% [%+.3f %+.3f %+.3f %+.3f]  offset deg [%+.3f %+.3f %+.3f %+.3f]  base axis %.3f deg  validation rms %.3f mm  centre %.0f us\n",
                r.errors.gain_error_percent[0], r.errors.gain_error_percent[1], r.errors.gain_error_percent[2],
                r.errors.gain_error_percent[3], r.errors.offset_error_deg[0], r.errors.offset_error_deg[1],
                r.errors.offset_error_deg[2], r.errors.offset_error_deg[3], r.errors.base_axis_error_deg,
                r.validation_rms_mm, r.procedure.base_centre_us);
    if (!r.accepted) std::printf("    refused: %s\n", r.refusal.c_str());
    if (r.truth.done) PrintTruth(r.truth);
    worst_rms = std::max(worst_rms, r.errors.tcp_rms_mm);
    worst_max = std::max(worst_max, r.errors.tcp_max_mm);
    worst_gain = std::max(worst_gain, r.errors.worst_gain_error_percent());
    worst_offset = std::max(worst_offset, r.errors.worst_offset_error_deg());
    worst_wall = std::max(worst_wall, r.wall_s);
    worst_real = std::max(worst_real, r.procedure.real_hardware_s);
  }
  std::printf("worst / bar:  TCP rms %.3f / %.1f mm = %.2f", worst_rms, bar_rms, worst_rms / bar_rms);
  if (bar_max > 0) std::printf(",  TCP max %.3f / %.1f mm = %.2f", worst_max, bar_max, worst_max / bar_max);
  if (check_maps) {
    std::printf(",  gain %.3f / 0.2 %% = %.2f,  offset %.3f / 0.1 deg = %.2f", worst_gain,
                worst_gain / 0.2, worst_offset, worst_offset / 0.1);
  }
  std::printf(",  real hardware %.1f / 60 s = %.2f,  wall %.2f / 30 s = %.2f\n", worst_real, worst_real / 60.0,
              worst_wall, worst_wall / 30.0);
}

// The quantities SeedScatter compares, of one calibration: each kinematic joint's gain and
// offset, then the base point's x, y, z (mm).
constexpr int kScatterQuantities = 2 * arm::kKinematicJointCount + 3;
std::array<double, kScatterQuantities> ScatterQuantities(const calib::Calibration& c) {
  std::array<double, kScatterQuantities> q{};
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    q[2 * j] = c.arm.servos[j].gain_deg_per_us;
    q[2 * j + 1] = c.arm.servos[j].offset_deg;
  }
  for (int i = 0; i < 3; ++i) q[2 * arm::kKinematicJointCount + i] = c.X_CB.translation()[i] * 1e3;
  return q;
}

// The sample standard deviation (n − 1) of `x`.
double SampleStd(const std::vector<double>& x) {
  double mean = 0, s2 = 0;
  for (const double v : x) mean += v / x.size();
  for (const double v : x) s2 += (v - mean) * (v - mean) / (x.size() - 1);
  return std::sqrt(s2);
}

std::string QuantityName(int q) {
  const char* joints[] = {"base", "shoulder", "elbow", "wrist"};
  if (q < 2 * arm::kKinematicJointCount) return std::string(joints[q / 2]) + (q % 2 == 0 ? " gain deg/us" : " offset deg");
  return std::string("base point ") + "xyz"[q - 2 * arm::kKinematicJointCount] + " mm";
}

// The estimator's own response to the noise the targets report (--monte-carlo N): `draws`
// copies of one calibration's data, each target moved by a draw of its reported covariance,
// the targets of one capture sharing one range offset along their rays (the common-mode
// variance; each covariance holds its share), each estimated again in full. Their scatter is
// what the reported 1σ should be if the noise model holds, free of the linearisation and of
// the seeds' sampling, so it tells a wrong propagation from an unlucky set of seeds.
std::vector<std::array<double, kScatterQuantities>> ModelledNoiseDraws(const calib::CalibrationData& data, int draws) {
  std::mt19937_64 rng(20261225);
  std::normal_distribution<double> normal;
  std::vector<std::array<double, kScatterQuantities>> out;
  for (int d = 0; d < draws; ++d) {
    calib::CalibrationData perturbed = data;
    for (calib::PoseObservation& pose : perturbed.poses) {
      const double common = std::sqrt(pose.common_mode_range_variance) * normal(rng);
      for (int k = 0; k < arm::kTargetCount; ++k) {
        if (!pose.p_CT[k] || !pose.covariance_CT[k]) continue;
        const common::Vector3 ray = pose.p_CT[k]->normalized();
        const Eigen::SelfAdjointEigenSolver<common::Matrix3> own(
            *pose.covariance_CT[k] - pose.common_mode_range_variance * ray * ray.transpose());
        const common::Vector3 z(normal(rng), normal(rng), normal(rng));
        *pose.p_CT[k] += own.eigenvectors() * own.eigenvalues().cwiseMax(0).cwiseSqrt().cwiseProduct(z) + common * ray;
      }
    }
    out.push_back(ScatterQuantities(calib::EstimateCalibration(perturbed, arm::Al5dPreset(), g_estimator).calibration));
  }
  return out;
}

// Item 7 of issue #16: the 1σ the calibration reports against the scatter of the estimates
// over `seeds` sensor-noise seeds of the default scene (ideal servos): for each calibrated
// gain and offset (the base offset is the gauge) and the base point, the standard deviation
// of the estimates over the seeds and the RMS of the reported 1σ, and their ratio. Twice
// from the same runs: the 1σ the calibration reports (the targets' measured 1σ propagated),
// and those the same data give without the targets' 1σ (the covariance scaled by the
// residuals' variance, what the calibration reported before).
int SeedScatter(int seeds, int monte_carlo) {
  const Variant v = studies::BenchScenes().front();
  constexpr int kQuantities = kScatterQuantities;
  // [0]: as reported; [1]: from the same data without the targets' 1σ.
  std::vector<std::vector<double>> values(kQuantities), sigmas[2];
  sigmas[0].resize(kQuantities);
  sigmas[1].resize(kQuantities);
  double variance_factor = 0;
  std::string source;
  std::vector<calib::CalibrationData> datas;
  std::set<double> centres, integration_ms;
  std::vector<std::array<double, kScatterQuantities>> draws;  // --monte-carlo, of the first seed
  for (int seed = 1; seed <= seeds; ++seed) {
    sim::Scene scene = v.scene;
    scene.seed = static_cast<std::uint64_t>(seed) + g_seed_shift;
    ApplySceneOptions(scene);
    studies::SetServoPlay(scene, 0, 0);
    sim::Simulation simulation(scene);
    const calib::CalibrationRun run = studies::CalibrateInSimulation(simulation, arm::Al5dPreset(), g_procedure, g_estimator);
    calib::CalibrationData without_sigma = run.procedure.data;
    for (calib::PoseObservation& pose : without_sigma.poses) pose.covariance_CT = {};
    const calib::Calibration scaled = calib::EstimateCalibration(without_sigma, arm::Al5dPreset(), g_estimator).calibration;
    const calib::Calibration& c = run.estimate.calibration;
    for (int k = 0; k < 2; ++k) {
      const calib::Calibration& e = k == 0 ? c : scaled;
      for (int j = 0; j < arm::kKinematicJointCount; ++j) {
        sigmas[k][2 * j].push_back(e.servos[j].gain_sigma_deg_per_us);
        sigmas[k][2 * j + 1].push_back(e.servos[j].offset_sigma_deg);
      }
      for (int i = 0; i < 3; ++i) sigmas[k][2 * arm::kKinematicJointCount + i].push_back(e.X_CB_translation_sigma_mm[i]);
    }
    const auto q = ScatterQuantities(c);
    for (int k = 0; k < kQuantities; ++k) values[k].push_back(q[k]);
    variance_factor += c.refinement.variance_factor / seeds;
    source = c.refinement.sigma_source;
    if (seed == 1 && monte_carlo > 0) draws = ModelledNoiseDraws(run.procedure.data, monte_carlo);
    datas.push_back(run.procedure.data);
    centres.insert(run.procedure.base_centre_us);
    integration_ms.insert(run.procedure.min_integration_time_ms);
    integration_ms.insert(run.procedure.max_integration_time_ms);
    std::fprintf(stderr, "seed %d: %s\n", seed, run.estimate.accepted ? "accepted" : "REFUSED");
  }
  std::printf("reported 1 sigma against the scatter over %d seeds (default scene, ideal servos; bar: within 1.5x)\n",
              seeds);
  std::printf("%-22s %14s %14s %8s %16s %8s\n", "quantity", "scatter (std)", "reported (rms)", "ratio",
              "residual-scaled", "ratio");
  double worst[2] = {1, 1};
  for (int q = 0; q < kQuantities; ++q) {
    const std::string name = QuantityName(q);
    const double scatter = SampleStd(values[q]);
    if (q == 1) {  // the base offset: held (the gauge), not estimated
      std::printf("%-22s %14.3g %14s\n", name.c_str(), scatter, "(gauge)");
      continue;
    }
    double reported[2], ratio[2];
    for (int k = 0; k < 2; ++k) {
      double r2 = 0;
      for (double x : sigmas[k][q]) r2 += x * x / seeds;
      reported[k] = std::sqrt(r2);
      ratio[k] = reported[k] > 0 ? scatter / reported[k] : 0;
      if (ratio[k] > 0) worst[k] = std::max(worst[k], std::max(ratio[k], 1 / ratio[k]));
    }
    std::printf("%-22s %14.3g %14.3g %8.2f %16.3g %8.2f\n", name.c_str(), scatter, reported[0], ratio[0],
                reported[1], ratio[1]);
  }
  std::printf("worst factor between scatter and reported 1 sigma: %.2f (bar 1.5: %s); residual-scaled: %.2f\n",
              worst[0], worst[0] <= 1.5 ? "met" : "not met", worst[1]);
  if (!draws.empty()) {
    // The first seed's reported 1σ against its data estimated again under draws of the noise
    // the targets report (ModelledNoiseDraws).
    std::printf("the first seed (%d) again under %zu draws of the targets' reported noise:\n",
                1 + static_cast<int>(g_seed_shift), draws.size());
    std::printf("%-22s %14s %14s %8s\n", "quantity", "draws (std)", "reported", "ratio");
    double worst_draws = 1;
    for (int q = 0; q < kQuantities; ++q) {
      if (q == 1) continue;  // the gauge
      std::vector<double> column;
      for (const auto& d : draws) column.push_back(d[q]);
      const double scatter = SampleStd(column), reported = sigmas[0][q].front();
      const double ratio = reported > 0 ? scatter / reported : 0;
      if (ratio > 0) worst_draws = std::max(worst_draws, std::max(ratio, 1 / ratio));
      std::printf("%-22s %14.3g %14.3g %8.2f\n", QuantityName(q).c_str(), scatter, reported, ratio);
    }
    std::printf("worst factor between the draws' scatter and the reported 1 sigma: %.2f\n", worst_draws);
  }
  // The targets themselves: each fit pose's target positions over the seeds against their
  // reported 1σ, along the view ray and across it (RMS over poses and targets); only when every
  // seed ran the same plan (the probe centres it by the seed's measurements).
  if (centres.size() > 1) {
    std::printf("plan centres over the seeds:");
    for (const double c : centres) std::printf(" %.0f", c);
    std::printf(" us (not one plan: the targets' own scatter not compared)\n");
  } else {
    double scatter2[2] = {}, reported2[2] = {};
    int n = 0;
    for (std::size_t i = 0; i < datas.front().poses.size(); ++i) {
      for (int k = 0; k < arm::kTargetCount; ++k) {
        std::vector<common::Vector3> p;
        common::Matrix3 cov = common::Matrix3::Zero();
        for (const calib::CalibrationData& d : datas) {
          if (i >= d.poses.size() || !d.poses[i].p_CT[k] || !d.poses[i].covariance_CT[k]) continue;
          p.push_back(*d.poses[i].p_CT[k]);
          cov += *d.poses[i].covariance_CT[k];
        }
        if (static_cast<int>(p.size()) != seeds) continue;
        cov /= seeds;
        common::Vector3 mean = common::Vector3::Zero();
        for (const auto& x : p) mean += x / seeds;
        const common::Vector3 ray = mean.normalized();
        common::Matrix3 s2 = common::Matrix3::Zero();
        for (const auto& x : p) s2 += (x - mean) * (x - mean).transpose() / (seeds - 1);
        const common::Matrix3 across = common::Matrix3::Identity() - ray * ray.transpose();
        scatter2[0] += ray.dot(s2 * ray);
        reported2[0] += ray.dot(cov * ray);
        scatter2[1] += (across * s2 * across).trace() / 2;
        reported2[1] += (across * cov * across).trace() / 2;
        ++n;
      }
    }
    // Two targets of one capture: the covariance of their along-ray errors over the seeds
    // against the common-mode range variance the calibration assumes between them.
    double cross_scatter = 0, cross_reported = 0, diff_scatter = 0, diff_reported = 0;
    int pairs = 0;
    for (std::size_t i = 0; i < datas.front().poses.size(); ++i) {
      for (int k = 0; k < arm::kTargetCount; ++k) {
        for (int l = k + 1; l < arm::kTargetCount; ++l) {
          // The pose in every seed, with both targets and their covariances.
          std::vector<const calib::PoseObservation*> both;
          for (const calib::CalibrationData& d : datas) {
            if (i < d.poses.size() && d.poses[i].p_CT[k] && d.poses[i].p_CT[l] && d.poses[i].covariance_CT[k] &&
                d.poses[i].covariance_CT[l]) {
              both.push_back(&d.poses[i]);
            }
          }
          if (static_cast<int>(both.size()) != seeds) continue;
          common::Vector3 mean_k = common::Vector3::Zero(), mean_l = common::Vector3::Zero();
          for (const calib::PoseObservation* p : both) {
            mean_k += *p->p_CT[k] / seeds;
            mean_l += *p->p_CT[l] / seeds;
          }
          const common::Vector3 ray_k = mean_k.normalized(), ray_l = mean_l.normalized();
          std::vector<std::array<double, 2>> e;
          double v = 0, var_k = 0, var_l = 0;
          for (const calib::PoseObservation* p : both) {
            e.push_back({ray_k.dot(*p->p_CT[k] - mean_k), ray_l.dot(*p->p_CT[l] - mean_l)});
            v += p->common_mode_range_variance / seeds;
            var_k += ray_k.dot(*p->covariance_CT[k] * ray_k) / seeds;
            var_l += ray_l.dot(*p->covariance_CT[l] * ray_l) / seeds;
          }
          double c = 0, dd = 0;
          for (const auto& x : e) {
            c += x[0] * x[1] / (seeds - 1);
            dd += (x[0] - x[1]) * (x[0] - x[1]) / (seeds - 1);
          }
          cross_scatter += c;
          cross_reported += v * ray_k.dot(ray_l);
          diff_scatter += dd;
          diff_reported += var_k + var_l - 2 * v * ray_k.dot(ray_l);
          ++pairs;
        }
      }
    }
    if (pairs > 0) {
      std::printf("target pairs of one capture (%d): along-ray covariance scatter %.3g mm2, assumed %.3g mm2; "
                  "their difference's 1 sigma scatter %.3g mm, reported %.3g mm\n", pairs, 1e6 * cross_scatter / pairs,
                  1e6 * cross_reported / pairs, 1e3 * std::sqrt(diff_scatter / pairs),
                  1e3 * std::sqrt(std::max(0.0, diff_reported) / pairs));
    }
    std::printf("targets (%d pose-targets): scatter / reported 1 sigma along the ray %.2f (%.3g / %.3g mm), "
                "across %.2f (%.3g / %.3g mm)\n", n, std::sqrt(scatter2[0] / reported2[0]),
                1e3 * std::sqrt(scatter2[0] / n), 1e3 * std::sqrt(reported2[0] / n),
                std::sqrt(scatter2[1] / reported2[1]), 1e3 * std::sqrt(scatter2[1] / n),
                1e3 * std::sqrt(reported2[1] / n));
    std::printf("plan centres over the seeds:");
    for (const double c : centres) std::printf(" %.0f", c);
    std::printf(" us; integration times:");
    for (const double t : integration_ms) std::printf(" %.2f", t);
    std::printf(" ms\n");
  }
  std::printf("the reported 1 sigma are %s; the fit's variance factor (chi2 / dof with the targets' 1 sigma, "
              "mean over the seeds) %.2f\n", source.c_str(), variance_factor);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int seeds = 0, monte_carlo = 0;
  std::vector<calib::PlanKind> plans = {calib::PlanKind::kPaper, calib::PlanKind::kDesigned};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--quick") {
      quick = true;
    } else if (a == "--seed" && has_value) {
      g_seed_shift = static_cast<std::uint64_t>(std::max(0, std::atoi(argv[++i])));
    } else if (a == "--no-probe") {
      g_procedure.probe_offsets_us.clear();
    } else if (a == "--weighting" && has_value && calib::WeightingFromName(argv[i + 1])) {
      g_estimator.refinement.weighting = *calib::WeightingFromName(argv[++i]);
    } else if (a == "--bias-floor-mm" && has_value) {
      g_estimator.refinement.bias_floor_mm = std::atof(argv[++i]);
    } else if (a == "--tool-wrist-correlation" && has_value) {
      g_estimator.refinement.tool_wrist_correlation = std::atof(argv[++i]);
    } else if (a == "--base-span-us" && has_value) {
      // Seven base rotation poses evenly over ± the span (the paper plan's; the designed
      // plan's candidates span the same range).
      const double span = std::atof(argv[++i]);
      g_procedure.base_offsets_us.clear();
      for (int k = -3; k <= 3; ++k) g_procedure.base_offsets_us.push_back(span * k / 3.0);
      g_procedure.designed_base_half_span_us = span;
    } else if (a == "--designed-wrist-fraction" && has_value) {
      g_procedure.designed_wrist_fraction = std::atof(argv[++i]);
    } else if (a == "--predicted-visibility") {
      g_predicted_visibility = true;
    } else if (a == "--supersampling" && has_value) {
      g_supersampling = std::atoi(argv[++i]);
      if (g_supersampling < 1 || g_supersampling > 16) {
        std::fprintf(stderr, "calibration_bench: --supersampling must be a whole number in [1, 16], got '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--edge-supersampling" && has_value) {
      g_edge_supersampling = std::atoi(argv[++i]);
      if (g_edge_supersampling < 0 || g_edge_supersampling > 32) {
        std::fprintf(stderr, "calibration_bench: --edge-supersampling must be 0 (off) or a whole number up to 32, got '%s'\n",
                     argv[i]);
        return 2;
      }
    } else if (a == "--background-albedo" && has_value) {
      g_background_albedo = std::atof(argv[++i]);
      if (!(g_background_albedo >= 0 && g_background_albedo <= 1)) {
        std::fprintf(stderr, "calibration_bench: --background-albedo must be in [0, 1], got '%s'\n", argv[i]);
        return 2;
      }
    } else if ((a == "--wall-albedo" || a == "--table-albedo") && has_value) {
      const double albedo = std::atof(argv[++i]);
      if (!(albedo >= 0 && albedo <= 1)) {
        std::fprintf(stderr, "calibration_bench: %s must be in [0, 1], got '%s'\n", a.c_str(), argv[i]);
        return 2;
      }
      (a == "--wall-albedo" ? g_wall_albedo : g_table_albedo) = albedo;
    } else if (a == "--local-background") {
      g_local_background = true;
    } else if (a == "--one-background") {
      g_two_surface = false;
    } else if (a == "--trace" && has_value) {
      g_trace = std::fopen(argv[++i], "w");
      if (g_trace == nullptr) {
        std::fprintf(stderr, "calibration_bench: cannot write the trace to '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--truth") {
      g_truth = true;
    } else if (a == "--fixed-exposure") {
      g_procedure.choose_integration_time = false;
    } else if (a == "--seeds" && has_value) {
      seeds = std::max(2, std::atoi(argv[++i]));
    } else if (a == "--monte-carlo" && has_value) {
      monte_carlo = std::max(2, std::atoi(argv[++i]));
    } else if (a == "--plan" && has_value && calib::PlanFromName(argv[i + 1])) {
      plans = {*calib::PlanFromName(argv[++i])};
    } else if (a == "--frames" && has_value) {
      g_procedure.frames_per_capture = std::atoi(argv[++i]);
      g_procedure.min_frames_per_capture = std::min(g_procedure.min_frames_per_capture, g_procedure.frames_per_capture);
    } else if (a == "--designed-frames" && has_value) {
      g_procedure.designed_frames_per_capture = std::atoi(argv[++i]);
    } else if (a == "--designed-poses" && has_value) {
      g_procedure.designed_max_fit_poses = std::atoi(argv[++i]);
    } else if (a == "--min-frames" && has_value) {
      g_procedure.min_frames_per_capture = std::atoi(argv[++i]);
    } else if (a == "--settle-s" && has_value) {
      g_procedure.settle_s = std::atof(argv[++i]);
    } else if (a == "--centre-step-us" && has_value) {
      g_procedure.centre_step_us = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: calibration_bench [--quick] [--truth] [--weighting isotropic|covariance] [--bias-floor-mm S] [--tool-wrist-correlation R] [--seed N] [--seeds N] [--monte-carlo N] [--no-probe] [--fixed-exposure] [--plan paper|designed] [--min-frames N] "
                           "[--settle-s S] [--centre-step-us S] [--frames N] [--designed-poses N] [--designed-frames N] "
                           "[--base-span-us N] [--designed-wrist-fraction F] [--predicted-visibility] [--supersampling N] [--edge-supersampling M] [--background-albedo A] [--wall-albedo A] [--table-albedo A] [--local-background] [--one-background] [--trace FILE]\n");
      return 2;
    }
  }
  try {
    g_procedure.Validate();
    g_estimator.Validate();
    if (g_edge_supersampling >= 0) {  // against the supersampling every scene will have
      for (const Variant& v : studies::BenchScenes()) {
        sim::SensorConfig sensor = v.scene.camera.sensor;
        if (g_supersampling > 0) sensor.supersampling = g_supersampling;
        sensor.edge_supersampling = g_edge_supersampling;
        sensor.Validate();
      }
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "calibration_bench: %s\n", e.what());
    return 2;
  }
  if (seeds > 0 && g_local_background) {
    std::fprintf(stderr, "calibration_bench: --local-background applies to the scene runs, not to --seeds\n");
    return 2;
  }
  if (seeds > 0) {
    int rc = 0;
    for (const calib::PlanKind plan : plans) {
      g_procedure.plan = plan;
      std::printf("%s plan: ", calib::PlanName(plan).c_str());
      rc = std::max(rc, SeedScatter(seeds, monte_carlo));
    }
    return rc;
  }
  std::vector<Variant> scenes = studies::BenchScenes();
  if (quick) scenes.resize(1);
  std::printf("calibration accuracy bar: gains perturbed up to +-8%%, offsets up to +-8 deg; "
              "TCP error over 100 random reachable poses per scene (seed 7); sensor-noise seeds shifted by %d; "
              "supersampling %s, edge refinement %s\n",
              static_cast<int>(g_seed_shift),
              g_supersampling > 0 ? (std::to_string(g_supersampling) + " x " + std::to_string(g_supersampling)).c_str()
                                  : "the scenes' own",
              g_edge_supersampling > 0
                  ? (std::to_string(g_edge_supersampling) + " x " + std::to_string(g_edge_supersampling)).c_str()
                  : g_edge_supersampling == 0 ? "off" : "the scenes' own");
  if (g_background_albedo >= 0) std::printf("table, wall and arm of albedo %.3f\n", g_background_albedo);
  if (g_wall_albedo >= 0) std::printf("wall of albedo %.3f\n", g_wall_albedo);
  if (g_table_albedo >= 0) std::printf("table of albedo %.3f\n", g_table_albedo);
  if (g_local_background) std::printf("the finder's centroid with the local background (CentroidConfig::local_background)\n");
  if (!g_two_surface) std::printf("the finder's centroid with one background level for the rim (CentroidConfig::two_surface_background off)\n");
  bool all = true;
  std::vector<Worst> worst;
  for (const calib::PlanKind plan : plans) {
    g_procedure.plan = plan;
    const std::string name = calib::PlanName(plan);
    std::vector<Row> ideal, real;
    for (const Variant& v : scenes) {
      ideal.push_back(Run(v, true));
      std::fprintf(stderr, "%s plan, %s (ideal servos): %.1f s\n", name.c_str(), v.name.c_str(), ideal.back().wall_s);
    }
    for (const Variant& v : scenes) {
      real.push_back(Run(v, false));
      std::fprintf(stderr, "%s plan, %s (deadband, backlash): %.1f s\n", name.c_str(), v.name.c_str(),
                   real.back().wall_s);
    }
    std::printf("\n===== %s plan =====\n", name.c_str());
    PrintTiming(ideal.front());
    PrintTable("servos without deadband or backlash (bars: TCP 0.6 mm rms, 1.2 mm max, gain 0.2 %, offset 0.1 deg)",
               ideal, 0.6, 1.2, true);
    PrintTable("deadband 4 us and backlash 0.3 deg on every servo, moves from the calibrated side "
               "(bar: TCP 1.5 mm rms)", real, 1.5, 0, false);
    for (const auto* rows : {&ideal, &real}) {
      for (const Row& r : *rows) all = all && r.accepted;
    }
    worst.push_back(WorstOf(ideal, real));
  }
  if (worst.size() == 2) PrintSideBySide(worst[0], worst[1]);
  return all ? 0 : 1;
}
