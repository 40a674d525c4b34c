// Where the Table 1 scatter comes from (issue #4): the `tofarm precision` experiment
// (tofarm/studies/precision_experiment.h) run on the simulator with its noise sources switched
// on and off one at a time, beside the Cramér–Rao bound; and, on the default sensor, each
// disc's lateral estimate regressed on the fitted plane's normal, which separates the noise
// that comes in through the plane's tilt from the rest.
//
// Prints per disc and variant: sim σ x, y, z, the bound, their ratio and the reported 1σ;
// then per disc the regression slope of x̂, ŷ on the fitted normal's x, y (mm/rad), its
// prediction 6·(R²/4)/t, the share of the variance it explains and the residual σ.
//
// Usage: precision_study [--captures N] [--average N] [--quick] [--realism-only] [--seed S]
// (--realism-only: the default sensor and the issue #19 realism variants only; the
// `realism sr4000` variants include the Table 1 targets' mount vibration)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "tofarm/studies/precision_experiment.h"

namespace {

using tofarm::common::Vector3;
namespace studies = tofarm::studies;
namespace sim = tofarm::sim;

struct Variant {
  std::string name;
  std::function<void(sim::SensorConfig&)> apply;
  bool target_vibration = false;  ///< the Table 1 targets' mount vibration (issue #19)
};

void PrintRows(const std::string& name, const std::vector<studies::PrecisionDisc>& discs,
               const std::vector<studies::PrecisionRow>& rows) {
  for (std::size_t d = 0; d < rows.size(); ++d) {
    const studies::PrecisionRow& r = rows[d];
    const Vector3 s = r.std_C * 1e3, b = r.bound_C * 1e3, q = r.reported_C * 1e3;
    const double* paper = nullptr;
    double ratio[3] = {NAN, NAN, NAN};
    if (rows.size() == 4) {
      for (int a = 0; a < 3; ++a) ratio[a] = s(a) / studies::kPaperStdMm[a][d];
      paper = ratio;
    }
    std::printf("%-22s %2.0f mm | sim %.4f %.4f %.4f | bound %.4f %.4f %.4f | sim/bound %.2f %.2f %.2f"
                " | reported %.4f %.4f %.4f | sim/paper %.2f %.2f %.2f\n",
                d == 0 ? name.c_str() : "", discs[d].diameter * 1e3, s.x(), s.y(), s.z(), b.x(),
                b.y(), b.z(), s.x() / b.x(), s.y() / b.y(), s.z() / b.z(), q.x(), q.y(), q.z(),
                paper ? ratio[0] : NAN, paper ? ratio[1] : NAN, paper ? ratio[2] : NAN);
  }
}

// Least squares of e (lateral estimate) on the two normal components: slope (mm/rad) and
// residual σ (mm).
void Regress(const studies::PrecisionDisc& disc, const studies::PrecisionRow& row) {
  const auto& obs = row.observations;
  const double m = static_cast<double>(obs.size());
  if (obs.size() < 4) return;
  Vector3 mean_p = Vector3::Zero(), mean_n = Vector3::Zero();
  for (const auto& o : obs) {
    mean_p += o.p_C / m;
    mean_n += o.plane.normal_C / m;
  }
  Eigen::Matrix2d nn = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d pn = Eigen::Matrix2d::Zero();  // row: axis x/y of p, column: n_x, n_y
  Eigen::Vector2d pp = Eigen::Vector2d::Zero();
  for (const auto& o : obs) {
    const Eigen::Vector2d dn = (o.plane.normal_C - mean_n).head<2>();
    const Eigen::Vector2d dp = (o.p_C - mean_p).head<2>();
    nn += dn * dn.transpose();
    pn += dp * dn.transpose();
    pp += dp.cwiseAbs2();
  }
  const Eigen::Matrix2d slope = pn * nn.inverse();  // dp = slope · dn
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();
  for (const auto& o : obs) {
    const Eigen::Vector2d dn = (o.plane.normal_C - mean_n).head<2>();
    const Eigen::Vector2d dp = (o.p_C - mean_p).head<2>();
    residual += (dp - slope * dn).cwiseAbs2();
  }
  double tilt_sd = std::sqrt(nn.trace() / (2 * (m - 1)));
  const double r = disc.model.radius, t = disc.model.center_C.norm();
  std::printf("  %2.0f mm: tilt sd %.4f rad; slope x on n_x %.3f, y on n_y %.3f mm/rad (cross %.3f, %.3f),"
              " predicted 6(R^2/4)/t = %.3f; explained x %.0f %%, y %.0f %%; residual sd x %.4f, y %.4f mm;"
              " core pixels %d\n",
              disc.diameter * 1e3, tilt_sd, slope(0, 0) * 1e3, slope(1, 1) * 1e3, slope(0, 1) * 1e3,
              slope(1, 0) * 1e3, 6 * (r * r / 4) / t * 1e3, 100 * (1 - residual(0) / pp(0)),
              100 * (1 - residual(1) / pp(1)), std::sqrt(residual(0) / (m - 3)) * 1e3,
              std::sqrt(residual(1) / (m - 3)) * 1e3, obs.front().plane.points_used);
}

}  // namespace

int main(int argc, char** argv) {
  int captures = 100, average = 50;
  bool quick = false, realism_only = false;
  unsigned long long seed = 0;  // 0: the scene's
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--captures") && a + 1 < argc) captures = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--average") && a + 1 < argc) average = std::atoi(argv[++a]);
    if (!std::strcmp(argv[a], "--quick")) quick = true;
    if (!std::strcmp(argv[a], "--realism-only")) realism_only = true;
    if (!std::strcmp(argv[a], "--seed") && a + 1 < argc) seed = std::strtoull(argv[++a], nullptr, 10);
  }
  const sim::Scene base = studies::TableOneScene();
  const std::vector<studies::PrecisionDisc> discs = studies::RetroDiscsOf(base);
  std::vector<Variant> variants = {
      {"default sensor", [](sim::SensorConfig&) {}},
      {"no common-mode jitter", [](sim::SensorConfig& s) { s.range_jitter_mm = 0; }},
      {"no ambient light", [](sim::SensorConfig& s) { s.ambient_electrons_per_ms = 0; }},
      {"8x8 supersampling", [](sim::SensorConfig& s) { s.supersampling = 8; }},
      {"no read noise", [](sim::SensorConfig& s) { s.read_noise_electrons = 0; }},
      {"flat retro falloff", [](sim::SensorConfig& s) {
         s.retro_entrance_angles_deg = {0, 90};
         s.retro_relative_gains = {1, 1};
       }},
  };
  // Issue #19: the effects of the `camera.realism: sr4000` profile, each alone and together.
  std::vector<Variant> realism = {
      {"sr4000 jitter alone", [](sim::SensorConfig& s) { s.range_jitter_mm = sim::kSr4000RangeJitterMm; }},
      {"sr4000 wander alone", [](sim::SensorConfig& s) {
         s.mount_wander_pan_urad = sim::kSr4000MountWanderPanUrad;
         s.mount_wander_tilt_urad = sim::kSr4000MountWanderTiltUrad;
         s.mount_wander_correlation_time_s = sim::kSr4000MountWanderCorrelationTimeS;
       }},
      {"target vibration alone", [](sim::SensorConfig&) {}, true},
      {"realism sr4000", [](sim::SensorConfig& s) { sim::ApplyRealismProfile("sr4000", s); }, true},
      {"realism sr4000 + errors", [](sim::SensorConfig& s) {
         sim::ApplyRealismProfile("sr4000", s);
         sim::ApplySystematicErrorsProfile("sr4000", s);
       }, true},
  };
  if (realism_only) variants.resize(1);
  variants.insert(variants.begin() + 1, realism.begin(), realism.end());
  if (quick) variants.resize(1);
  std::printf("precision study: Table 1 scene, %d captures of %d-frame averages per variant\n",
              captures, average);
  std::vector<studies::PrecisionRow> default_rows;
  for (const Variant& v : variants) {
    sim::Scene scene = base;
    v.apply(scene.camera.sensor);
    if (v.target_vibration) studies::ApplyTableOneTargetVibration(scene);
    if (seed != 0) scene.seed = seed;
    sim::Simulation simulation(scene);
    studies::PrecisionConfig config;
    config.captures = captures;
    config.average = average;
    config.centroid = studies::CentroidConfigFor(scene, tofarm::targets::CentroidMethod::kPlaneArea);
    const std::vector<studies::PrecisionRow> rows = studies::RunPrecision(simulation, discs, config);
    PrintRows(v.name, discs, rows);
    // How the discs move together: the slope of each disc's x̂ and ŷ on the mean of all four
    // (mean removed), over the captures where every disc was found.
    if (rows.size() == 4 && rows[0].observations.size() == static_cast<std::size_t>(captures) &&
        rows[1].observations.size() == rows[0].observations.size() &&
        rows[2].observations.size() == rows[0].observations.size() &&
        rows[3].observations.size() == rows[0].observations.size()) {
      std::printf("  slope on the four discs' mean x, y:");
      for (int axis = 0; axis < 2; ++axis) {
        std::vector<double> mean(static_cast<std::size_t>(captures), 0.0);
        for (const auto& r : rows) {
          double m = 0;
          for (const auto& o : r.observations) m += o.p_C(axis) / captures;
          for (int k = 0; k < captures; ++k) mean[static_cast<std::size_t>(k)] += (r.observations[static_cast<std::size_t>(k)].p_C(axis) - m) / 4;
        }
        for (const auto& r : rows) {
          double m = 0, sxy = 0, sxx = 0;
          for (const auto& o : r.observations) m += o.p_C(axis) / captures;
          for (int k = 0; k < captures; ++k) {
            const double x = mean[static_cast<std::size_t>(k)];
            sxy += x * (r.observations[static_cast<std::size_t>(k)].p_C(axis) - m);
            sxx += x * x;
          }
          std::printf(" %.2f", sxy / sxx);
        }
        if (axis == 0) std::printf(" |");
      }
      std::printf("\n");
    }
    if (default_rows.empty()) default_rows = rows;
  }
  std::printf("\nthe bound (default sensor), brightness profile known vs with an unknown slope:\n");
  const tofarm::tof::CameraModel camera(base.camera.model);
  for (std::size_t d = 0; d < discs.size(); ++d) {
    if (!default_rows[d].bound_inputs) continue;
    tofarm::targets::DiscBoundInputs in = *default_rows[d].bound_inputs;
    for (bool known : {true, false}) {
      in.known_brightness_profile = known;
      const tofarm::targets::DiscBound b = tofarm::targets::DiscCentreBound(camera, discs[d].model, in);
      std::printf("  %2.0f mm, profile %-7s: sigma %.4f %.4f %.4f mm, tilt %.4f %.4f rad, %d range and %d amplitude pixels\n",
                  discs[d].diameter * 1e3, known ? "known" : "unknown", b.sigma_C.x() * 1e3,
                  b.sigma_C.y() * 1e3, b.sigma_C.z() * 1e3, b.tilt_sigma.x(), b.tilt_sigma.y(),
                  b.range_pixels, b.amplitude_pixels);
    }
  }
  std::printf("\nlateral estimate against the fitted plane's normal (default sensor):\n");
  for (std::size_t d = 0; d < discs.size(); ++d) Regress(discs[d], default_rows[d]);
  return 0;
}
