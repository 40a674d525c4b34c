// Issue #20's figures: the markerless calibration (the arm's shape fitted to the procedure's
// point clouds, tofarm/markerless) beside the disc-based one, on the default, oblique-45° and
// 1.3 m scenes of the calibration bench (tofarm/studies/bench_scenes.h), with ideal servos and
// with 4 µs deadband and 0.3° backlash. The markerless scene is the same cell with the arm's
// discs removed and its links built from the AL5D's shape (arm.discs: false, arm.shape: al5d);
// the fit's model is that shape with every part's half extents changed by a seeded ±1–2 mm
// and its centre moved by up to ±1 mm, so the fit never sees its own geometry. Its prior X_CB
// is the truth moved 20 mm and tilted 2°, and turned 40° about the base axis (the fit's
// coarse search finds the turn). Both calibrations are evaluated against the simulator's
// truth on the same 100 held-out poses (studies::EvaluateInSimulation).
//
//   markerless_study [--quick] [--frames N] [--no-discs] [--arm-discs] [--integration-ms T]
//   --quick: the default scene, ideal servos only; --frames: frames averaged a pose (5);
//   --no-discs: skip the disc-based baseline; --arm-discs: the markerless run's arm keeps its discs
//   (retro-reflective: saturated at 15 ms) and the disc-based baseline runs on that same scene
//   (AL5D shape, discs, the integration time below, which it lowers itself until no disc pixel
//   saturates): both modes on one arm; --disc-mask-mm M: the fit leaves out the points within M mm
//   of where the arm puts its discs (ArmFitConfig::disc_mask_mm; 0: none); --only NAME: that bench
//   scene only ("default", "oblique 45deg", "at 1.3 m", ...); --coarse-gate-mm G: the coarse yaw
//   search's truncation (ArmFitConfig::coarse_gate_mm, 80; 0: the first round's gate); --integration-ms: the camera's time (15 ms: the arm's
//   dark paper needs light; the discs' 0.5 ms leaves it in the noise). The real-hardware time
//   takes a frame as four integrations (frame rate min(30, 1 / (4 t)) Hz: an assumption).
//   Options of the fit: --points N (a pose's points a round, 400), --size-prior-mm S (estimate the
//   parts' sizes, 0: held), --edge-step-mm D (leave out pixels behind a nearer neighbour, 0: none),
//   --huber-mm H, --gates-mm G1,G2,.. (the rounds' gates), --designed (the designed plan),
//   --outline-px P (leave out the pixels that see the posed model's outline within P px, 0: none),
//   --outline-not-hand (not the hand's), --outline-behind-mm B (leave such a point out only when it
//   lies B mm behind the model's hit along its ray), --shape-seed N (the mismatched shape's seed, 20),
//   --ray-step-mm D / --ray-behind-mm B (fit the mixed pixels by their rays: the points behind a
//   neighbour by D mm / B mm beyond the model's hit or off it; ArmFitConfig::ray_*, 0: none),
//   --ray-footprint-px P (the ray's tolerance, 0.5 px), --ray-weight W (1).
//   Checks of where the error comes from: --exact-shape (the fit's model is the simulated shape),
//   --exact-hand (the same for the hand's parts only),
//   --exact-prior, --no-mixed (one ray a pixel: no mixed pixels), --no-noise, --diagnose (per
//   link: the fit clouds' residuals under the truth with the true and the fit's shape, and under
//   the fit).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <array>
#include <random>
#include <string>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/calib/evaluation.h"
#include "tofarm/common/units.h"
#include "tofarm/markerless/markerless_calibration.h"
#include "tofarm/studies/bench_scenes.h"
#include "tofarm/studies/simulated_calibration.h"

namespace {

using namespace tofarm;
using common::RigidTransform;
using common::Vector3;

struct Options {
  bool quick = false;
  bool discs = true;
  bool arm_discs = false;  ///< the markerless run's arm keeps its discs (both modes on one arm)
  double disc_mask_mm = 0;  ///< ArmFitConfig::disc_mask_mm
  double coarse_gate_mm = markerless::ArmFitConfig{}.coarse_gate_mm;
  std::string only;         ///< run this scene only (its name), both servo settings
  int frames = 5;
  double integration_ms = 15.0;
  int points = 400;  ///< points a pose in each round of the fit
  bool exact_shape = false;  ///< the fit's model is the simulated shape (a check of the fit)
  bool exact_prior = false;  ///< the prior is the true X_CB (a check of the coarse search)
  bool exact_hand = false;   ///< the fit's model is mismatched except the hand's parts (a check)
  double size_prior_mm = markerless::ArmFitConfig{}.size_prior_mm;  ///< 0: the parts' sizes are held
  double edge_step_mm = markerless::MarkerlessConfig{}.edge_step_mm;  ///< 0: silhouette pixels are kept
  bool diagnose = false;  ///< print the clouds' residuals per link under the truth and the fit
  double huber_mm = markerless::ArmFitConfig{}.huber_mm;
  std::vector<double> gates_mm = markerless::ArmFitConfig{}.gates_mm;
  bool designed = false;  ///< the designed plan of poses (calib::PlanKind::kDesigned) instead of the paper's
  bool no_mixed = false;  ///< one ray a pixel: no mixed pixels (a check of the fit)
  bool no_noise = false;  ///< no shot, read or range noise (a check of the fit)
  double outline_px = markerless::ArmFitConfig{}.outline_px;  ///< 0: no model-predicted silhouette mask
  bool outline_not_hand = false;  ///< the outline test spares the hand's points
  int shape_seed = 20;  ///< the seed of the fit's mismatched shape (MismatchedShape)
  double outline_behind_mm = markerless::ArmFitConfig{}.outline_behind_mm;  ///< > 0: one-sided outline test
  // The mixed pixels' ray residual (ArmFitConfig::ray_*).
  double ray_step_mm = markerless::ArmFitConfig{}.ray_step_mm;
  double ray_behind_mm = markerless::ArmFitConfig{}.ray_behind_mm;
  double ray_footprint_px = markerless::ArmFitConfig{}.ray_footprint_px;
  double ray_weight = markerless::ArmFitConfig{}.ray_weight;
};

// The fit clouds' points within 10 mm of `shape` posed by `a` at X_CB, per link: count, mean
// signed distance and RMS (mm), printed on one line.
void PrintLinkResiduals(const char* what, const std::vector<markerless::PoseCloud>& clouds, const arm::ArmModel& a,
                        const arm::ArmShape& shape, const RigidTransform& X_CB, double table_below_base) {
  const RigidTransform X_BC = X_CB.inverse();
  std::array<int, arm::kShapeLinkCount> n{};
  std::array<double, arm::kShapeLinkCount> sum{}, sum2{};
  for (const markerless::PoseCloud& pc : clouds) {
    const arm::JointAngles q = arm::AnglesFromPulses(a, pc.pulses);
    for (const Vector3& p_C : pc.p_C) {
      const Vector3 p_B = X_BC * p_C;
      if (p_B.norm() > 0.5 || p_B.z() < -table_below_base + 0.008) continue;
      int part = -1;
      const double d = markerless::ShapeDistance(shape, a.geometry, q, p_B, &part);
      if (std::abs(d) > 0.010) continue;
      const std::size_t l = static_cast<std::size_t>(shape.parts[static_cast<std::size_t>(part)].link);
      ++n[l], sum[l] += 1e3 * d, sum2[l] += 1e6 * d * d;
    }
  }
  std::printf("%-17s %-6s   %s:", "", "", what);
  const char* names[] = {"base", "turret", "upper arm", "forearm", "hand"};
  for (std::size_t l = 0; l < n.size(); ++l) {
    if (n[l] == 0) continue;
    std::printf(" %s %d pts mean %+.2f rms %.2f;", names[l], n[l], sum[l] / n[l], std::sqrt(sum2[l] / n[l]));
  }
  std::printf("\n");
}

// The fit's model: `shape` with each half extent changed by ±U(1, 2) mm and each centre moved
// by up to ±1 mm per axis (seeded).
arm::ArmShape MismatchedShape(const arm::ArmShape& shape, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> size(0.001, 0.002), shift(-0.001, 0.001), coin(0, 1);
  arm::ArmShape out = shape;
  for (arm::ShapePrimitive& p : out.parts) {
    for (int k = 0; k < 3; ++k) {
      const double d = (coin(rng) < 0.5 ? -1 : 1) * size(rng);
      p.half[k] = std::max(0.0005, p.half[k] + d);
      p.centre[k] += shift(rng);
    }
    if (p.kind == arm::ShapePrimitive::Kind::kCylinder) p.half.y() = p.half.x();
  }
  return out;
}

// Which part of the calibration carries the TCP error: the RMS over 100 random poses (seed 7,
// by the model: the true arm's forward kinematics, no backlash) of the calibration, then of it
// with one part taken from the truth: B (X_CB with the base servo's map: the gauge couples
// them), or one servo's gain and offset. Returns the line.
std::string TcpBreakdown(const calib::Calibration& c, const arm::ArmModel& truth, const RigidTransform& true_X_CB) {
  const std::vector<arm::PulseWidths> pulses =
      calib::RandomPulseVectors(truth, 100, 7, {400, 450, 500, 600}, [](const arm::PulseWidths&) { return true; });
  std::vector<calib::TruthPose> poses;
  for (const arm::PulseWidths& p : pulses) {
    poses.push_back({p, true_X_CB * arm::ForwardKinematics(truth.geometry, arm::AnglesFromPulses(truth, p)).tcp});
  }
  auto rms = [&](const calib::Calibration& k) { return calib::CompareWithTruth(k, truth, true_X_CB, poses).tcp_rms_mm; };
  char line[256];
  int n = std::snprintf(line, sizeof line, "TCP rms by the model %.3f mm; with the truth's B %.3f", rms(c), [&] {
    calib::Calibration k = c;
    k.X_CB = true_X_CB;
    k.arm.servos[0] = truth.servos[0];
    return rms(k);
  }());
  const char* names[] = {"base gain", "shoulder", "elbow", "wrist"};
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    calib::Calibration k = c;
    if (j == 0) {
      k.arm.servos[0].gain_deg_per_us = truth.servos[0].gain_deg_per_us;
    } else {
      k.arm.servos[static_cast<std::size_t>(j)] = truth.servos[static_cast<std::size_t>(j)];
    }
    n += std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ", %s %.3f", names[j], rms(k));
  }
  return line;
}

struct Row {
  std::string name;
  bool ideal = true;
  bool disc_run = false, disc_accepted = false;
  calib::CalibrationErrors disc;
  double disc_wall_s = 0, disc_real_s = 0;
  bool ml_accepted = false;
  std::string ml_refusal;
  calib::CalibrationErrors ml;
  double ml_wall_s = 0, ml_fit_s = 0, ml_real_s = 0;
  double fit_rms_mm = 0, validation_rms_mm = 0, start_yaw_deg = 0;
  int points = 0, ray_points = 0;
  std::string breakdown;  ///< TcpBreakdown
};

Row Run(const studies::NamedScene& named, bool ideal, const Options& options) {
  Row row;
  row.name = named.name;
  row.ideal = ideal;
  sim::Scene scene = named.scene;
  studies::SetServoPlay(scene, ideal ? 0.0 : 4.0, ideal ? 0.0 : 0.3);
  const arm::ArmModel nominal = arm::Al5dPreset();
  sim::Scene bare = scene;
  bare.arm.discs = options.arm_discs;
  bare.arm.shape = arm::ShapeKind::kAl5d;
  bare.camera.sensor.integration_time_ms = options.integration_ms;
  if (options.discs) {
    const auto start = std::chrono::steady_clock::now();
    // --arm-discs: both calibrations of the one arm (its shape, its discs, the scene's time).
    sim::Simulation simulation(options.arm_discs ? bare : scene);
    const calib::CalibrationRun run = studies::CalibrateInSimulation(simulation, nominal);
    row.disc_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    row.disc_run = true;
    row.disc_accepted = run.estimate.accepted;
    row.disc_real_s = run.procedure.real_hardware_s;
    row.disc = studies::EvaluateInSimulation(simulation, run.estimate.calibration, 100, 7);
  }
  if (options.no_mixed) bare.camera.sensor.supersampling = 1;
  if (options.no_noise) {
    bare.camera.sensor.shot_noise = false;
    bare.camera.sensor.read_noise_electrons = 0;
    bare.camera.sensor.range_jitter_mm = 0;
  }
  const auto start = std::chrono::steady_clock::now();
  sim::Simulation simulation(bare);
  const RigidTransform true_X_CB = simulation.Truth().X_CB();
  const RigidTransform prior = common::MakeTransform(
      Eigen::AngleAxisd(common::DegToRad(2), Vector3(1, 1, 0).normalized()).toRotationMatrix() * true_X_CB.linear() *
          Eigen::AngleAxisd(common::DegToRad(40), Vector3::UnitZ()).toRotationMatrix(),
      true_X_CB.translation() + Vector3(0.012, -0.010, 0.013));
  const double opening = bare.arm.GripperOpening(0);  // the gripper stays at 1500 µs (0°)
  const arm::ArmShape truth_shape = arm::Al5dShape(nominal.geometry, bare.arm.base_position_W.z(), opening);
  arm::ArmShape fit_shape = options.exact_shape ? truth_shape : MismatchedShape(truth_shape, static_cast<std::uint32_t>(options.shape_seed));
  if (options.exact_hand) {
    for (std::size_t k = 0; k < fit_shape.parts.size(); ++k) {
      if (truth_shape.parts[k].link == arm::ShapeLink::kHand) fit_shape.parts[k] = truth_shape.parts[k];
    }
  }
  markerless::MarkerlessConfig config;
  config.fit.max_points_per_pose = options.points;
  config.fit.table_below_base = nominal.workspace.table_below_base.value_or(0.070);
  config.fit.size_prior_mm = options.size_prior_mm;
  config.fit.huber_mm = options.huber_mm;
  config.fit.gates_mm = options.gates_mm;
  config.edge_step_mm = options.edge_step_mm;
  config.fit.outline_px = options.outline_px;
  config.fit.outline_hand = !options.outline_not_hand;
  config.fit.outline_behind_mm = options.outline_behind_mm;
  config.fit.disc_mask_mm = options.disc_mask_mm;
  config.fit.coarse_gate_mm = options.coarse_gate_mm;
  config.fit.ray_step_mm = options.ray_step_mm;
  config.fit.ray_behind_mm = options.ray_behind_mm;
  config.fit.ray_footprint_px = options.ray_footprint_px;
  config.fit.ray_weight = options.ray_weight;
  calib::ProcedureConfig procedure = markerless::MarkerlessProcedure(
      options.frames, options.designed ? calib::PlanKind::kDesigned : calib::PlanKind::kPaper);
  procedure.real_frame_rate_hz = std::min(30.0, 1000.0 / (4 * options.integration_ms));
  const markerless::MarkerlessRun run = markerless::CalibrateMarkerless(
      simulation.controller(), simulation.camera(), nominal, fit_shape, options.exact_prior ? true_X_CB : prior,
      procedure, config);
  row.ml_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  row.ml_accepted = run.accepted;
  if (!run.accepted && !run.refusals.empty()) row.ml_refusal = run.refusals.front();
  row.ml_real_s = run.procedure.real_hardware_s;
  row.fit_rms_mm = run.fit.residual_rms_mm;
  row.validation_rms_mm = run.validation.rms_mm;
  row.start_yaw_deg = run.fit.start_yaw_deg;
  row.points = run.fit.points_used;
  row.ray_points = run.fit.ray_points;
  if (options.diagnose) {
    const double below = config.fit.table_below_base;
    PrintLinkResiduals("truth, true shape", run.fit_clouds, bare.arm.model, truth_shape, true_X_CB, below);
    PrintLinkResiduals("truth, fit's model", run.fit_clouds, bare.arm.model, fit_shape, true_X_CB, below);
    PrintLinkResiduals("fit, fitted model", run.fit_clouds, run.fit.arm, run.fit.shape, run.fit.X_CB, below);
  }
  row.ml = studies::EvaluateInSimulation(simulation, run.calibration, 100, 7);
  row.breakdown = TcpBreakdown(run.calibration, bare.arm.model, true_X_CB);
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      options.quick = true;
    } else if (a == "--points" && i + 1 < argc) {
      options.points = std::atoi(argv[++i]);
    } else if (a == "--exact-shape") {
      options.exact_shape = true;
    } else if (a == "--exact-hand") {
      options.exact_hand = true;
    } else if (a == "--exact-prior") {
      options.exact_prior = true;
    } else if (a == "--size-prior-mm" && i + 1 < argc) {
      options.size_prior_mm = std::atof(argv[++i]);
    } else if (a == "--edge-step-mm" && i + 1 < argc) {
      options.edge_step_mm = std::atof(argv[++i]);
    } else if (a == "--huber-mm" && i + 1 < argc) {
      options.huber_mm = std::atof(argv[++i]);
    } else if (a == "--gates-mm" && i + 1 < argc) {
      options.gates_mm.clear();
      for (const char* p = argv[++i]; *p;) {  // comma-separated
        char* end = nullptr;
        options.gates_mm.push_back(std::strtod(p, &end));
        if (end == p) break;
        p = *end == ',' ? end + 1 : end;
      }
    } else if (a == "--outline-px" && i + 1 < argc) {
      options.outline_px = std::atof(argv[++i]);
    } else if (a == "--outline-behind-mm" && i + 1 < argc) {
      options.outline_behind_mm = std::atof(argv[++i]);
    } else if (a == "--ray-step-mm" && i + 1 < argc) {
      options.ray_step_mm = std::atof(argv[++i]);
    } else if (a == "--ray-behind-mm" && i + 1 < argc) {
      options.ray_behind_mm = std::atof(argv[++i]);
    } else if (a == "--ray-footprint-px" && i + 1 < argc) {
      options.ray_footprint_px = std::atof(argv[++i]);
    } else if (a == "--ray-weight" && i + 1 < argc) {
      options.ray_weight = std::atof(argv[++i]);
    } else if (a == "--shape-seed" && i + 1 < argc) {
      options.shape_seed = std::atoi(argv[++i]);
    } else if (a == "--outline-not-hand") {
      options.outline_not_hand = true;
    } else if (a == "--designed") {
      options.designed = true;
    } else if (a == "--no-mixed") {
      options.no_mixed = true;
    } else if (a == "--no-noise") {
      options.no_noise = true;
    } else if (a == "--diagnose") {
      options.diagnose = true;
    } else if (a == "--no-discs") {
      options.discs = false;
    } else if (a == "--arm-discs") {
      options.arm_discs = true;
    } else if (a == "--disc-mask-mm" && i + 1 < argc) {
      options.disc_mask_mm = std::atof(argv[++i]);
    } else if (a == "--coarse-gate-mm" && i + 1 < argc) {
      options.coarse_gate_mm = std::atof(argv[++i]);
    } else if (a == "--only" && i + 1 < argc) {
      options.only = argv[++i];
    } else if (a == "--frames" && i + 1 < argc) {
      options.frames = std::atoi(argv[++i]);
    } else if (a == "--integration-ms" && i + 1 < argc) {
      options.integration_ms = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: markerless_study [--quick] [--only SCENE] [--frames N] [--no-discs] [--arm-discs] [--disc-mask-mm M] [--coarse-gate-mm G] [--integration-ms T] [--points N] "
                   "[--size-prior-mm S] [--edge-step-mm D] [--exact-shape] [--exact-hand] [--exact-prior] [--huber-mm H] [--gates-mm G1,G2,..] [--designed] [--outline-px P] [--outline-not-hand] [--outline-behind-mm B] [--ray-step-mm D] [--ray-behind-mm B] [--ray-footprint-px P] [--ray-weight W] [--shape-seed N] [--no-mixed] [--no-noise] [--diagnose]\n");
      return 2;
    }
  }
  if (options.frames < 1 || options.points < 1 || !(options.integration_ms > 0) || !(options.size_prior_mm >= 0) ||
      !(options.edge_step_mm >= 0) || !(options.outline_px >= 0) ||
      !(options.outline_behind_mm >= 0) || !(options.disc_mask_mm >= 0) || !(options.coarse_gate_mm >= 0) ||
      !(options.ray_step_mm >= 0) || !(options.ray_behind_mm >= 0) || !(options.ray_footprint_px >= 0) ||
      !(options.ray_weight > 0)) {
    std::fprintf(stderr, "markerless_study: --frames and --points must be >= 1, --integration-ms > 0, --ray-weight > 0, "
                 "the mm and px options >= 0\n");
    return 2;
  }
  std::vector<studies::NamedScene> scenes;
  for (const studies::NamedScene& s : studies::BenchScenes()) {
    if (!options.only.empty() ? s.name == options.only
                              : s.name == "default" || (!options.quick && (s.name == "oblique 45deg" || s.name == "at 1.3 m"))) {
      scenes.push_back(s);
    }
  }
  std::printf("markerless calibration (issue #20): %d frames a pose, integration %.1f ms; the fit's shape "
              "differs from the simulated arm's by 1-2 mm a part; the arm %s its discs%s\n\n",
              options.frames, options.integration_ms, options.arm_discs ? "keeps" : "without",
              options.arm_discs ? " (both modes on the one arm)" : "");
  std::printf("%-15s %-6s | %-28s | %-62s\n", "scene", "servos", "discs: TCP rms/max mm, wall s",
              "markerless: TCP rms/max mm (bar 3 rms), fit/valid. rms mm, wall s (bar 60), real s (bar 180)");
  double worst_rms = 0, worst_wall = 0, worst_real = 0;
  for (const studies::NamedScene& s : scenes) {
    for (const bool ideal : {true, false}) {
      if (options.quick && !ideal) continue;
      const Row r = Run(s, ideal, options);
      char disc[64] = "not run";
      if (r.disc_run) {
        std::snprintf(disc, sizeof disc, "%6.3f / %6.3f %s %5.1f", r.disc.tcp_rms_mm, r.disc.tcp_max_mm,
                      r.disc_accepted ? "ok " : "REF", r.disc_wall_s);
      }
      std::printf("%-15s %-6s | %-28s | %6.3f / %6.3f (%.2f) %s fit %.2f val %.2f, %5.1f s (%.2f), %5.1f s (%.2f); "
                  "%d points (%d by their ray), start yaw %+.1f deg\n",
                  r.name.c_str(), ideal ? "ideal" : "play", disc, r.ml.tcp_rms_mm, r.ml.tcp_max_mm,
                  r.ml.tcp_rms_mm / 3.0, r.ml_accepted ? "ok " : "REF", r.fit_rms_mm, r.validation_rms_mm,
                  r.ml_wall_s, r.ml_wall_s / 60.0, r.ml_real_s, r.ml_real_s / 180.0, r.points, r.ray_points, r.start_yaw_deg);
      std::printf("%-15s %-6s   markerless gain err %% [%+.3f %+.3f %+.3f %+.3f], offset err deg [%+.3f %+.3f %+.3f "
                  "%+.3f], base point %.2f mm, axis %.3f deg%s%s\n",
                  "", "", r.ml.gain_error_percent[0], r.ml.gain_error_percent[1], r.ml.gain_error_percent[2],
                  r.ml.gain_error_percent[3], r.ml.offset_error_deg[0], r.ml.offset_error_deg[1],
                  r.ml.offset_error_deg[2], r.ml.offset_error_deg[3], r.ml.base_point_error_mm,
                  r.ml.base_axis_error_deg, r.ml_refusal.empty() ? "" : "; refused: ", r.ml_refusal.c_str());
      std::printf("%-17s %-6s   %s\n", "", "", r.breakdown.c_str());
      std::fflush(stdout);
      worst_rms = std::max(worst_rms, r.ml.tcp_rms_mm);
      worst_wall = std::max(worst_wall, r.ml_wall_s);
      worst_real = std::max(worst_real, r.ml_real_s);
    }
  }
  std::printf("\nworst markerless: TCP %.3f mm RMS (bar 3 mm: %.2f), wall %.1f s (bar 60 s: %.2f), real-hardware "
              "%.1f s (bar 180 s: %.2f)\n",
              worst_rms, worst_rms / 3.0, worst_wall, worst_wall / 60.0, worst_real, worst_real / 180.0);
  return 0;
}
