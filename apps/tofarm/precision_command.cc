// tofarm precision: the paper's Table 1 in the simulator. Four static retro-reflective discs
// (28, 14, 28 and 20 mm) about 900 mm from the camera; many captures, each the average of
// many frames; the standard deviation of each disc's x, y, z beside the paper's figures and
// the Cramér–Rao bound of the simulated noise (docs/targets.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/tofarm/commands.h"
#include "tofarm/common/json.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/targets/centroid.h"
#include "tofarm/targets/precision_bound.h"
#include "tofarm/targets/segmentation.h"

namespace tofarm::apps {
namespace {

using common::Vector3;

// The paper's Table 1: standard deviations (mm) of x, y and z of points 1–4.
constexpr double kPaperStdMm[3][4] = {{0.134, 0.073, 0.165, 0.054},
                                      {0.121, 0.074, 0.153, 0.040},
                                      {0.237, 0.241, 0.226, 0.251}};
constexpr double kPaperDiameterMm[4] = {28, 14, 28, 20};

struct PrecisionFlags {
  std::string scene_file;
  int captures = 100;
  int average = 50;
  bool json = false;
  std::string centroid_method = "plane-area";
};

struct Disc {
  targets::DiscModel model;  // in C
  double diameter = 0;
};

// The default Table 1 scene: the default scene's camera, table and wall, no arm, and four
// discs 1 mm thick facing the camera, 900 mm along its view and 70 mm apart across it.
sim::Scene TableOneScene() {
  sim::Scene scene = sim::DefaultScene();
  scene.arm.present = false;
  const common::RigidTransform X_WC = scene.camera.X_WC();
  const Vector3 view = X_WC.linear().col(2), across = X_WC.linear().col(0);
  const Vector3 centre = X_WC.translation() + 0.9 * view;
  for (int k = 0; k < 4; ++k) {
    sim::SceneObject o;
    o.name = "point_" + std::to_string(k + 1);
    o.shape = sim::SceneObject::Shape::kCylinder;
    o.size = Vector3(kPaperDiameterMm[k] * 1e-3, 0.001, 0);
    const Vector3 face = centre + (k - 1.5) * 0.070 * across;
    const Vector3 axis = (X_WC.translation() - face).normalized();
    o.position_W = face - axis * 0.0005;
    o.R_WO.col(2) = axis;
    o.R_WO.col(0) = common::AnyOrthogonal(axis);
    o.R_WO.col(1) = axis.cross(o.R_WO.col(0));
    o.material.kind = sim::Material::Kind::kRetroReflective;
    o.material.reflectivity = sim::kBlackSheetingGain;
    scene.objects.push_back(o);
  }
  return scene;
}

// The scene's retro-reflective cylinders, in C: face centre towards the camera.
std::vector<Disc> DiscsOf(const sim::Scene& scene) {
  const common::RigidTransform X_CW = scene.camera.X_WC().inverse();
  std::vector<Disc> discs;
  for (const sim::SceneObject& o : scene.objects) {
    if (o.shape != sim::SceneObject::Shape::kCylinder ||
        o.material.kind != sim::Material::Kind::kRetroReflective) {
      continue;
    }
    Vector3 axis = o.R_WO.col(2);
    if (axis.dot(scene.camera.position_W - o.position_W) < 0) axis = -axis;
    Disc d;
    d.diameter = o.size.x();
    d.model.radius = o.size.x() / 2;
    d.model.center_C = X_CW * (o.position_W + axis * o.size.y() / 2);
    d.model.normal_C = X_CW.linear() * axis;
    discs.push_back(d);
  }
  return discs;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void Run(const PrecisionFlags& flags, int& exit_code) {
  const sim::Scene scene = flags.scene_file.empty() ? TableOneScene() : sim::LoadScene(flags.scene_file);
  const std::vector<Disc> discs = DiscsOf(scene);
  if (discs.empty()) {
    throw std::invalid_argument("precision: the scene has no retro-reflective cylinder objects");
  }
  sim::Simulation sim(scene);
  sim::SimCamera& camera = sim.camera();
  const tof::CameraModel& model = camera.model();
  targets::Segmenter segmenter;
  targets::CentroidConfig ccfg;
  ccfg.method = targets::CentroidMethodFromName(flags.centroid_method);
  ccfg.modulation_frequency_hz = model.config().modulation_frequency_hz;
  targets::CentroidEstimator estimator(model, ccfg);

  const std::size_t n = discs.size();
  std::vector<std::vector<Vector3>> estimates(n);
  std::vector<Vector3> reported_sigma(n, Vector3::Zero());
  std::vector<int> found(n, 0);
  tof::Frame first;
  for (int capture = 0; capture < flags.captures; ++capture) {
    const tof::Frame frame = camera.CaptureAveraged(flags.average);
    if (capture == 0) first = frame;
    const targets::Segmentation seg = segmenter.Segment(frame);
    // Each disc takes the observation nearest to it (within a radius).
    std::vector<targets::TargetObservation> obs = estimator.EstimateAll(frame, seg);
    for (std::size_t d = 0; d < n; ++d) {
      double best = 0.5 * discs[d].diameter;
      const targets::TargetObservation* match = nullptr;
      for (const auto& o : obs) {
        const double e = (o.p_C - discs[d].model.center_C).norm();
        if (o.has_position && e < best) {
          best = e;
          match = &o;
        }
      }
      if (match == nullptr) continue;
      estimates[d].push_back(match->p_C);
      reported_sigma[d] += match->sigma_C;
      ++found[d];
    }
  }

  // Cramér–Rao bound of one capture (an average of `average` frames) from the simulated
  // noise: per-pixel standard deviations of the first capture's frames without the
  // common-mode jitter, which enters separately.
  const double jitter = scene.camera.sensor.range_jitter_mm * 1e-3;
  const double root_n = std::sqrt(static_cast<double>(flags.average));
  targets::DiscBoundInputs base;
  base.sigma_range.assign(static_cast<std::size_t>(model.pixel_count()), NAN);
  base.sigma_amplitude = base.sigma_range;
  if (first.averaged()) {
    for (int i = 0; i < model.pixel_count(); ++i) {
      const double sd = first.distance_std[static_cast<std::size_t>(i)];
      if (std::isfinite(sd)) {
        base.sigma_range[static_cast<std::size_t>(i)] =
            static_cast<float>(std::sqrt(std::max(sd * sd - jitter * jitter, 0.0)) / root_n);
      }
      base.sigma_amplitude[static_cast<std::size_t>(i)] =
          static_cast<float>(first.amplitude_std[static_cast<std::size_t>(i)] / root_n);
    }
  }
  base.common_mode_range_sigma = jitter / root_n;

  struct Row {
    Vector3 std_mm = Vector3::Constant(NAN), crb_mm = Vector3::Constant(NAN),
            reported_mm = Vector3::Constant(NAN), bias_mm = Vector3::Constant(NAN);
    int captures = 0;
  };
  std::vector<Row> rows(n);
  for (std::size_t d = 0; d < n; ++d) {
    Row& r = rows[d];
    const auto& e = estimates[d];
    r.captures = static_cast<int>(e.size());
    if (e.size() >= 2) {
      Vector3 mean = Vector3::Zero();
      for (const auto& p : e) mean += p / static_cast<double>(e.size());
      Vector3 var = Vector3::Zero();
      for (const auto& p : e) var += (p - mean).cwiseAbs2() / static_cast<double>(e.size() - 1);
      r.std_mm = var.cwiseSqrt() * 1e3;
      r.bias_mm = (mean - discs[d].model.center_C) * 1e3;
      r.reported_mm = reported_sigma[d] / static_cast<double>(found[d]) * 1e3;
    }
    // Full and background amplitude for the bound, from the first capture: the coverage-
    // weighted least-squares level and the median of the uncovered pixels near the disc.
    if (first.averaged()) {
      const auto c = model.Project(discs[d].model.center_C);
      std::vector<double> bg;
      std::vector<std::pair<double, double>> covered;  // (f, A)
      const int r_px = static_cast<int>(discs[d].model.radius / discs[d].model.center_C.z() *
                                        model.intrinsics().fx) + 4;
      for (int v = int(c->y()) - r_px; v <= int(c->y()) + r_px; ++v) {
        for (int u = int(c->x()) - r_px; u <= int(c->x()) + r_px; ++u) {
          if (u < 0 || v < 0 || u >= model.width() || v >= model.height()) continue;
          const int i = v * model.width() + u;
          const double f = targets::DiscCoverage(model, discs[d].model, i);
          if (f == 0) bg.push_back(first.amplitude[static_cast<std::size_t>(i)]);
          else covered.emplace_back(f, first.amplitude[static_cast<std::size_t>(i)]);
        }
      }
      targets::DiscBoundInputs in = base;
      in.background_amplitude = Median(bg);
      double sfa = 0, sff = 0;
      for (const auto& [f, a] : covered) {
        sfa += f * (a - in.background_amplitude);
        sff += f * f;
      }
      in.full_amplitude = sff > 0 ? sfa / sff : 0;
      if (in.full_amplitude > 0) {
        r.crb_mm = targets::DiscCentreBound(model, discs[d].model, in).sigma_C * 1e3;
      }
    }
  }

  const bool table_one = flags.scene_file.empty() && n == 4;
  if (flags.json) {
    common::Json out = common::Json::MakeObject();
    out.Set("captures", flags.captures);
    out.Set("average", flags.average);
    out.Set("centroid", flags.centroid_method);
    common::Json points = common::Json::MakeArray();
    for (std::size_t d = 0; d < n; ++d) {
      const Row& r = rows[d];
      auto vec = [](const Vector3& v) { return common::Json(common::Json::Array{v.x(), v.y(), v.z()}); };
      common::Json p = common::Json::MakeObject();
      p.Set("point", static_cast<int>(d + 1));
      p.Set("diameter_mm", discs[d].diameter * 1e3);
      p.Set("p_C_mm", vec(discs[d].model.center_C * 1e3));
      p.Set("captures_found", r.captures);
      p.Set("std_mm", vec(r.std_mm));
      p.Set("crb_mm", vec(r.crb_mm));
      p.Set("reported_sigma_mm", vec(r.reported_mm));
      p.Set("bias_mm", vec(r.bias_mm));
      if (table_one) {
        p.Set("paper_std_mm", common::Json(common::Json::Array{kPaperStdMm[0][d], kPaperStdMm[1][d], kPaperStdMm[2][d]}));
      }
      points.Push(std::move(p));
    }
    out.Set("points", std::move(points));
    std::cout << out.Dump(2) << "\n";
  } else {
    std::printf("precision: %d captures, each the average of %d frames, centroid %s, %s\n",
                flags.captures, flags.average, flags.centroid_method.c_str(),
                flags.scene_file.empty() ? "Table 1 scene (4 discs at 900 mm, no arm)"
                                         : flags.scene_file.c_str());
    std::printf("%-32s", "Dimension");
    for (std::size_t d = 0; d < n; ++d) std::printf("  Point %zu", d + 1);
    std::printf("\n%-32s", "Diameter (mm)");
    for (std::size_t d = 0; d < n; ++d) std::printf("  %7.0f", discs[d].diameter * 1e3);
    std::printf("\n%-32s", "Distance (mm)");
    for (std::size_t d = 0; d < n; ++d) std::printf("  %7.0f", discs[d].model.center_C.norm() * 1e3);
    std::printf("\n");
    const char* axes = "XYZ";
    for (int a = 0; a < 3; ++a) {
      std::printf("%c %-30s", axes[a], "Standard Deviation (mm), sim");
      for (std::size_t d = 0; d < n; ++d) std::printf("  %7.3f", rows[d].std_mm(a));
      if (table_one) {
        std::printf("\n%c %-30s", axes[a], "Standard Deviation (mm), paper");
        for (std::size_t d = 0; d < n; ++d) std::printf("  %7.3f", kPaperStdMm[a][d]);
      }
      std::printf("\n%c %-30s", axes[a], "Cramer-Rao bound (mm)");
      for (std::size_t d = 0; d < n; ++d) std::printf("  %7.3f", rows[d].crb_mm(a));
      std::printf("\n%c %-30s", axes[a], "sim / bound");
      for (std::size_t d = 0; d < n; ++d) std::printf("  %7.2f", rows[d].std_mm(a) / rows[d].crb_mm(a));
      std::printf("\n%c %-30s", axes[a], "reported 1 sigma (mm)");
      for (std::size_t d = 0; d < n; ++d) std::printf("  %7.3f", rows[d].reported_mm(a));
      std::printf("\n");
    }
    std::printf("%-32s", "Mean error vs truth (mm)");
    for (std::size_t d = 0; d < n; ++d) std::printf("  %7.3f", rows[d].bias_mm.norm());
    std::printf("\n%-32s", "Captures with the disc found");
    for (std::size_t d = 0; d < n; ++d) std::printf("  %7d", rows[d].captures);
    std::printf("\n");
  }
  bool all = true;
  for (const Row& r : rows) all = all && r.captures == flags.captures;
  exit_code = all ? kExitOk : kExitNoAnswer;
}

}  // namespace

void AddPrecisionCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<PrecisionFlags>();
  CLI::App* cmd = app.add_subcommand(
      "precision",
      "The paper's Table 1 in the simulator: the standard deviation of x, y, z of four static "
      "retro-reflective discs over many averaged captures, beside the paper's figures and the "
      "Cramer-Rao bound of the simulated noise");
  cmd->add_option("--scene", flags->scene_file,
                  "Scene YAML file whose retro-reflective cylinders are the discs (default: "
                  "the Table 1 scene: 28, 14, 28 and 20 mm discs at 900 mm, no arm)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--captures", flags->captures, "Captures")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--average", flags->average, "Frames averaged per capture")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  cmd->add_option("--centroid", flags->centroid_method,
                  "3D estimator: plane-area, ray-plane, filled-eq6 or eq6")
      ->capture_default_str();
  cmd->add_flag("--json", flags->json, "Print the table as JSON");
  cmd->callback([flags, &exit_code]() { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
