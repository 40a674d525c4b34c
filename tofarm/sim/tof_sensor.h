#pragma once
/// The simulated SR4000: turns a world (a RayCaster) seen from a camera pose into the four
/// raw 16-bit captures a real sensor would deliver, so the same processing (tof::Demodulate)
/// runs on simulated and real captures. docs/tof_model.md ("Sensor simulator") gives the model
/// and the figures it was fitted to.
///
/// Two stages, so that many noisy frames of a static pose cost little more than one:
/// - Render() casts n × n sub-rays per pixel (SensorConfig::supersampling) through the camera
///   model, distortion included (each sub-pixel position is unprojected with
///   CameraModel::Unproject), and caches each pixel's expected electrons: the active light S,
///   the ambient light, and the phasor Σ_j S_j·e^{iφ_j} of its sub-rays with their own
///   round-trip phases φ_j = 4π·f·r_j/c, so a pixel on a depth edge mixes both surfaces (a
///   flying pixel) exactly as a real pixel does. Per sub-ray (light source at the camera):
///     Lambertian albedo ρ:      S_j ∝ ρ·cos θ / r²
///     retro-reflective gain G:  S_j ∝ G·falloff(θ) / r²
///   with θ the angle between the ray and the surface normal. With edge refinement
///   (SensorConfig::edge_supersampling = m > 0) the pixels whose n × n sub-rays did not all
///   see one surface, or that border an unmixed pixel of another material, are cast again with
///   m × m sub-rays (docs/tof_model.md "Edge refinement"). Optional single-bounce
///   multipath adds light that went camera → Q → P → pixel of P (virtual point lights on the
///   visible surfaces, Lambertian, no visibility test between P and Q; docs/tof_model.md).
/// - Capture() draws one noisy frame from the cache: per tap the mean of sensor_config.h,
///   Poisson shot noise (exact below 30 e⁻, Gaussian above), the full-well clip, read noise,
///   the ADC (gain, black level, rounding, 16-bit clip at 65535, which tof::Demodulate flags as
///   saturated), and a common-mode range jitter shared by all pixels of the frame.
/// - Optional (issue #19, docs/tof_model.md): the mount wander (a sub-pixel image shift that
///   follows an Ornstein–Uhlenbeck pan and tilt in the frames' time), and the systematic range
///   errors: cyclic, amplitude-dependent and scattering applied to the rendered signals
///   (effective_signals), the warm-up drift as a per-frame common offset.
/// Every random number comes from the sensor's own seeded generator: the same seed and the
/// same calls give bit-identical frames.

#include <cstdint>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/sim/normal_batch.h"
#include "tofarm/sim/ray_caster.h"
#include "tofarm/sim/sensor_config.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::sim {

/// One pixel's cached expectation, electrons per tap.
struct PixelSignal {
  double active = 0;   ///< S, active (modulated source) light
  double ambient = 0;  ///< ambient light
  double re = 0;       ///< Re Σ_j S_j·e^{iφ_j}
  double im = 0;       ///< Im Σ_j S_j·e^{iφ_j}
};

class TofSensor {
 public:
  /// Validates `config` (std::invalid_argument naming the field) and precomputes the
  /// sub-ray directions in frame C.
  TofSensor(tof::CameraModel camera, SensorConfig config, std::uint64_t seed);

  const tof::CameraModel& camera() const { return camera_; }
  const SensorConfig& config() const { return config_; }

  /// Casts every sub-ray from the camera at pose X_WC (frame C in world frame W) into
  /// `world` and caches the per-pixel signals. Replaces any previous render.
  void Render(const RayCaster& world, const common::RigidTransform& X_WC);
  bool has_render() const { return !signals_.empty(); }
  /// The cached signals of the last Render (index v·width + u); empty before the first.
  const std::vector<PixelSignal>& signals() const { return signals_; }
  /// The signals the captures are drawn from: signals() with the per-render systematic
  /// errors applied (scattering, cyclic and amplitude-dependent range errors), or signals()
  /// itself when they are off.
  const std::vector<PixelSignal>& effective_signals() const {
    return effective_.empty() ? signals_ : effective_;
  }
  /// Sub-rays cast by the last Render (for benchmarks), the edge refinement's included.
  std::int64_t rays_cast() const { return rays_cast_; }
  /// Pixels the last Render's edge refinement cast again (0 when it is off).
  std::size_t refined_pixel_count() const { return refined_pixels_; }

  /// Draws the next noisy frame of the rendered pose into `out` (resized as needed), taken at
  /// simulated time `time_s` (the mount wander and the warm-up drift follow it; without a
  /// time, 1/50 s after the previous frame). Throws std::logic_error when Render has not been
  /// called.
  void Capture(tof::RawCaptures& out, double time_s);
  void Capture(tof::RawCaptures& out);
  tof::RawCaptures Capture();
  /// The mount wander's current image shift (pixels, u and v), for tests.
  common::Vector2 wander_shift_px() const { return wander_shift_px_; }
  /// The noise-free captures (mean electrons through the ADC, rounded and clipped), without
  /// jitter. Throws std::logic_error when Render has not been called.
  tof::RawCaptures ExpectedCaptures() const;

  /// Pixels whose taps the last Render left to the exact per-tap model (Poisson below 30
  /// electrons, or a full-well clip within 8σ); the rest use the vectorised Gaussian path.
  std::size_t exact_pixel_count() const { return exact_pixels_.size(); }

  /// Changes the integration time (ms) of the following captures. Every cached signal is
  /// proportional to it (active and ambient light, multipath included), so the cache is
  /// rescaled rather than re-rendered. Throws std::invalid_argument naming the value when it
  /// is outside SensorConfig's (0, 1000] ms.
  void SetIntegrationTime(double integration_time_ms);

  /// Restarts the random sequence from `seed`.
  void Reseed(std::uint64_t seed);

 private:
  struct Hit;  // a pixel's representative hit, for multipath
  struct EdgeKey;  // what a pixel's n × n sub-rays saw, for the edge refinement
  // Casts the pixels the keys of the n × n pass flag again with edge_supersampling² sub-rays.
  void RefineEdges(const RayCaster& world, const common::RigidTransform& X_WC, const std::vector<EdgeKey>& keys);
  void AddMultipath(const std::vector<Hit>& hits);
  // Prepares the per-frame arrays below from signals_ (end of Render).
  void PrepareCapture();
  // One pixel's four taps by the exact (scalar) model: Tap() for each.
  void CapturePixelExact(std::size_t i, double c, double s, tof::RawCaptures& out);
  double Tap(double mean_electrons);
  std::uint16_t ToCounts(double electrons) const;

  tof::CameraModel camera_;
  SensorConfig config_;
  std::vector<common::Vector3> sub_rays_C_;  // n² unit directions per pixel, pixel-major
  // The edge refinement's pixel corner rays, (width + 1) × (height + 1), scaled to z = 1
  // (empty when it is off).
  std::vector<common::Vector3> corner_rays_C_;
  std::vector<PixelSignal> signals_;
  // signals_ with the per-render systematic errors (empty when they are off).
  std::vector<PixelSignal> effective_;
  void ApplyRenderErrors();
  // The mount wander: its angles (rad, pan and tilt), the time of the last frame, the image
  // shift it made, and the unshifted tap means it is applied to.
  double wander_pan_ = 0, wander_tilt_ = 0;
  double last_time_s_ = 0;
  bool has_time_ = false;
  common::Vector2 wander_shift_px_ = common::Vector2::Zero();
  std::vector<float> base_dc_, base_re_, base_im_;
  void AdvanceWander(double time_s);
  void ShiftTaps();
  std::int64_t rays_cast_ = 0;
  std::size_t refined_pixels_ = 0;
  std::uint64_t rng_[4];
  // Per-frame noise, vectorised: the taps' means as dc ± (re, im) rotated by the frame's
  // jitter (contrast applied), in single precision, and the pixels whose taps need the exact
  // model instead (a mean below the Gaussian's range, or within reach of the full well).
  std::vector<float> tap_dc_, tap_re_, tap_im_;
  std::vector<std::uint32_t> exact_pixels_;
  std::vector<float> normals_;
  NormalBatch normal_batch_;

  std::uint64_t NextBits();
  double NextUniform();  // (0, 1)
  double NextNormal();
};

}  // namespace tofarm::sim
