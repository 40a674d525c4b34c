#pragma once
/// The Cramér–Rao bound on a flat disc's centre measured by a range camera, for judging how
/// close a centroid estimator comes to the best precision the frame's noise allows
/// (docs/targets.md, "Cramér–Rao bound").
///
/// Measurement model, per pixel i of a window around the disc (frame C, metres):
///   amplitude  A_i = b + A₀ · f_i(c, n, r, g)   with noise σ_A,i (independent),
///   range      d_i = t_i(c, n)                   with noise σ_d,i (independent), for the pixels
///                                                the disc covers fully (no flying pixel),
///   plus a range offset common to all pixels of a frame with standard deviation σ_cm.
/// f_i is the fraction of pixel i's footprint the disc covers (supersampled, with an
/// anti-aliased edge so that it is differentiable), weighted by (t_c / t)² for the 1/r²
/// fall-off of the returned light and by (1 + g·(q − c)), a linear brightness slope g across
/// the face (q the point on the plane); t_i is the distance along pixel i's centre ray to the
/// disc's plane. Parameters θ = (c (3), A₀, b, two tilts of n, radius r, two slopes g): the
/// estimators know neither the disc's size (so its apparent size must not count as depth
/// information) nor the sheeting's brightness profile (its entrance-angle fall-off, uneven
/// lighting: so the brightness slope must not count as tilt information). The bound on c is
/// the top-left 3 × 3 block of the inverse Fisher information F = Jᵀ Σ⁻¹ J (J by central
/// differences), to which the common-mode offset adds σ_cm² · r_c r_cᵀ along the centre's ray.
/// docs/targets.md ("Cramér–Rao bound") has the reasons and the measurements.

#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::targets {

/// A flat disc in C.
struct DiscModel {
  common::Vector3 center_C;  ///< centre of the visible face, m
  common::Vector3 normal_C;  ///< unit normal facing the camera
  double radius = 0.014;     ///< m
};

struct DiscBoundInputs {
  /// Amplitude of a fully covered pixel at the centre's distance, and of the background
  /// (both in the frame's amplitude units).
  double full_amplitude = 0;
  double background_amplitude = 0;
  /// Per image pixel (v·width + u): the independent 1σ noise of the frame's range (m) and
  /// amplitude. NaN or ≤ 0: the pixel carries no information of that kind.
  std::vector<float> sigma_range;
  std::vector<float> sigma_amplitude;
  /// 1σ of the range offset shared by every pixel of the frame, m.
  double common_mode_range_sigma = 0;
  /// 1σ of the camera's pan and tilt shared by every pixel of the frame (a moving mount),
  /// rad: the centre moves by z·angle along x and y.
  double common_mode_pan_sigma = 0;
  double common_mode_tilt_sigma = 0;
  int supersample = 8;  ///< sub-rays per pixel side
  /// True: the brightness across the disc's face is known to follow (t_c / t)² exactly, so
  /// its slope tells the tilt. False (default): it may also have an unknown linear slope.
  bool known_brightness_profile = false;
  /// A pixel's range informs the bound when the disc covers at least this fraction of it
  /// (its range is then not mixed with the background's: no flying pixel)...
  double full_coverage = 0.98;
  /// ...or, when > 0, when every one of the sensor's n × n sub-rays of the pixel (a regular
  /// grid, as the simulator's SensorConfig::supersampling) hits the disc: the pixels whose
  /// ranges the sensor renders unmixed.
  int sensor_supersample = 0;

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate(int pixel_count) const;
};

struct DiscBound {
  common::Matrix3 covariance_C = common::Matrix3::Zero();  ///< bound on Cov(ĉ), m²
  common::Vector3 sigma_C = common::Vector3::Zero();       ///< √diag, m
  /// Bound on the normal's two tilts (about axes in the disc's plane), rad.
  common::Vector2 tilt_sigma = common::Vector2::Zero();
  int amplitude_pixels = 0;  ///< pixels whose amplitude informs the bound
  int range_pixels = 0;      ///< fully covered pixels whose range informs it
};

/// The fraction of pixel `index`'s footprint the disc covers, weighted by (t_c / t)² (the
/// model's f_i; the anti-aliased edge is one sub-ray wide).
double DiscCoverage(const tof::CameraModel& camera, const DiscModel& disc, int index,
                    int supersample = 8);

/// The bound on the disc centre of one frame with the given noise. Throws
/// std::invalid_argument for bad inputs or a disc not in front of the camera.
DiscBound DiscCentreBound(const tof::CameraModel& camera, const DiscModel& disc,
                          const DiscBoundInputs& inputs);

}  // namespace tofarm::targets
