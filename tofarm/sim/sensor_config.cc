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
  Check(multipath_source_block_px >= 1 && multipath_source_block_px <= 64,
        "multipath_source_block_px", "must be in [1, 64]");
  Check(multipath_receiver_block_px >= 1 && multipath_receiver_block_px <= 64,
        "multipath_receiver_block_px", "must be in [1, 64]");
  Check(range_jitter_mm >= 0 && range_jitter_mm <= 1000, "range_jitter_mm", "must be in [0, 1000]");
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

SensorConfig ReadSensorConfig(const YamlNode& camera_node) {
  SensorConfig c;
  const YamlNode& n = camera_node;
  c.integration_time_ms = n.Number("integration_time_ms", c.integration_time_ms, kIntegrationMs);
  c.supersampling = n.Integer("supersampling", c.supersampling, {1, 16});
  c.multipath = n.Bool("multipath", c.multipath);
  c.multipath_source_block_px =
      n.Integer("multipath_source_block_px", c.multipath_source_block_px, {1, 64});
  c.multipath_receiver_block_px =
      n.Integer("multipath_receiver_block_px", c.multipath_receiver_block_px, {1, 64});
  c.range_jitter_mm = n.Number("range_jitter_mm", c.range_jitter_mm, {0, 1000});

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
