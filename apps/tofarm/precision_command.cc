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
#include "apps/tofarm/progress_line.h"
#include "tofarm/studies/precision_experiment.h"
#include "tofarm/common/json.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/sensor_config.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/targets/centroid.h"

namespace tofarm::apps {
namespace {

using common::Vector3;
using studies::CentroidConfigFor;
using studies::kPaperDiameterMm;
using studies::kPaperStdMm;
using studies::PrecisionConfig;
using studies::PrecisionDisc;
using studies::PrecisionRow;
using studies::RetroDiscsOf;
using studies::RunPrecision;
using studies::TableOneScene;

struct PrecisionFlags {
  std::string scene_file;
  int captures = 100;
  int average = 50;
  bool json = false;
  bool quiet = false;
  std::string centroid_method = "plane-area";
  std::string realism;  ///< empty: the scene's own
};

/// The most frames one run simulates (--captures × --average): 50 times the default's 5,000.
/// The limits of each flag alone allowed 10^9 frames, a run of weeks with no output.
constexpr long long kMaxFrames = 250000;

void Run(const PrecisionFlags& flags, int& exit_code) {
  const long long frames = static_cast<long long>(flags.captures) * flags.average;
  if (frames > kMaxFrames) {
    throw CLI::ValidationError("--captures/--average",
                               std::to_string(flags.captures) + " captures of " +
                                   std::to_string(flags.average) + " frames are " +
                                   std::to_string(frames) + " frames; at most " +
                                   std::to_string(kMaxFrames) + " are simulated in one run");
  }
  sim::Scene scene = flags.scene_file.empty() ? TableOneScene() : sim::LoadScene(flags.scene_file);
  if (!flags.realism.empty()) sim::ApplyRealismProfile(flags.realism, scene.camera.sensor);
  // The paper's own targets vibrate on their mounts (docs/tof_model.md, "Realism").
  if (flags.scene_file.empty() && flags.realism == "sr4000") studies::ApplyTableOneTargetVibration(scene);
  const std::vector<PrecisionDisc> discs = RetroDiscsOf(scene);
  if (discs.empty()) {
    throw std::invalid_argument("precision: the scene has no retro-reflective cylinder objects");
  }
  sim::Simulation sim(scene);
  PrecisionConfig config;
  config.captures = flags.captures;
  config.average = flags.average;
  // Progress on standard error (ProgressLine): capture k of n.
  auto progress = std::make_shared<ProgressLine>("precision", ProgressLine::ModeFor(flags.quiet || flags.json, stderr));
  if (progress->mode() != ProgressLine::Mode::kOff) {
    config.progress = [progress, total = flags.captures](int done) { progress->Update("captures", done, total); };
  }
  config.centroid = CentroidConfigFor(scene, targets::CentroidMethodFromName(flags.centroid_method));
  const std::vector<PrecisionRow> precision = RunPrecision(sim, discs, config);
  progress->Finish();
  const std::size_t n = discs.size();
  struct Row {
    Vector3 std_mm, crb_mm, reported_mm, bias_mm;
    int captures = 0;
  };
  std::vector<Row> rows(n);
  for (std::size_t d = 0; d < n; ++d) {
    rows[d] = {precision[d].std_C * 1e3, precision[d].bound_C * 1e3, precision[d].reported_C * 1e3,
               precision[d].bias_C * 1e3, precision[d].captures_found};
  }

  const bool table_one = flags.scene_file.empty() && n == 4;
  if (flags.json) {
    common::Json out = common::Json::MakeObject();
    out.Set("captures", flags.captures);
    out.Set("average", flags.average);
    out.Set("centroid", flags.centroid_method);
    out.Set("realism", flags.realism.empty() ? std::string("of the scene") : flags.realism);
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
    std::printf("precision: %d captures, each the average of %d frames, centroid %s, realism %s, %s\n",
                flags.captures, flags.average, flags.centroid_method.c_str(),
                flags.realism.empty() ? "of the scene" : flags.realism.c_str(),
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
                  "the Table 1 scene: 28, 14, 28 and 20 mm discs at 900 mm, no arm)");
  cmd->add_option("--captures", flags->captures, "Captures")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--average", flags->average, "Frames averaged per capture")
      ->check(CLI::Range(2, 10000))
      ->capture_default_str();
  cmd->add_option("--centroid", flags->centroid_method,
                  "3D estimator: plane-area, ray-plane, filled-eq6 or eq6")
      ->capture_default_str();
  cmd->add_option("--realism", flags->realism,
                  "Sensor realism profile applied to the scene: ideal or sr4000 (common-mode "
                  "range jitter and mount wander of the real camera, docs/tof_model.md; on the built-in "
                  "Table 1 scene sr4000 also makes its four targets vibrate on their mounts)")
      ->check(CLI::IsMember({"ideal", "sr4000"}));
  cmd->add_flag("--json", flags->json, "Print the table as JSON (no progress display)");
  cmd->add_flag("--quiet", flags->quiet, "No progress display");
  cmd->callback([flags, &exit_code]() { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
