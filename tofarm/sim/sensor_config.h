#pragma once
/// Settings of the simulated SR4000 sensor (the ToF sensor simulator of tof_sensor.h) and the
/// closed-form noise model they imply. docs/tof_model.md ("Sensor simulator") derives every
/// default and says what it was fitted to.
///
/// Units: electrons (e⁻) inside the pixel, counts after the ADC; lengths metres, angles
/// radians, times seconds unless a name carries a suffix (`_ms`, `_mm`, `_deg`).
///
/// Pixel model (per tap k = 0..3, capture convention of tofarm/tof/amcw.h):
///   mean electrons  N_k = S + N_amb + c_d·Σ_j S_j·sin(φ_j + k·π/2)
/// where S_j are the active-light electrons of the pixel's sub-rays (S = Σ_j S_j), φ_j their
/// round-trip phase 4π·f·r_j/c, c_d the demodulation contrast and N_amb the ambient electrons.
/// So the demodulated amplitude is A = c_d·|Σ_j S_j e^{iφ_j}| and the offset B = S + N_amb.

#include <string>
#include <vector>

#include "tofarm/common/yaml.h"

namespace tofarm::sim {

/// Integration time, ms, of the paper's "low integration time" captures (Figure 4 right):
/// the black retro-reflective discs at about 0.9 m are the brightest objects and do not
/// saturate. The paper gives no figure; this is the value chosen in docs/tof_model.md.
inline constexpr double kPaperLowIntegrationTimeMs = 0.5;
/// A "higher integration time" that saturates the discs (Figure 4 left): the 30 fps default.
inline constexpr double kPaperHighIntegrationTimeMs = 8.0;
/// Retro-reflective gain, relative to a white Lambertian surface at normal entrance, that
/// docs/tof_model.md recommends for the paper's black 3M Scotchlite 680 sheeting as the SR4000
/// sees it (its LEDs sit beside the lens, so the observation angle is ~2° at 0.9 m). This is
/// the `Material::reflectivity` a scene gives its retro-reflective discs.
inline constexpr double kBlackSheetingGain = 3.0;

/// The `camera.realism: sr4000` profile (issue #19, docs/tof_model.md "Realism"):
/// the common-mode range jitter per frame measured in the real SR4000 frames, mm;
inline constexpr double kSr4000RangeJitterMm = 1.1;
/// the mount wander (pan, tilt 1σ, µrad; correlation time, s): the camera's share of the
/// paper's Table 1 lateral scatter, bounded by its quietest point (point 4's 0.040–0.054 mm).
inline constexpr double kSr4000MountWanderPanUrad = 40;
inline constexpr double kSr4000MountWanderTiltUrad = 40;
inline constexpr double kSr4000MountWanderCorrelationTimeS = 2;

struct SensorConfig {
  /// Integration time of each of the four captures, ms. The default is the 30 fps setting at
  /// which a white wall at 2 m gives ≈ 4 mm 1σ (the SR4000 datasheet figure).
  double integration_time_ms = 8.0;
  /// Active-light electrons per tap per ms of integration from a white (albedo 1) Lambertian
  /// surface at 1 m seen at normal incidence: the product of LED power, optics and quantum
  /// efficiency. S = signal_electrons_per_ms · t · ρ·cos θ / r².
  double signal_electrons_per_ms = 20000;
  /// Fraction c_d of the active light that is modulated as seen by the demodulating pixel.
  double demodulation_contrast = 0.75;
  /// Ambient (room) light: electrons per tap per ms from a white surface; a surface of diffuse
  /// albedo ρ gives ρ times this, whatever its distance (radiance does not fall with range).
  double ambient_electrons_per_ms = 470;
  /// Read noise per tap, e⁻ rms (Gaussian, added after the full-well clip).
  double read_noise_electrons = 50;
  /// Poisson shot noise on the collected electrons (off only for noise-free tests).
  bool shot_noise = true;
  /// Charge a tap can hold; more is clipped.
  double full_well_electrons = 100000;
  /// ADC gain, counts per electron. The default puts 16-bit full scale (65535 counts) at
  /// 93.5 k e⁻, below the full well, so a saturated tap always reads exactly 65535.
  double conversion_gain_counts_per_electron = 0.70;
  /// ADC black level, counts: what a tap with no charge reads (keeps read noise off zero).
  double black_level_counts = 100;
  /// Sub-rays per pixel along each axis (n × n per pixel, a regular grid).
  int supersampling = 4;
  /// Edge refinement (issues #16, #18; docs/tof_model.md "Edge refinement"): after the n × n
  /// pass, the pixels whose sub-rays did not all see one surface (a silhouette, a disc's rim,
  /// a range step) and those beside a pixel that saw another material are rendered again with
  /// m × m sub-rays, m = edge_supersampling, so an edge's coverage is quantised to 1/m²
  /// instead of 1/n². 0: off (the default; the render is then exactly the n × n one);
  /// otherwise in (supersampling, 32].
  int edge_supersampling = 0;
  /// Single-bounce multipath (camera → surface Q → surface P → pixel of P), see tof_sensor.h.
  bool multipath = false;
  /// Pixel block size of the multipath virtual light sources (one source per block).
  int multipath_source_block_px = 8;
  /// Pixel block size of the multipath receivers (one indirect sum per block).
  int multipath_receiver_block_px = 4;
  /// Common-mode range jitter: every frame all pixels are shifted by one N(0, σ²) range, mm.
  double range_jitter_mm = 0.5;
  /// Slow wander of the camera's mount (issue #19): the camera turns by small pan (about y_C)
  /// and tilt (about x_C) angles that follow an Ornstein–Uhlenbeck process in the simulated
  /// time, stationary 1σ `mount_wander_pan_urad` / `mount_wander_tilt_urad` (µrad) and
  /// correlation time `mount_wander_correlation_time_s`. Applied as the sub-pixel image shift
  /// a small rotation makes (f·angle pixels). 0: off (the default).
  double mount_wander_pan_urad = 0;
  double mount_wander_tilt_urad = 0;
  double mount_wander_correlation_time_s = 10;

  /// Systematic range errors (issue #19; docs/tof_model.md "Systematic errors"), all off by
  /// default; `camera.systematic_errors: sr4000` turns on the set below with its values.
  /// Cyclic ("wiggling") error: Δd = offset + amplitude·sin(2π·d/period + phase), d the
  /// pixel's measured range (Chiabrando et al.'s sinusoidal SR4000 model), mm / mm / deg.
  double cyclic_offset_mm = 0;
  double cyclic_amplitude_mm = 0;
  double cyclic_period_mm = 1249.1;  // U/4 at 30 MHz (derived, docs/tof_model.md)
  double cyclic_phase_deg = 0;
  /// Amplitude-dependent offset: Δd = −k·log10(A / A_ref), A the pixel's demodulated
  /// amplitude in electrons: brighter pixels read shorter. k mm per decade.
  double amplitude_offset_mm_per_decade = 0;
  double amplitude_offset_reference_electrons = 10000;
  /// In-camera scattering: a fraction of each pixel's light (its complex signal, its offset)
  /// is spread over the image by a separable two-sided exponential PSF of length
  /// `scattering_length_px` (normalised), the rest stays: Z' = (1 − ε)·Z + ε·PSF ⊗ Z.
  double scattering_fraction = 0;
  double scattering_length_px = 15;
  /// Warm-up drift: Δd(t) = drift·exp(−(t + start)/τ), t the simulated time, start the time
  /// since power-on at t = 0; added to every pixel of the frame.
  double warm_up_drift_mm = 0;
  double warm_up_time_constant_s = 720;
  double warm_up_start_s = 0;
  /// Retro-reflective sheeting: relative gain (1 at 0°) against the entrance angle (between
  /// the ray and the surface normal), piecewise linear; angles strictly increasing in
  /// [0, 90] deg starting at 0, gains in [0, 1]. The default is the usual shape of glass-bead
  /// sheeting's entrance-angle curve (docs/tof_model.md).
  std::vector<double> retro_entrance_angles_deg{0, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  std::vector<double> retro_relative_gains{1.0, 0.98, 0.92, 0.82, 0.68, 0.50, 0.30, 0.13, 0.03, 0};
  /// Diffuse albedo of the retro-reflective sheeting: what it returns of light that does not
  /// come from the camera (ambient light, multipath).
  double retro_diffuse_reflectivity = 0.05;

  /// Throws std::invalid_argument naming the field (as its YAML key) when a value is out of
  /// range or the falloff table is malformed.
  void Validate() const;
  /// The integration time in seconds.
  double integration_time() const { return integration_time_ms * 1e-3; }
  /// Relative retro-reflective gain at entrance angle `angle` (rad), interpolated in the table.
  double RetroFalloff(double angle) const;
  /// Electrons at which the ADC reaches 65535 counts (or the full well, whichever is lower).
  double SaturationElectrons() const;
  bool has_mount_wander() const { return mount_wander_pan_urad > 0 || mount_wander_tilt_urad > 0; }
  /// True when a per-render systematic error (cyclic, amplitude, scattering) is on.
  bool has_render_errors() const {
    return cyclic_offset_mm != 0 || cyclic_amplitude_mm != 0 ||
           amplitude_offset_mm_per_decade != 0 || scattering_fraction > 0;
  }
  /// The range error (m) of a pixel of measured range `range` (m) and amplitude
  /// `amplitude_electrons`: the cyclic and the amplitude-dependent terms.
  double RangeError(double range, double amplitude_electrons) const;
  /// The warm-up drift (m) at simulated time `time_s`.
  double WarmUpDrift(double time_s) const;
  /// 1σ (rad) of the mean of `frames` consecutive samples, `frame_period_s` apart, of an
  /// Ornstein–Uhlenbeck angle of stationary 1σ `sigma` and this config's correlation time.
  double WanderSigmaOfAverage(double sigma, int frames, double frame_period_s) const;
};

/// Profiles of the scene key `camera.realism` (docs/scene.md): `ideal` (the defaults) or
/// `sr4000`, the effects issue #19 found the real camera has beyond its per-pixel noise (the
/// common-mode range jitter measured in the real frames, the mount wander fitted to Table 1).
void ApplyRealismProfile(const std::string& name, SensorConfig& config);
/// Profiles of `camera.systematic_errors`: `none` (the defaults) or `sr4000` (cyclic,
/// amplitude-dependent, scattering and warm-up errors at the values of docs/tof_model.md).
void ApplySystematicErrorsProfile(const std::string& name, SensorConfig& config);

/// Reads the sensor keys of a scene's `camera` map (docs/scene.md, "camera: sensor keys"):
/// `integration_time_ms`, `supersampling`, `edge_supersampling`, `multipath`, `multipath_source_block_px`,
/// `multipath_receiver_block_px`, `range_jitter_mm`, `signal` {`electrons_per_ms`,
/// `demodulation_contrast`}, `ambient` {`electrons_per_ms`}, `noise` {`read_noise_electrons`,
/// `shot_noise`, `full_well_electrons`, `conversion_gain_counts_per_electron`,
/// `black_level_counts`}, `retroreflector` {`entrance_angle_deg`, `relative_gain`,
/// `diffuse_reflectivity`}, and issue #19's `realism` and `systematic_errors` profiles
/// (applied first, so the keys beside them override their values), `mount_wander`
/// {`pan_urad`, `tilt_urad`, `correlation_time_s`}, `cyclic_error` {`amplitude_mm`,
/// `period_mm`, `phase_deg`, `offset_mm`}, `amplitude_error` {`mm_per_decade`,
/// `reference_electrons`}, `scattering` {`fraction`, `length_px`}, `warm_up` {`drift_mm`,
/// `time_constant_s`, `minutes_since_power_on`}. Absent keys keep the defaults. Does not check for unknown keys
/// (the scene reader does, since the map also holds the camera model's keys). Throws
/// std::invalid_argument naming the key on a wrong type or an out-of-range value.
SensorConfig ReadSensorConfig(const common::YamlNode& camera_node);

/// Expected electrons of one pixel.
struct PixelExpectation {
  double amplitude_electrons;  ///< A = c_d·S
  double offset_electrons;     ///< B = S + N_amb
};

/// The expected A and B of a pixel that sees a Lambertian surface of albedo `reflectivity` at
/// distance `distance` (m) and incidence angle with cosine `cos_incidence`, no multipath.
PixelExpectation ExpectedLambertianPixel(const SensorConfig& config, double reflectivity,
                                         double cos_incidence, double distance);

/// The 1σ range noise of one frame (tof_anchors.md §2, checked by Monte Carlo in the tests):
///   σ_d = c/(4π·f_mod) · √(B + σ_read²) / (√2·A),
/// with A, B and σ_read in electrons (shot-noise variance = mean holds in electrons, not in
/// counts). Metres.
double PredictedRangeSigma(double amplitude_electrons, double offset_electrons,
                           double read_noise_electrons, double modulation_frequency_hz);

/// The same for a pixel under `config`, including the common-mode jitter (added in
/// quadrature): what a pixel's temporal standard deviation over many frames should be.
double PredictedRangeSigma(const SensorConfig& config, const PixelExpectation& pixel,
                           double modulation_frequency_hz);

}  // namespace tofarm::sim
