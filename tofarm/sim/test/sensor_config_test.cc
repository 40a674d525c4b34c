#include "tofarm/sim/sensor_config.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "tofarm/common/units.h"
#include "tofarm/tof/sr4000_file.h"

namespace tofarm::sim {
namespace {

using common::YamlNode;

// Reads the `camera` map of a scene-like document and returns the error message.
std::string ErrorOf(const std::string& camera_yaml) {
  const YamlNode root = YamlNode::LoadString("camera: " + camera_yaml, "scene.yaml");
  try {
    ReadSensorConfig(root.Map("camera"));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(SensorConfigTest, DefaultsAreValid) {
  const SensorConfig c;
  EXPECT_NO_THROW(c.Validate());
  // The ADC clips before the well is full, so saturated taps read exactly 65535.
  EXPECT_LT(c.SaturationElectrons(), c.full_well_electrons);
  EXPECT_NEAR(c.SaturationElectrons(), (65535 - 100) / 0.7, 1e-6);
}

TEST(SensorConfigTest, ReadsEveryKey) {
  const YamlNode root = YamlNode::LoadString(R"(camera:
  integration_time_ms: 0.9
  supersampling: 3
  edge_supersampling: 12
  multipath: true
  multipath_source_block_px: 6
  multipath_receiver_block_px: 2
  range_jitter_mm: 0.25
  signal: {electrons_per_ms: 12345, demodulation_contrast: 0.6}
  ambient: {electrons_per_ms: 10}
  noise: {read_noise_electrons: 20, shot_noise: false, full_well_electrons: 2.0e5,
          conversion_gain_counts_per_electron: 0.3, black_level_counts: 50}
  retroreflector: {entrance_angle_deg: [0, 45, 90], relative_gain: [1, 0.5, 0.1],
                   diffuse_reflectivity: 0.2}
)",
                                             "scene.yaml");
  const SensorConfig c = ReadSensorConfig(root.Map("camera"));
  EXPECT_NO_THROW(root.CheckAllKeysUsed());
  EXPECT_EQ(c.integration_time_ms, 0.9);
  EXPECT_EQ(c.supersampling, 3);
  EXPECT_EQ(c.edge_supersampling, 12);
  EXPECT_TRUE(c.multipath);
  EXPECT_EQ(c.multipath_source_block_px, 6);
  EXPECT_EQ(c.multipath_receiver_block_px, 2);
  EXPECT_EQ(c.range_jitter_mm, 0.25);
  EXPECT_EQ(c.signal_electrons_per_ms, 12345);
  EXPECT_EQ(c.demodulation_contrast, 0.6);
  EXPECT_EQ(c.ambient_electrons_per_ms, 10);
  EXPECT_EQ(c.read_noise_electrons, 20);
  EXPECT_FALSE(c.shot_noise);
  EXPECT_EQ(c.full_well_electrons, 2e5);
  EXPECT_EQ(c.conversion_gain_counts_per_electron, 0.3);
  EXPECT_EQ(c.black_level_counts, 50);
  EXPECT_EQ(c.retro_entrance_angles_deg, (std::vector<double>{0, 45, 90}));
  EXPECT_EQ(c.retro_relative_gains, (std::vector<double>{1, 0.5, 0.1}));
  EXPECT_EQ(c.retro_diffuse_reflectivity, 0.2);
  EXPECT_NEAR(c.RetroFalloff(common::DegToRad(22.5)), 0.75, 1e-12);
  EXPECT_NEAR(c.RetroFalloff(common::DegToRad(90)), 0.1, 1e-12);
}

TEST(SensorConfigTest, ProfilesSetTheirValuesAndKeysOverrideThem) {
  const YamlNode none = YamlNode::LoadString("camera: {}", "scene.yaml");
  const SensorConfig d = ReadSensorConfig(none.Map("camera"));
  EXPECT_FALSE(d.has_mount_wander());
  EXPECT_FALSE(d.has_render_errors());
  EXPECT_EQ(d.warm_up_drift_mm, 0);
  EXPECT_EQ(d.range_jitter_mm, 0.5);
  const YamlNode root = YamlNode::LoadString(R"(camera:
  realism: sr4000
  systematic_errors: sr4000
  mount_wander: {tilt_urad: 7}
  cyclic_error: {amplitude_mm: 2, phase_deg: 30, offset_mm: -1}
  amplitude_error: {mm_per_decade: 3, reference_electrons: 500}
  scattering: {length_px: 4}
  warm_up: {minutes_since_power_on: 10}
)",
                                             "scene.yaml");
  const SensorConfig c = ReadSensorConfig(root.Map("camera"));
  EXPECT_NO_THROW(root.CheckAllKeysUsed());
  EXPECT_EQ(c.range_jitter_mm, kSr4000RangeJitterMm);
  EXPECT_EQ(c.mount_wander_pan_urad, kSr4000MountWanderPanUrad);
  EXPECT_EQ(c.mount_wander_tilt_urad, 7);
  EXPECT_EQ(c.cyclic_amplitude_mm, 2);
  EXPECT_EQ(c.cyclic_offset_mm, -1);
  EXPECT_EQ(c.cyclic_phase_deg, 30);
  EXPECT_EQ(c.cyclic_period_mm, 1249.1);
  EXPECT_EQ(c.amplitude_offset_mm_per_decade, 3);
  EXPECT_EQ(c.amplitude_offset_reference_electrons, 500);
  EXPECT_EQ(c.scattering_fraction, 0.02);
  EXPECT_EQ(c.scattering_length_px, 4);
  EXPECT_EQ(c.warm_up_drift_mm, 5);
  EXPECT_EQ(c.warm_up_start_s, 600);
  // The error model: cyclic plus amplitude terms, and the drift's exponential.
  EXPECT_NEAR(c.RangeError(1.0, 500), 1e-3 * (-1 + 2 * std::sin(2 * common::kPi * 1000 / 1249.1 +
                                                                 common::DegToRad(30))),
              1e-12);
  EXPECT_NEAR(c.RangeError(1.0, 5000) - c.RangeError(1.0, 500), -3e-3, 1e-12);
  EXPECT_NEAR(c.WarmUpDrift(120), 5e-3 * std::exp(-720.0 / 720), 1e-12);
  // The mean of n samples of a slow wander keeps its σ; of a fast one, falls as 1/√n.
  EXPECT_NEAR(c.WanderSigmaOfAverage(1.0, 50, 1e-6), 1.0, 1e-3);
  SensorConfig fast = c;
  fast.mount_wander_correlation_time_s = 1e-6;
  EXPECT_NEAR(fast.WanderSigmaOfAverage(1.0, 50, 0.02), 1 / std::sqrt(50.0), 1e-6);
  for (const char* bad : {"camera: {realism: perfect}", "camera: {systematic_errors: all}",
                          "camera: {scattering: {fraction: 1.5}}",
                          "camera: {mount_wander: {correlation_time_s: 0}}"}) {
    const YamlNode b = YamlNode::LoadString(bad, "scene.yaml");
    EXPECT_THROW(ReadSensorConfig(b.Map("camera")), std::invalid_argument) << bad;
  }
}

TEST(SensorConfigTest, LeavesOtherKeysToTheSceneReader) {
  // The camera map also holds the camera model's and the pose's keys: not rejected here,
  // but still reported by the scene reader's CheckAllKeysUsed.
  const YamlNode root = YamlNode::LoadString(
      "camera: {position_mm: [0, 0, 0], noise: {read_noise_electron: 3}}", "scene.yaml");
  EXPECT_NO_THROW(ReadSensorConfig(root.Map("camera")));
  try {
    root.CheckAllKeysUsed();
    FAIL() << "unknown keys were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera."), std::string::npos) << e.what();
  }
}

TEST(SensorConfigTest, ErrorsNameTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{integration_time_ms: 0}", "camera.integration_time_ms"},
      {"{integration_time_ms: fast}", "camera.integration_time_ms"},
      {"{supersampling: 0}", "camera.supersampling"},
      {"{supersampling: 2.5}", "camera.supersampling"},
      {"{edge_supersampling: 4}", "camera.edge_supersampling"},  // not above supersampling (4)
      {"{supersampling: 8, edge_supersampling: 6}", "camera.edge_supersampling"},
      {"{edge_supersampling: 33}", "camera.edge_supersampling"},
      {"{edge_supersampling: -1}", "camera.edge_supersampling"},
      {"{multipath: 3}", "camera.multipath"},
      {"{multipath_source_block_px: 0}", "camera.multipath_source_block_px"},
      {"{multipath_receiver_block_px: 65}", "camera.multipath_receiver_block_px"},
      {"{range_jitter_mm: -1}", "camera.range_jitter_mm"},
      {"{signal: 3}", "camera.signal"},
      {"{signal: {electrons_per_ms: -5}}", "camera.signal.electrons_per_ms"},
      {"{signal: {demodulation_contrast: 0}}", "camera.signal.demodulation_contrast"},
      {"{signal: {demodulation_contrast: 1.5}}", "camera.signal.demodulation_contrast"},
      {"{ambient: {electrons_per_ms: [1]}}", "camera.ambient.electrons_per_ms"},
      {"{noise: {read_noise_electrons: -1}}", "camera.noise.read_noise_electrons"},
      {"{noise: {shot_noise: maybe}}", "camera.noise.shot_noise"},
      {"{noise: {full_well_electrons: 0}}", "camera.noise.full_well_electrons"},
      {"{noise: {conversion_gain_counts_per_electron: 0}}",
       "camera.noise.conversion_gain_counts_per_electron"},
      {"{noise: {black_level_counts: 70000}}", "camera.noise.black_level_counts"},
      {"{retroreflector: {entrance_angle_deg: [0, 100]}}",
       "camera.retroreflector.entrance_angle_deg"},
      {"{retroreflector: {entrance_angle_deg: [0, 40, 30]}}",
       "camera.retroreflector.entrance_angle_deg"},
      {"{retroreflector: {entrance_angle_deg: [5, 40]}}",
       "camera.retroreflector.entrance_angle_deg"},
      {"{retroreflector: {relative_gain: [1, 0.5]}}", "camera.retroreflector.relative_gain"},
      {"{retroreflector: {relative_gain: [1, 2, 1, 1, 1, 1, 1, 1, 1, 1]}}",
       "camera.retroreflector.relative_gain"},
      {"{retroreflector: {diffuse_reflectivity: 1.2}}",
       "camera.retroreflector.diffuse_reflectivity"},
  };
  for (const auto& [yaml, key] : cases) {
    const std::string message = ErrorOf(yaml);
    EXPECT_NE(message.find("scene.yaml: " + key), std::string::npos)
        << yaml << " gave '" << message << "'";
  }
}

TEST(SensorConfigTest, ValidateNamesTheField) {
  SensorConfig c;
  c.supersampling = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = SensorConfig{};
  c.edge_supersampling = c.supersampling;  // must be 0 or above it
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c.edge_supersampling = 16;
  EXPECT_NO_THROW(c.Validate());
  c = SensorConfig{};
  c.retro_relative_gains.pop_back();
  try {
    c.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("retroreflector.relative_gain"), std::string::npos);
  }
}

TEST(SensorConfigTest, PredictedSigmaFormula) {
  // c/(4π·30 MHz) = 0.7948 m/rad; σ_φ = √(B + σ_r²)/(√2·A).
  const double k = common::kSpeedOfLight / (4 * common::kPi * 30e6);
  EXPECT_NEAR(PredictedRangeSigma(2000, 10000, 0, 30e6), k * 100 / (std::sqrt(2.0) * 2000), 1e-12);
  EXPECT_NEAR(PredictedRangeSigma(1000, 700, 30, 30e6), k * 40 / (std::sqrt(2.0) * 1000), 1e-12);
  // Doubling the frequency halves the noise.
  EXPECT_NEAR(PredictedRangeSigma(1000, 700, 30, 60e6),
              0.5 * PredictedRangeSigma(1000, 700, 30, 30e6), 1e-12);
}

TEST(SensorConfigTest, DatasheetPointWithTheDefaults) {
  // A white wall at 2 m, normal incidence, default (30 fps) integration time: ≈ 4 mm.
  const SensorConfig c;
  const PixelExpectation p = ExpectedLambertianPixel(c, 1.0, 1.0, 2.0);
  const double sigma = PredictedRangeSigma(c, p, 30e6);
  std::printf("white wall at 2 m: A = %.0f e-, B = %.0f e-, sigma = %.2f mm\n",
              p.amplitude_electrons, p.offset_electrons, sigma * 1e3);
  EXPECT_NEAR(sigma, 4e-3, 0.2e-3);
  // And it does not saturate: the brightest tap B + A is below the ADC's full scale.
  EXPECT_LT(p.offset_electrons + p.amplitude_electrons, c.SaturationElectrons());
}

// ---------------------------------------------------------------------------------------------
// Fitted to reality: the real SR4000 frames of ../shared/data/sr4000 (tof::ReadSr4000File).

// A real pixel's statistics over the four frames of one scene.
struct RealPixel {
  double raw_amplitude;  // the file's amplitude / d² (undoing the distance compensation)
  double distance;       // mean radial distance, m
  double sigma;          // temporal std of the radial distance, n − 1, m
};

// Median of a 4-sample standard deviation of Gaussian data, in units of σ:
// √(median(χ²₃)/3) with median(χ²₃) = 2.365974.
constexpr double kMedianStdOf4 = 0.888074;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Bin {
  int index;  // half-octaves of raw amplitude: floor(2·log2(raw))
  std::vector<const RealPixel*> pixels;
  double real_sigma = 0;
};

// The simulator's predicted σ for a real pixel, given the scale `electrons_per_unit` from the
// file's raw amplitude units to electrons: A = scale·raw; the surface's albedo (at normal
// incidence) follows from A and d, and with it the ambient light; then B = S + ambient.
double Predicted(const SensorConfig& c, const RealPixel& p, double electrons_per_unit) {
  const double a = electrons_per_unit * p.raw_amplitude;
  const double s = a / c.demodulation_contrast;
  const double albedo =
      s * p.distance * p.distance / (c.signal_electrons_per_ms * c.integration_time_ms);
  const double b = s + c.ambient_electrons_per_ms * c.integration_time_ms * albedo;
  return PredictedRangeSigma(c, {a, b}, 30e6);
}

// Worst |log(real/predicted)| over the bins at the best scale; fills the ratios.
double FitScale(const SensorConfig& c, const std::vector<Bin>& bins, double& best_scale,
                std::vector<double>& predicted) {
  // The predicted median of a bin, from at most 500 of its pixels (an even subsample).
  auto bin_prediction = [&](const Bin& b, double scale) {
    std::vector<double> pred;
    const std::size_t stride = b.pixels.size() / 500 + 1;
    for (std::size_t i = 0; i < b.pixels.size(); i += stride) {
      pred.push_back(Predicted(c, *b.pixels[i], scale));
    }
    return Median(pred);
  };
  auto worst_at = [&](double log_scale, double bound) {
    double worst = 0;
    for (const Bin& b : bins) {
      worst = std::max(
          worst, std::abs(std::log(b.real_sigma / bin_prediction(b, std::pow(10.0, log_scale)))));
      if (worst > bound) break;
    }
    return worst;
  };
  // Coarse then fine search of log10(scale) (the worst-bin error is not smooth).
  double best = 1e9, best_log = 0;
  for (double l = -2; l <= 4; l += 0.02) {
    const double w = worst_at(l, best);
    if (w < best) best = w, best_log = l;
  }
  const double coarse = best_log;
  for (double l = coarse - 0.02; l <= coarse + 0.02; l += 0.0005) {
    const double w = worst_at(l, best);
    if (w < best) best = w, best_log = l;
  }
  best_scale = std::pow(10.0, best_log);
  predicted.clear();
  for (const Bin& b : bins) predicted.push_back(bin_prediction(b, best_scale));
  return best;
}

std::vector<Bin> MakeBins(const std::vector<RealPixel>& pixels, int min_count, double max_sigma) {
  std::map<int, Bin> by_index;
  for (const RealPixel& p : pixels) {
    const int index = static_cast<int>(std::floor(2 * std::log2(p.raw_amplitude)));
    auto& b = by_index[index];
    b.index = index;
    b.pixels.push_back(&p);
  }
  std::vector<Bin> bins;
  for (auto& [index, b] : by_index) {
    if (static_cast<int>(b.pixels.size()) < min_count) continue;
    std::vector<double> s;
    for (const RealPixel* p : b.pixels) s.push_back(p->sigma);
    b.real_sigma = Median(s) / kMedianStdOf4;
    if (b.real_sigma > max_sigma) continue;
    bins.push_back(std::move(b));
  }
  return bins;
}

// Pixels of the four scenes with raw amplitude = file amplitude / d².
std::vector<RealPixel> LoadRealPixels(const std::filesystem::path& dir) {
  std::vector<RealPixel> pixels;
  for (int scene = 1; scene <= 4; ++scene) {
    std::vector<tof::Frame> frames;
    for (int k = 1; k <= 4; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "Y%d/frm_%04d.dat", scene, k);
      frames.push_back(tof::ReadSr4000File(dir / name));
    }
    for (int i = 0; i < frames[0].pixel_count(); ++i) {
      double r[4], amplitude = 0;
      for (int k = 0; k < 4; ++k) {
        const tof::Frame& f = frames[static_cast<std::size_t>(k)];
        r[k] = f.distance[i];  // radial, m (NaN where the file has no point)
        amplitude += f.amplitude[i] / 4.0;
      }
      const double mean = (r[0] + r[1] + r[2] + r[3]) / 4;
      double var = 0;
      for (double v : r) var += (v - mean) * (v - mean);
      // Inside the unambiguous range and away from the camera; a measured amplitude.
      if (!(mean > 0.5 && mean < 4.5) || !(amplitude > 0)) continue;
      pixels.push_back({amplitude / (mean * mean), mean, std::sqrt(var / 3)});
    }
  }
  return pixels;
}

TEST(SensorConfigTest, FittedToRealSr4000Frames) {
  const char* env = std::getenv("TOFARM_SHARED_DIR");
  const std::filesystem::path dir =
      std::filesystem::path(env != nullptr ? env : "../shared") / "data" / "sr4000";
  if (!std::filesystem::exists(dir / "Y1" / "frm_0001.dat")) {
    GTEST_SKIP() << "no real SR4000 frames at " << dir;
  }
  SensorConfig realistic;
  ApplyRealismProfile("sr4000", realistic);
  for (const SensorConfig& config : {SensorConfig{}, realistic}) {
  std::printf("range jitter %.1f mm:\n", config.range_jitter_mm);
  // Bins of half an octave of raw amplitude with at least 200 pixels, whose noise is in the
  // Gaussian regime of the formula (σ ≤ 150 mm, i.e. σ_φ ≤ 0.19 rad; beyond it the phase
  // wraps and the distance distribution is no longer Gaussian).
  constexpr int kMinCount = 200;
  constexpr double kMaxSigma = 0.150;
  const std::vector<RealPixel> pixels = LoadRealPixels(dir);
  const std::vector<Bin> bins = MakeBins(pixels, kMinCount, kMaxSigma);
  ASSERT_GE(bins.size(), 6u);
  double scale = 0;
  std::vector<double> predicted;
  const double worst = FitScale(config, bins, scale, predicted);
  std::printf("fitted scale: %.3f e- per raw amplitude unit (amplitude / d^2)\n", scale);
  std::printf("%-18s %7s %12s %12s %7s\n", "raw amplitude", "pixels", "real sigma", "predicted",
              "ratio");
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const double lo = std::pow(2.0, bins[b].index / 2.0),
                 hi = std::pow(2.0, (bins[b].index + 1) / 2.0);
    const double ratio = bins[b].real_sigma / predicted[b];
    std::printf("[%6.1f, %6.1f)   %7zu %9.1f mm %9.1f mm %7.3f\n", lo, hi, bins[b].pixels.size(),
                bins[b].real_sigma * 1e3, predicted[b] * 1e3, ratio);
    // ±15 % (issue #19); every bin measured within ±12 % (docs/tof_model.md).
    EXPECT_GT(ratio, 0.85) << "bin " << lo;
    EXPECT_LT(ratio, 1.15) << "bin " << lo;
  }
  std::printf("worst ratio factor %.3f\n", std::exp(worst));
  if (config.range_jitter_mm != 0.5) continue;

  // The file's amplitude is distance-compensated (≈ raw·d²): without undoing it, the same
  // model cannot fit the bins.
  std::vector<RealPixel> uncompensated = pixels;
  for (RealPixel& p : uncompensated) p.raw_amplitude *= p.distance * p.distance;
  const std::vector<Bin> bins0 = MakeBins(uncompensated, kMinCount, kMaxSigma);
  double scale0 = 0;
  const double worst0 = FitScale(config, bins0, scale0, predicted);
  std::printf("without undoing the d^2 compensation: worst ratio factor %.3f\n", std::exp(worst0));
  EXPECT_GT(std::exp(worst0), 1.3);
  }
}

// The common-mode range jitter of the real frames (issue #19): per frame, the mean over the
// pixels of each pixel's deviation from its four-frame mean. With a common offset J_k and
// independent pixel noise, Σ_k m_k² / 3 estimates σ_J² + mean(σ_i²)/N; pooled over the four
// scenes (12 degrees of freedom, ±20 % 1σ).
TEST(SensorConfigTest, CommonModeJitterOfTheRealFrames) {
  const char* env = std::getenv("TOFARM_SHARED_DIR");
  const std::filesystem::path dir =
      std::filesystem::path(env != nullptr ? env : "../shared") / "data" / "sr4000";
  if (!std::filesystem::exists(dir / "Y1" / "frm_0001.dat")) {
    GTEST_SKIP() << "no real SR4000 frames at " << dir;
  }
  double pooled = 0;
  for (int scene = 1; scene <= 4; ++scene) {
    std::vector<tof::Frame> frames;
    for (int k = 1; k <= 4; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "Y%d/frm_%04d.dat", scene, k);
      frames.push_back(tof::ReadSr4000File(dir / name));
    }
    double m[4] = {0, 0, 0, 0}, var_sum = 0;
    int n = 0;
    for (int i = 0; i < frames[0].pixel_count(); ++i) {
      double r[4];
      for (int k = 0; k < 4; ++k) r[k] = frames[static_cast<std::size_t>(k)].distance[i];
      const double mean = (r[0] + r[1] + r[2] + r[3]) / 4;
      double var = 0;
      for (double v : r) var += (v - mean) * (v - mean) / 3;
      // The fit's pixels, in the Gaussian regime (σ ≤ 150 mm).
      if (!(mean > 0.5 && mean < 4.5) || !(var < 0.150 * 0.150)) continue;
      for (int k = 0; k < 4; ++k) m[k] += r[k] - mean;
      var_sum += var;
      ++n;
    }
    ASSERT_GT(n, 1000);
    double sum2 = 0;
    for (double& v : m) sum2 += (v / n) * (v / n);
    const double jitter2 = sum2 / 3 - var_sum / n / n;
    std::printf("Y%d: %d pixels, frame offsets %.2f %.2f %.2f %.2f mm, jitter %.2f mm\n", scene,
                n, 1e3 * m[0] / n, 1e3 * m[1] / n, 1e3 * m[2] / n, 1e3 * m[3] / n,
                1e3 * std::sqrt(std::max(jitter2, 0.0)));
    pooled += jitter2 / 4;
  }
  const double jitter = std::sqrt(pooled);
  std::printf("pooled common-mode jitter %.2f mm (realism profile: %.2f mm)\n", jitter * 1e3,
              kSr4000RangeJitterMm);
  EXPECT_NEAR(jitter * 1e3, kSr4000RangeJitterMm, 0.05);
}

}  // namespace
}  // namespace tofarm::sim
