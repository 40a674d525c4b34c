#pragma once
/// Centroids of segmented targets: the paper's grey-scale pixel centroid (Eq. 5), its
/// amplitude-weighted centroid of the calibrated x, y, z (Eq. 6), and 3D estimators that do
/// not move when some of a disc's pixels are saturated (NaN x, y, z).
///
/// Frame C: camera frame (x right, y down, z forward), metres. Pixel coordinates (u, v)
/// with pixel centres at integers.

#include <complex>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/targets/segmentation.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::targets {

/// Which 3D estimator EstimateTarget reports.
enum class CentroidMethod {
  /// The paper's Eq. 6 as written: Σ x·I / Σ I over the component's valid pixels; NaN
  /// pixels are skipped, so a saturated pixel pulls the centroid towards the valid side.
  kEq6,
  /// Fit the disc's plane to its valid pixels and intersect it with the view ray of the
  /// Eq. 5 pixel centroid, saturated pixels at full weight.
  kRayPlane,
  /// Fill each NaN pixel with its view ray's intersection with the fitted plane, then Eq. 6
  /// with saturated pixels at full weight.
  kFilledEq6,
  /// The disc's area centroid on the fitted plane: each pixel's ray ∩ plane weighted by its
  /// estimated coverage (background-subtracted amplitude, corrected for 1/t²; saturated
  /// pixels fully covered) times the plane area its footprint covers. Removes the
  /// perspective and brightness-gradient bias of the image-space centroids on tilted discs.
  kPlaneArea,
};

/// "eq6", "ray-plane", "filled-eq6", "plane-area".
std::string CentroidMethodName(CentroidMethod method);
/// Parses a CentroidMethodName; throws std::invalid_argument naming the value otherwise.
CentroidMethod CentroidMethodFromName(const std::string& name);

struct CentroidConfig {
  CentroidMethod method = CentroidMethod::kPlaneArea;
  /// Plane fit: a pixel whose distance from the first fit exceeds this many robust standard
  /// deviations (1.4826 MAD, at least `min_plane_sigma`) is left out of the refit.
  double plane_outlier_sigmas = 3.0;
  /// Pixels at or above this fraction of a fully covered pixel's amplitude count as covered
  /// for the plane fit (edge pixels mixing disc and background have wrong ranges).
  double core_fraction = 0.95;
  /// Floor of the robust standard deviation used for outlier rejection and for the
  /// spread-based per-pixel noise estimate, m.
  double min_plane_sigma = 0.1e-3;
  /// Modulation frequency used to turn range noise into amplitude noise when the frame has
  /// no amplitude statistics (σ_A = A·σ_d / (c / 4πf)), Hz.
  double modulation_frequency_hz = 30e6;
  /// 1σ of a range offset shared by every pixel of one frame (the camera's common-mode
  /// jitter), m; 0 when unknown. Only the 1σ uses it: it is taken out of each pixel's
  /// distance_std and added once along the estimate's ray, divided by the frames averaged.
  double common_mode_range_sigma = 0;
  /// 1σ of the estimator's own error across the view ray, in pixels at the disc (a pixel's
  /// footprint t / f): what remains of its bias on tilted discs of few pixels, added to the
  /// reported 1σ in both directions across the ray; 0 leaves it out (the noise alone).
  /// kModelSigmaPx is the value measured on simulated oblique discs (docs/targets.md).
  double model_sigma_px = 0;
  static constexpr double kModelSigmaPx = 0.025;
  /// Plane-area coverage: each pixel's background amplitude from the ring-2 pixels within two
  /// pixels of it (true), or one median of the whole ring 2 for every pixel (false). Off by
  /// default: it removes the in-plane bias on target_views_study's oblique views and improves
  /// calibration_bench's TCP RMS, but makes goto_bench worse on two scenes and the worst gain
  /// error worse (docs/targets.md): traced (calibration_bench --trace), the local backgrounds of
  /// the core edge pixels tilt the fitted level of a fully covered pixel across the face. The
  /// range fit's core pixels are chosen against the ring's median in both modes.
  bool local_background = false;
  /// Plane-area coverage of the rim pixels (the component's edge pixels and the ring around
  /// it) from a two-surface mixing model instead of one background level (issues #16, #18).
  /// The ring-2 pixels are split by their range behind the disc's plane into a near surface
  /// (less than `near_surface_m` behind: the link the disc is mounted on, a finger beside it)
  /// and a far one (at least `far_surface_m` behind, within 3 cm of the far pixels' median
  /// range: the wall, without the pixels that mix it with something nearer); each rim pixel's phasor,
  /// turned to the disc's phase at that pixel, is solved as f·D + g·Z_far + (1 − f − g)·Z_near
  /// for its coverage f and far share g, with D the level of a fully covered pixel and Z_near,
  /// Z_far the two surfaces' mean phasors (both unknowns from the pixel's amplitude and phase:
  /// the far surface's light comes in late). Without both surfaces in the ring, or when they
  /// are in phase, the one-level coverage as before. Measured with calibration_bench --trace:
  /// rim pixels beside the dark hand and the bright wall 0.4 m behind differ 4× in background,
  /// and the wall's share of a mixed pixel adds only cos(κΔr) of its amplitude (docs/targets.md).
  /// On by default since 2026-12-25: better on calibration_bench seeds 0–2 (TCP, gains,
  /// offsets), target_views_study seed 18 and goto_bench; one more whole disc flagged partly
  /// hidden in the study (7 of 291) (docs/targets.md, "Traced pixel by pixel").
  bool two_surface_background = true;
  double near_surface_m = 0.05;
  double far_surface_m = 0.10;

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

/// A plane fitted to a disc's points, in C.
struct DiscPlane {
  common::Vector3 point_C;   ///< weighted mean of the points used, m
  common::Vector3 normal_C;  ///< unit normal, facing the camera
  double rms = 0;            ///< RMS distance of the used points from the plane, m
  int points_used = 0;
  /// False when too few or collinear points: the plane is then perpendicular to the view
  /// ray through `point_C`.
  bool fitted = false;
};

/// One target as seen in one frame.
struct TargetObservation {
  common::Vector2 pixel = common::Vector2::Zero();  ///< Eq. 5 centroid, saturated at full weight
  common::Vector3 p_C = common::Vector3::Zero();    ///< estimated centre in C, m
  common::Vector3 sigma_C = common::Vector3::Zero();  ///< estimated 1σ of p_C per axis, m
  /// The estimated covariance of p_C in C, m² (sigma_C is the root of its diagonal): the
  /// range noise lies along the view ray, so its axes are correlated off the optical axis.
  common::Matrix3 covariance_C = common::Matrix3::Zero();
  int pixels = 0;      ///< pixels in the component
  int nan_pixels = 0;  ///< of which without a finite x, y, z
  double peak_amplitude = 0;
  /// The disc's face area on the fitted plane, m²: Σ coverage × footprint area over the
  /// component and its ring (plane-area method only; NaN otherwise). A whole disc of radius
  /// r gives π r²; a disc partly hidden, less.
  double area = std::numeric_limits<double>::quiet_NaN();
  /// The 1σ of `area` that the fitted plane's tilt noise gives it, m²: each footprint's plane
  /// area goes as 1 / |n·r|, so a tilt error δ moves the area by about tan(tilt)·δ of itself
  /// (a 9-pixel disc tilted 51° whose 8-point plane is 4° off: 8 %). From the same range
  /// noise as the tilt's share of sigma_C; the amplitude noise's share (≲ 0.5 % on 50-frame
  /// averages) is left out. 0 when the plane is not fitted (its normal is then the view ray's
  /// and says nothing of its noise); NaN without `area`.
  double area_sigma = std::numeric_limits<double>::quiet_NaN();
  /// The disc face's second moments on the fitted plane about the area centroid p_C, m²:
  /// the eigenvalues (smaller first) of Σ ω (q − p)(q − p)ᵀ / Σ ω over the plane-area
  /// weights ω and ray ∩ plane points q, less a pixel footprint's own second moment (the
  /// weights sample the disc blurred by one footprint). A whole disc of radius r gives r²/4 twice; a disc
  /// cut by a straight edge has the smaller one lower, in proportion more than its area (91 %
  /// visible: 0.79 r²/4). Brightness errors that scale every weight alike leave them as they
  /// are. Plane-area method only; NaN otherwise.
  common::Vector2 moments = common::Vector2::Constant(std::numeric_limits<double>::quiet_NaN());
  /// False when the component has no valid 3D pixel (p_C and sigma_C are then NaN).
  bool has_position = false;
  DiscPlane plane;
};

/// The paper's Eq. 5 over the component's pixels: (Σ u·I / Σ I, Σ v·I / Σ I) with I the
/// amplitude, and `saturated_weight` as I of saturated pixels (0: skip them, as the paper's
/// code did with NaN).
common::Vector2 PixelCentroidEq5(const Component& component, double saturated_weight);

/// The paper's Eq. 6 for x, y and z: Σ p·I / Σ I over the component's pixels with finite
/// x, y, z. nullopt when there is none.
std::optional<common::Vector3> CentroidEq6(const tof::Frame& frame,
                                           const Segmentation& segmentation,
                                           const Component& component);

/// Estimates targets' centres; keeps scratch buffers between calls.
class CentroidEstimator {
 public:
  /// `camera` must outlive the estimator. Throws std::invalid_argument for a bad config.
  CentroidEstimator(const tof::CameraModel& camera, CentroidConfig config = {});
  const CentroidConfig& config() const { return config_; }

  /// Fits the disc plane to the component's valid "core" pixels: those whose background-
  /// subtracted amplitude is at least `core_fraction` of the interior pixels' median (fewer
  /// than four: half of it; still fewer: all valid pixels), with one robust refit.
  DiscPlane FitPlane(const tof::Frame& frame, const Segmentation& segmentation,
                     const Component& component);

  /// The component's pixel centroid, 3D centre by `config().method`, counts and 1σ.
  /// The 1σ propagates per-pixel noise through the estimator (linearised): range noise
  /// from the frame's averaging statistics (distance_std / √count, without the common-mode
  /// part) when present, else the spread of the pixels about the fitted plane; amplitude
  /// noise from amplitude_std / √count when present, else A·σ_d / (c / 4πf) (shot-noise-
  /// limited AMCW). For the plane-based estimators the range noise enters through the
  /// plane's offset and through its tilt; the common-mode offset adds along the ray.
  /// Throws std::invalid_argument when the frame does not match the camera.
  TargetObservation Estimate(const tof::Frame& frame, const Segmentation& segmentation,
                             const Component& component);

  /// One pixel of the last plane-area estimate (the component and the ring around it), for
  /// diagnostics (calibration_bench --trace): what the coverage was made of.
  struct PixelWeight {
    int u = 0, v = 0;
    bool in_component = false;  ///< false: the ring just outside it
    bool interior = false;      ///< all 8 neighbours in the component
    bool saturated = false;
    double amplitude = 0;   ///< measured
    double background = 0;  ///< the background amplitude subtracted from it
    double t = 0;           ///< distance along the unit ray to the fitted plane, m
    double level = 0;       ///< fitted (A − A_bg)·t² of a fully covered pixel here
    double coverage = 0;    ///< the estimated coverage f
    double footprint = 0;   ///< the plane area of its footprint (up to the solid angle's 1/(fx·fy))
    common::Vector3 q_C = common::Vector3::Zero();  ///< its ray ∩ the fitted plane
  };
  /// Records the per-pixel weights of each following plane-area estimate (LastPixelWeights).
  void set_record_pixels(bool record) { record_pixels_ = record; }
  /// The pixels of the last Estimate, when recording and the method is kPlaneArea.
  const std::vector<PixelWeight>& LastPixelWeights() const { return pixel_weights_; }

  /// Every component of a segmentation, in its order.
  std::vector<TargetObservation> EstimateAll(const tof::Frame& frame,
                                             const Segmentation& segmentation);

 private:
  struct PixelSample {
    int index;
    double amplitude;
    common::Vector3 p;  // measured point (NaN when invalid)
    bool valid;
    bool saturated;
    bool in_component;  // false: the ring of pixels just outside it
    bool interior;      // all 8 neighbours in the component
    int u, v;
    double background;  // the amplitude of the background around this pixel
    double distance;    // measured radial distance, m (NaN when not finite)
  };
  // A ring-2 pixel (two out from the component), for the two-surface background.
  struct RingPixel {
    int index;
    double amplitude;
    double distance;
  };
  // The two-surface coverage of a rim pixel (CentroidConfig::two_surface_background).
  struct TwoSurfaces {
    bool valid = false;
    std::complex<double> near, far;  // mean phasors, turned to the disc's phase at each pixel
  };
  TwoSurfaces RingSurfaces();
  // Collects the component's pixels and the ring around it, the background level and the
  // level of a fully covered pixel.
  void Gather(const tof::Frame& frame, const Segmentation& segmentation, const Component& component);
  DiscPlane FitGathered();
  // Each gathered pixel's ray ∩ the plane (n, point_C): plane_points_, n_dot_ray_, plane_t_.
  void IntersectRays(const common::Vector3& n, const common::Vector3& point_C);
  // The ray-plane or plane-area estimate on the plane of the last IntersectRays; adds the
  // amplitude noise's covariance to *amplitude_variance when given.
  common::Vector3 PlaneEstimate(const Component& component, double saturated_weight,
                                common::Matrix3* amplitude_variance);
  // Plane area of gathered pixel k's footprint on the plane of the last IntersectRays, in units
  // of the pixel's solid angle (∝ r_z³): t² r_z³ / |n·r|.
  double Footprint(std::size_t k) const;
  // The second moments (TargetObservation::moments) of the last plane-area estimate's weights
  // about `centre`, on the plane of the last IntersectRays.
  common::Vector2 PlaneMoments(const common::Vector3& centre) const;
  // The covariance the fitted plane's tilt noise gives a plane-based estimate; with
  // `area_variance`, also the variance it gives the plane-area weights' sum Σ ω (kPlaneArea),
  // from the same two turned planes.
  common::Matrix3 TiltVariance(const Component& component, double saturated_weight,
                               const DiscPlane& plane, const common::Vector3& estimate,
                               double* area_variance = nullptr);
  // Core pixels needed to fit the plane-area level's slopes across the face.
  static constexpr int kMinProfilePixels = 6;
  // A core pixel this fraction below the fitted level is left out of the level's refit.
  static constexpr double kProfileDrop = 0.02;
  const tof::CameraModel& camera_;
  CentroidConfig config_;
  std::vector<PixelSample> samples_;
  std::vector<double> scratch_;  // plane-fit weight per sample (0: not used)
  std::vector<double> scratch_residuals_, plane_weights_, sigma_range_, sigma_amplitude_;
  std::vector<double> ring_, coverage_, scratch_saved_, n_dot_ray_, plane_t_;
  std::vector<common::Vector3> plane_points_;
  std::vector<Eigen::Vector3d> basis_;  // (1, x, y) of each pixel for the level fit
  std::vector<double> level_;           // fitted level of a fully covered pixel
  std::vector<std::uint8_t> profile_;   // 1: in the level fit
  common::Vector3 rays_normal_ = common::Vector3::Zero(), rays_point_ = common::Vector3::Zero();
  std::vector<std::uint8_t> mask_;
  std::vector<std::uint32_t> ring_uv_;
  std::vector<RingPixel> ring2_;
  std::size_t component_samples_ = 0;
  int box_u0_ = 0, box_v0_ = 0, box_w_ = 0, box_h_ = 0;
  double background_ = 0, reference_level_ = 0;
  double weight_sum_ = 0;  // Σ ω of the last plane-area estimate
  bool record_pixels_ = false;
  std::vector<PixelWeight> pixel_weights_;
};

}  // namespace tofarm::targets
