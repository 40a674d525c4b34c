#include "tofarm/sim/sensor_config.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tofarm/common/units.h"

namespace tofarm::sim {
namespace {

using common::Range;
using common::YamlNode;

constexpr Range kFraction{0, 1};
constexpr Range kContrast{0, 1, true};
constexpr Range kIntegrationMs{0, 1000, true};

void Check(bool ok, const std::string& key, const std::string& what) {
  if (!ok) throw std::invalid_argument("sensor config: " + key + ": " + what);
}

// Checks the falloff table; `fail` reports the key and the message.
template <typename Fail>
void CheckFalloffTable(const std::vector<double>& angles_deg, const std::vector<double>& gains,
                       Fail fail) {
  if (angles_deg.size() < 2) fail("entrance_angle_deg", "expected at least 2 angles");
  if (angles_deg.front() != 0) fail("entrance_angle_deg", "the first angle must be 0");
  for (std::size_t i = 0; i < angles_deg.size(); ++i) {
    if (!(angles_deg[i] >= 0 && angles_deg[i] <= 90)) {
      fail("entrance_angle_deg", "angles must lie in [0, 90]");
    }
    if (i > 0 && !(angles_deg[i] > angles_deg[i - 1])) {
      fail("entrance_angle_deg", "angles must be strictly increasing");
    }
  }
  if (gains.size() != angles_deg.size()) {
    fail("relative_gain", "expected " + std::to_string(angles_deg.size()) +
                              " gains (one per entrance angle), got " +
                              std::to_string(gains.size()));
  }
  for (double g : gains) {
    if (!(g >= 0 && g <= 1)) fail("relative_gain", "gains must lie in [0, 1]");
  }
}

}  // namespace

void SensorConfig::Validate() const {
  Check(integration_time_ms > 0 && integration_time_ms <= 1000, "integration_time_ms",
        "must be in (0, 1000]");
  Check(signal_electrons_per_ms >= 0 && std::isfinite(signal_electrons_per_ms),
        "signal.electrons_per_ms", "must be >= 0");
  Check(demodulation_contrast > 0 && demodulation_contrast <= 1, "signal.demodulation_contrast",
        "must be in (0, 1]");
  Check(ambient_electrons_per_ms >= 0 && std::isfinite(ambient_electrons_per_ms),
        "ambient.electrons_per_ms", "must be >= 0");
  Check(read_noise_electrons >= 0 && std::isfinite(read_noise_electrons),
        "noise.read_noise_electrons", "must be >= 0");
  Check(full_well_electrons > 0 && std::isfinite(full_well_electrons), "noise.full_well_electrons",
        "must be > 0");
  Check(conversion_gain_counts_per_electron > 0 && conversion_gain_counts_per_electron <= 1e3,
        "noise.conversion_gain_counts_per_electron", "must be in (0, 1000]");
  Check(black_level_counts >= 0 && black_level_counts < 65535, "noise.black_level_counts",
        "must be in [0, 65535)");
  Check(supersampling >= 1 && supersampling <= 16, "supersampling", "must be in [1, 16]");
  Check(edge_supersampling == 0 || (edge_supersampling > supersampling && edge_supersampling <= 32),
        "edge_supersampling",
        "must be 0 (off) or a whole number above supersampling (" + std::to_string(supersampling) +
            ") and at most 32, got " + std::to_string(edge_supersampling));
  Check(multipath_source_block_px >= 1 && multipath_source_block_px <= 64,
        "multipath_source_block_px", "must be in [1, 64]");
  Check(multipath_receiver_block_px >= 1 && multipath_receiver_block_px <= 64,
        "multipath_receiver_block_px", "must be in [1, 64]");
  Check(range_jitter_mm >= 0 && range_jitter_mm <= 1000, "range_jitter_mm", "must be in [0, 1000]");
  Check(mount_wander_pan_urad >= 0 && mount_wander_pan_urad <= 1e5, "mount_wander.pan_urad",
        "must be in [0, 100000]");
  Check(mount_wander_tilt_urad >= 0 && mount_wander_tilt_urad <= 1e5, "mount_wander.tilt_urad",
        "must be in [0, 100000]");
  Check(mount_wander_correlation_time_s > 0 && mount_wander_correlation_time_s <= 1e6,
        "mount_wander.correlation_time_s", "must be in (0, 1e6]");
  Check(std::abs(cyclic_offset_mm) <= 1000, "cyclic_error.offset_mm", "must be in [-1000, 1000]");
  Check(std::abs(cyclic_amplitude_mm) <= 1000, "cyclic_error.amplitude_mm",
        "must be in [-1000, 1000]");
  Check(cyclic_period_mm >= 10 && cyclic_period_mm <= 1e5, "cyclic_error.period_mm",
        "must be in [10, 100000]");
  Check(std::abs(cyclic_phase_deg) <= 360, "cyclic_error.phase_deg", "must be in [-360, 360]");
  Check(std::abs(amplitude_offset_mm_per_decade) <= 1000, "amplitude_error.mm_per_decade",
        "must be in [-1000, 1000]");
  Check(amplitude_offset_reference_electrons > 0 && amplitude_offset_reference_electrons <= 1e9,
        "amplitude_error.reference_electrons", "must be in (0, 1e9]");
  Check(scattering_fraction >= 0 && scattering_fraction < 1, "scattering.fraction",
        "must be in [0, 1)");
  Check(scattering_length_px >= 0.1 && scattering_length_px <= 1000, "scattering.length_px",
        "must be in [0.1, 1000]");
  Check(std::abs(warm_up_drift_mm) <= 1000, "warm_up.drift_mm", "must be in [-1000, 1000]");
  Check(warm_up_time_constant_s > 0 && warm_up_time_constant_s <= 1e6,
        "warm_up.time_constant_s", "must be in (0, 1e6]");
  Check(warm_up_start_s >= 0 && warm_up_start_s <= 1e7, "warm_up.minutes_since_power_on",
        "must be in [0, 166666]");
  Check(retro_diffuse_reflectivity >= 0 && retro_diffuse_reflectivity <= 1,
        "retroreflector.diffuse_reflectivity", "must be in [0, 1]");
  CheckFalloffTable(retro_entrance_angles_deg, retro_relative_gains,
                    [](const std::string& key, const std::string& what) {
                      Check(false, "retroreflector." + key, what);
                    });
}

double SensorConfig::RetroFalloff(double angle) const {
  const double a = common::RadToDeg(std::abs(angle));
  const auto& x = retro_entrance_angles_deg;
  const auto& y = retro_relative_gains;
  if (a >= x.back()) return y.back();
  const auto it = std::upper_bound(x.begin(), x.end(), a);
  const std::size_t i = static_cast<std::size_t>(it - x.begin());  // x[i-1] <= a < x[i]
  const double t = (a - x[i - 1]) / (x[i] - x[i - 1]);
  return y[i - 1] + t * (y[i] - y[i - 1]);
}

double SensorConfig::SaturationElectrons() const {
  return std::min(full_well_electrons,
                  (65535.0 - black_level_counts) / conversion_gain_counts_per_electron);
}

double SensorConfig::RangeError(double range, double amplitude_electrons) const {
  double e = cyclic_offset_mm;
  if (cyclic_amplitude_mm != 0) {
    e += cyclic_amplitude_mm *
         std::sin(2 * common::kPi * range * 1e3 / cyclic_period_mm + common::DegToRad(cyclic_phase_deg));
  }
  if (amplitude_offset_mm_per_decade != 0 && amplitude_electrons > 0) {
    e -= amplitude_offset_mm_per_decade *
         std::log10(amplitude_electrons / amplitude_offset_reference_electrons);
  }
  return e * 1e-3;
}

double SensorConfig::WarmUpDrift(double time_s) const {
  if (warm_up_drift_mm == 0) return 0;
  return warm_up_drift_mm * 1e-3 * std::exp(-(std::max(time_s, 0.0) + warm_up_start_s) /
                                            warm_up_time_constant_s);
}

double SensorConfig::WanderSigmaOfAverage(double sigma, int frames, double frame_period_s) const {
  if (frames < 1) return sigma;
  const double rho = std::exp(-frame_period_s / mount_wander_correlation_time_s);
  // Var(mean) = σ²/n² · (n + 2·Σ_{k=1}^{n−1} (n − k)·ρ^k) for an AR(1) of lag-one correlation ρ.
  double sum = frames, rk = 1;
  for (int k = 1; k < frames; ++k) {
    rk *= rho;
    sum += 2.0 * (frames - k) * rk;
  }
  return sigma * std::sqrt(sum) / frames;
}

void ApplyRealismProfile(const std::string& name, SensorConfig& c) {
  if (name == "ideal") return;
  if (name != "sr4000") throw std::invalid_argument("sensor config: realism: unknown profile " + name);
  c.range_jitter_mm = kSr4000RangeJitterMm;
  c.mount_wander_pan_urad = kSr4000MountWanderPanUrad;
  c.mount_wander_tilt_urad = kSr4000MountWanderTiltUrad;
  c.mount_wander_correlation_time_s = kSr4000MountWanderCorrelationTimeS;
}

void ApplySystematicErrorsProfile(const std::string& name, SensorConfig& c) {
  if (name == "none") return;
  if (name != "sr4000") {
    throw std::invalid_argument("sensor config: systematic_errors: unknown profile " + name);
  }
  c.cyclic_amplitude_mm = 5;
  c.cyclic_period_mm = 1249.1;
  c.cyclic_phase_deg = 0;
  c.amplitude_offset_mm_per_decade = 5;
  c.amplitude_offset_reference_electrons = 10000;
  c.scattering_fraction = 0.02;
  c.scattering_length_px = 15;
  c.warm_up_drift_mm = 5;
  c.warm_up_time_constant_s = 720;
  c.warm_up_start_s = 0;
}

SensorConfig ReadSensorConfig(const YamlNode& camera_node) {
  SensorConfig c;
  const YamlNode& n = camera_node;
  ApplyRealismProfile(n.String("realism", "ideal", {"ideal", "sr4000"}), c);
  ApplySystematicErrorsProfile(n.String("systematic_errors", "none", {"none", "sr4000"}), c);
  c.integration_time_ms = n.Number("integration_time_ms", c.integration_time_ms, kIntegrationMs);
  c.supersampling = n.Integer("supersampling", c.supersampling, {1, 16});
  c.edge_supersampling = n.Integer("edge_supersampling", c.edge_supersampling, {0, 32});
  if (c.edge_supersampling != 0 && c.edge_supersampling <= c.supersampling) {
    n.Fail("edge_supersampling", "must be 0 (off) or above supersampling (" + std::to_string(c.supersampling) +
                                     "): the edge pixels are rendered again with more sub-rays, got " +
                                     std::to_string(c.edge_supersampling));
  }
  c.multipath = n.Bool("multipath", c.multipath);
  c.multipath_source_block_px =
      n.Integer("multipath_source_block_px", c.multipath_source_block_px, {1, 64});
  c.multipath_receiver_block_px =
      n.Integer("multipath_receiver_block_px", c.multipath_receiver_block_px, {1, 64});
  c.range_jitter_mm = n.Number("range_jitter_mm", c.range_jitter_mm, {0, 1000});

  const YamlNode wander = n.Map("mount_wander");
  c.mount_wander_pan_urad = wander.Number("pan_urad", c.mount_wander_pan_urad, {0, 1e5});
  c.mount_wander_tilt_urad = wander.Number("tilt_urad", c.mount_wander_tilt_urad, {0, 1e5});
  c.mount_wander_correlation_time_s =
      wander.Number("correlation_time_s", c.mount_wander_correlation_time_s, {0, 1e6, true});

  const YamlNode cyclic = n.Map("cyclic_error");
  c.cyclic_offset_mm = cyclic.Number("offset_mm", c.cyclic_offset_mm, {-1000, 1000});
  c.cyclic_amplitude_mm = cyclic.Number("amplitude_mm", c.cyclic_amplitude_mm, {-1000, 1000});
  c.cyclic_period_mm = cyclic.Number("period_mm", c.cyclic_period_mm, {10, 1e5});
  c.cyclic_phase_deg = cyclic.Number("phase_deg", c.cyclic_phase_deg, {-360, 360});
  const YamlNode amplitude = n.Map("amplitude_error");
  c.amplitude_offset_mm_per_decade =
      amplitude.Number("mm_per_decade", c.amplitude_offset_mm_per_decade, {-1000, 1000});
  c.amplitude_offset_reference_electrons = amplitude.Number(
      "reference_electrons", c.amplitude_offset_reference_electrons, {0, 1e9, true});
  const YamlNode scattering = n.Map("scattering");
  c.scattering_fraction = scattering.Number("fraction", c.scattering_fraction, {0, 0.999});
  c.scattering_length_px = scattering.Number("length_px", c.scattering_length_px, {0.1, 1000});
  const YamlNode warm_up = n.Map("warm_up");
  c.warm_up_drift_mm = warm_up.Number("drift_mm", c.warm_up_drift_mm, {-1000, 1000});
  c.warm_up_time_constant_s =
      warm_up.Number("time_constant_s", c.warm_up_time_constant_s, {0, 1e6, true});
  c.warm_up_start_s =
      60 * warm_up.Number("minutes_since_power_on", c.warm_up_start_s / 60, {0, 166666});

  const YamlNode signal = n.Map("signal");
  c.signal_electrons_per_ms =
      signal.Number("electrons_per_ms", c.signal_electrons_per_ms, {0, 1e12});
  c.demodulation_contrast =
      signal.Number("demodulation_contrast", c.demodulation_contrast, kContrast);

  const YamlNode ambient = n.Map("ambient");
  c.ambient_electrons_per_ms =
      ambient.Number("electrons_per_ms", c.ambient_electrons_per_ms, {0, 1e12});

  const YamlNode noise = n.Map("noise");
  c.read_noise_electrons = noise.Number("read_noise_electrons", c.read_noise_electrons, {0, 1e6});
  c.shot_noise = noise.Bool("shot_noise", c.shot_noise);
  c.full_well_electrons =
      noise.Number("full_well_electrons", c.full_well_electrons, {0, 1e12, true});
  c.conversion_gain_counts_per_electron =
      noise.Number("conversion_gain_counts_per_electron", c.conversion_gain_counts_per_electron,
                   {0, 1000, true});
  c.black_level_counts = noise.Number("black_level_counts", c.black_level_counts, {0, 65534});

  const YamlNode retro = n.Map("retroreflector");
  c.retro_entrance_angles_deg =
      retro.Numbers("entrance_angle_deg", c.retro_entrance_angles_deg, {0, 90});
  c.retro_relative_gains = retro.Numbers("relative_gain", c.retro_relative_gains, kFraction);
  c.retro_diffuse_reflectivity =
      retro.Number("diffuse_reflectivity", c.retro_diffuse_reflectivity, kFraction);
  CheckFalloffTable(
      c.retro_entrance_angles_deg, c.retro_relative_gains,
      [&](const std::string& key, const std::string& what) { retro.Fail(key, what); });
  c.Validate();
  return c;
}

PixelExpectation ExpectedLambertianPixel(const SensorConfig& config, double reflectivity,
                                         double cos_incidence, double distance) {
  const double t = config.integration_time_ms;
  const double s =
      config.signal_electrons_per_ms * t * reflectivity * cos_incidence / (distance * distance);
  const double ambient = config.ambient_electrons_per_ms * t * reflectivity;
  return {config.demodulation_contrast * s, s + ambient};
}

double PredictedRangeSigma(double amplitude_electrons, double offset_electrons,
                           double read_noise_electrons, double modulation_frequency_hz) {
  const double k = common::kSpeedOfLight / (4 * common::kPi * modulation_frequency_hz);
  return k * std::sqrt(offset_electrons + read_noise_electrons * read_noise_electrons) /
         (std::sqrt(2.0) * amplitude_electrons);
}

double PredictedRangeSigma(const SensorConfig& config, const PixelExpectation& pixel,
                           double modulation_frequency_hz) {
  const double shot = PredictedRangeSigma(pixel.amplitude_electrons, pixel.offset_electrons,
                                          config.read_noise_electrons, modulation_frequency_hz);
  const double jitter = config.range_jitter_mm * 1e-3;
  return std::sqrt(shot * shot + jitter * jitter);
}

}  // namespace tofarm::sim
