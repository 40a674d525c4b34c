#include "tofarm/targets/centroid.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "tofarm/common/units.h"

namespace tofarm::targets {

using common::Matrix3;
using common::Vector2;
using common::Vector3;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline bool Finite3(const tof::Frame& f, int i) {
  return std::isfinite(f.x[i]) && std::isfinite(f.y[i]) && std::isfinite(f.z[i]);
}

}  // namespace

std::string CentroidMethodName(CentroidMethod method) {
  switch (method) {
    case CentroidMethod::kEq6:
      return "eq6";
    case CentroidMethod::kRayPlane:
      return "ray-plane";
    case CentroidMethod::kFilledEq6:
      return "filled-eq6";
    case CentroidMethod::kPlaneArea:
      return "plane-area";
  }
  return "?";
}

CentroidMethod CentroidMethodFromName(const std::string& name) {
  for (CentroidMethod m : {CentroidMethod::kEq6, CentroidMethod::kRayPlane,
                           CentroidMethod::kFilledEq6, CentroidMethod::kPlaneArea}) {
    if (CentroidMethodName(m) == name) return m;
  }
  throw std::invalid_argument("centroid method '" + name +
                              "': expected eq6, ray-plane, filled-eq6 or plane-area");
}

void CentroidConfig::Validate() const {
  if (!(plane_outlier_sigmas >= 1)) {
    throw std::invalid_argument("centroid: plane_outlier_sigmas " +
                                std::to_string(plane_outlier_sigmas) + " must be >= 1");
  }
  if (!(min_plane_sigma > 0 && min_plane_sigma < 0.1)) {
    throw std::invalid_argument("centroid: min_plane_sigma " + std::to_string(min_plane_sigma) +
                                " m must be in (0, 0.1)");
  }
  if (!(core_fraction > 0 && core_fraction <= 1)) {
    throw std::invalid_argument("centroid: core_fraction " + std::to_string(core_fraction) +
                                " must be in (0, 1]");
  }
  if (!(modulation_frequency_hz > 0)) {
    throw std::invalid_argument("centroid: modulation_frequency_hz must be > 0");
  }
  if (!(near_surface_m > 0 && far_surface_m >= near_surface_m && far_surface_m < 10)) {
    throw std::invalid_argument("centroid: near_surface_m " + std::to_string(near_surface_m) +
                                " and far_surface_m " + std::to_string(far_surface_m) +
                                " m must satisfy 0 < near <= far < 10");
  }
  if (!(model_sigma_px >= 0 && model_sigma_px < 10)) {
    throw std::invalid_argument("centroid: model_sigma_px " + std::to_string(model_sigma_px) +
                                " must be in [0, 10)");
  }
  if (!(common_mode_range_sigma >= 0 && common_mode_range_sigma < 1)) {
    throw std::invalid_argument("centroid: common_mode_range_sigma " +
                                std::to_string(common_mode_range_sigma) + " m must be in [0, 1)");
  }
}

Vector2 PixelCentroidEq5(const Component& component, double saturated_weight) {
  const double w = component.sum_amplitude + saturated_weight * component.saturated_pixels;
  if (!(w > 0)) {
    // No weight at all (every amplitude zero): the middle of the bounding box.
    return {0.5 * (component.min_u + component.max_u), 0.5 * (component.min_v + component.max_v)};
  }
  return {(component.sum_u_amplitude + saturated_weight * component.sum_u_saturated) / w,
          (component.sum_v_amplitude + saturated_weight * component.sum_v_saturated) / w};
}

std::optional<Vector3> CentroidEq6(const tof::Frame& frame, const Segmentation& segmentation,
                                   const Component& component) {
  double w = 0;
  Vector3 s = Vector3::Zero();
  for (int k = 0; k < component.area; ++k) {
    const int i = segmentation.pixels[static_cast<std::size_t>(component.first_pixel + k)];
    if (!Finite3(frame, i)) continue;
    const double a = frame.amplitude[i];
    w += a;
    s += a * Vector3(frame.x[i], frame.y[i], frame.z[i]);
  }
  if (!(w > 0)) return std::nullopt;
  return s / w;
}

CentroidEstimator::CentroidEstimator(const tof::CameraModel& camera, CentroidConfig config)
    : camera_(camera), config_(config) {
  config_.Validate();
}

void CentroidEstimator::Gather(const tof::Frame& frame, const Segmentation& segmentation,
                               const Component& component) {
  const int w_img = frame.width, h_img = frame.height;
  // The box reaches two pixels beyond the component on every side, beyond the image too, so
  // that no neighbour looked at below (at most two pixels out) needs a bounds check; the
  // cells outside the image are marked 4 (never taken).
  box_u0_ = component.min_u - 2;
  box_v0_ = component.min_v - 2;
  box_w_ = component.max_u - component.min_u + 5;
  box_h_ = component.max_v - component.min_v + 5;
  // mask_: 1 component, 2 touching it (ring 1), 3 touching ring 1 (ring 2), 4 outside the
  // image, 0 elsewhere.
  mask_.assign(static_cast<std::size_t>(box_w_) * box_h_, 0);
  if (box_u0_ < 0 || box_v0_ < 0 || box_u0_ + box_w_ > w_img || box_v0_ + box_h_ > h_img) {
    for (int bv = 0; bv < box_h_; ++bv) {
      for (int bu = 0; bu < box_w_; ++bu) {
        const int u = bu + box_u0_, v = bv + box_v0_;
        if (u < 0 || v < 0 || u >= w_img || v >= h_img) {
          mask_[static_cast<std::size_t>(bv * box_w_ + bu)] = 4;
        }
      }
    }
  }
  const std::uint32_t* uv = segmentation.pixel_uv.data() + component.first_pixel;
  for (int k = 0; k < component.area; ++k) {
    mask_[static_cast<std::size_t>((UnpackV(uv[k]) - box_v0_) * box_w_ + (UnpackU(uv[k]) - box_u0_))] = 1;
  }
  auto at = [&](int bu, int bv) -> std::uint8_t {
    return mask_[static_cast<std::size_t>(bv * box_w_ + bu)];
  };
  samples_.clear();
  ring_.clear();
  ring_uv_.clear();
  ring2_.clear();
  auto add = [&](int i, int u, int v, bool in_component) {
    PixelSample s;
    s.index = i;
    s.amplitude = frame.amplitude[i];
    s.saturated = (frame.flags[i] & tof::kPixelSaturated) != 0;
    s.valid = Finite3(frame, i);
    s.p = s.valid ? Vector3(frame.x[i], frame.y[i], frame.z[i]) : Vector3::Constant(kNaN);
    s.in_component = in_component;
    s.u = u;
    s.v = v;
    s.background = 0;  // set once the ring around the component is known
    s.distance = std::isfinite(frame.distance[i]) ? frame.distance[i] : kNaN;
    const int bu = u - box_u0_, bv = v - box_v0_;
    s.interior = in_component;
    for (int dv = -1; dv <= 1 && s.interior; ++dv) {
      for (int du = -1; du <= 1 && s.interior; ++du) s.interior = at(bu + du, bv + dv) == 1;
    }
    samples_.push_back(s);
  };
  for (int k = 0; k < component.area; ++k) {
    add(segmentation.pixels[static_cast<std::size_t>(component.first_pixel + k)], UnpackU(uv[k]),
        UnpackV(uv[k]), true);
  }
  component_samples_ = samples_.size();
  // Ring 1 (pixels touching the component) and ring 2 (touching ring 1), by dilation.
  auto dilate = [&](int bu, int bv, std::uint8_t value) {
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int nu = bu + du, nv = bv + dv;
        std::uint8_t& m = mask_[static_cast<std::size_t>(nv * box_w_ + nu)];
        if (m != 0) continue;
        m = value;
        const int i = (nv + box_v0_) * w_img + nu + box_u0_;
        if (value == 2) {
          ring_uv_.push_back(PackUv(nu, nv));
          add(i, nu + box_u0_, nv + box_v0_, false);
        } else if (!(frame.flags[i] & tof::kPixelSaturated)) {
          ring_.push_back(frame.amplitude[i]);
          if (std::isfinite(frame.distance[i])) ring2_.push_back({i, frame.amplitude[i], frame.distance[i]});
        }
      }
    }
  };
  for (int k = 0; k < component.area; ++k) dilate(UnpackU(uv[k]) - box_u0_, UnpackV(uv[k]) - box_v0_, 2);
  for (std::uint32_t r : ring_uv_) dilate(UnpackU(r), UnpackV(r), 3);
  // Background: the median amplitude two pixels out (ring 1 holds the faint disc edge).
  if (ring_.empty()) {
    for (std::size_t k = component_samples_; k < samples_.size(); ++k) {
      if (!samples_[k].saturated) ring_.push_back(samples_[k].amplitude);
    }
  }
  background_ = 0;
  if (!ring_.empty()) {
    const auto mid = ring_.begin() + static_cast<std::ptrdiff_t>(ring_.size() / 2);
    std::nth_element(ring_.begin(), mid, ring_.end());
    background_ = std::max(*mid, 0.0);
  }
  // Each pixel's own background: the mean of the ring-2 pixels within two pixels of it (the
  // background behind a disc is seldom uniform: a link on one side, the wall or the table on
  // another, and one level for all would move the centre towards the brighter side); the
  // median above where none is that near (the disc's inner pixels, whose coverage it hardly
  // changes).
  for (PixelSample& ps : samples_) {
    // An interior pixel is three or more pixels from ring 2.
    ps.background = background_;
    if (ps.interior || !config_.local_background) continue;
    const int bu = ps.u - box_u0_, bv = ps.v - box_v0_;
    double sum = 0;
    int n = 0;
    for (int dv = std::max(-2, -bv); dv <= 2 && bv + dv < box_h_; ++dv) {
      for (int du = std::max(-2, -bu); du <= 2 && bu + du < box_w_; ++du) {
        if (at(bu + du, bv + dv) != 3) continue;
        const int i = (bv + dv + box_v0_) * w_img + bu + du + box_u0_;
        if (frame.flags[i] & tof::kPixelSaturated) continue;
        sum += frame.amplitude[i];
        ++n;
      }
    }
    if (n > 0) ps.background = std::max(sum / n, 0.0);
  }
  // Reference level of a fully covered pixel: the median over interior pixels.
  ring_.clear();
  double max_level = 0;
  for (std::size_t k = 0; k < component_samples_; ++k) {
    if (samples_[k].saturated) continue;
    const double level = samples_[k].amplitude - samples_[k].background;
    max_level = std::max(max_level, level);
    if (samples_[k].interior) ring_.push_back(level);
  }
  reference_level_ = max_level;
  if (!ring_.empty()) {
    const auto mid = ring_.begin() + static_cast<std::ptrdiff_t>(ring_.size() / 2);
    std::nth_element(ring_.begin(), mid, ring_.end());
    reference_level_ = *mid;
  }
}

DiscPlane CentroidEstimator::FitGathered() {
  // Core pixels for the range: valid component pixels whose amplitude says they are (nearly)
  // fully covered, so that edge pixels mixing disc and background (flying pixels) stay out.
  // Judged against the ring's median background even with local_background: a dark patch of
  // background beside an edge pixel (its local background) would let a partly covered pixel,
  // whose range is mixed, into the range fit (measured in target_views_study: tilted discs up to
  // 0.9 mm off along the view, docs/targets.md).
  // scratch_ holds each sample's weight (0 = left out).
  scratch_.assign(samples_.size(), 0.0);
  auto select = [&](double fraction) {
    int n = 0;
    for (std::size_t k = 0; k < component_samples_; ++k) {
      const PixelSample& s = samples_[k];
      const bool use = s.valid && (s.saturated || reference_level_ <= 0 ||
                                   s.amplitude - background_ >= fraction * reference_level_);
      scratch_[k] = use ? 1.0 : 0.0;
      n += use;
    }
    return n;
  };
  if (select(config_.core_fraction) < 4 && select(0.5) < 4) select(-1e300);
  DiscPlane plane;
  double w = 0;
  for (double v : scratch_) w += v;
  if (w == 0) {
    plane.point_C = Vector3::Constant(kNaN);
    plane.normal_C = Vector3::Constant(kNaN);
    return plane;
  }
  auto fit = [&](DiscPlane& out) {
    double wsum = 0;
    Vector3 mean = Vector3::Zero();
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      if (scratch_[k] > 0) {
        wsum += scratch_[k];
        mean += scratch_[k] * samples_[k].p;
      }
    }
    mean /= wsum;
    Matrix3 cov = Matrix3::Zero();
    int used = 0;
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      if (scratch_[k] > 0) {
        const Vector3 d = samples_[k].p - mean;
        cov += scratch_[k] * d * d.transpose();
        ++used;
      }
    }
    cov /= wsum;
    out.point_C = mean;
    out.points_used = used;
    Eigen::SelfAdjointEigenSolver<Matrix3> eig;
    eig.computeDirect(cov);
    const Vector3 lambda = eig.eigenvalues();  // ascending
    Vector3 n = eig.eigenvectors().col(0);
    const Vector3 view = mean.normalized();
    out.fitted = used >= 4 && lambda(1) > 9 * std::max(lambda(0), 0.0) && lambda(1) > 0 &&
                 std::abs(n.dot(view)) > 0.3;
    if (!out.fitted) n = -view;
    if (n.dot(mean) > 0) n = -n;
    out.normal_C = n.normalized();
    double r2 = 0;
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      if (scratch_[k] > 0) {
        const double r = out.normal_C.dot(samples_[k].p - mean);
        r2 += scratch_[k] * r * r;
      }
    }
    out.rms = std::sqrt(r2 / wsum);
  };
  fit(plane);
  if (plane.fitted) {
    // One robust refit without the pixels far from the plane.
    std::vector<double>& res = scratch_residuals_;
    res.clear();
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      if (scratch_[k] > 0) res.push_back(std::abs(plane.normal_C.dot(samples_[k].p - plane.point_C)));
    }
    const auto mid = res.begin() + static_cast<std::ptrdiff_t>(res.size() / 2);
    std::nth_element(res.begin(), mid, res.end());
    const double sigma = std::max(1.4826 * *mid, config_.min_plane_sigma);
    const double limit = config_.plane_outlier_sigmas * sigma;
    int kept = 0, dropped = 0;
    for (std::size_t k = 0; k < samples_.size(); ++k) {
      if (scratch_[k] <= 0) continue;
      if (std::abs(plane.normal_C.dot(samples_[k].p - plane.point_C)) > limit) ++dropped; else ++kept;
    }
    if (dropped > 0 && kept >= 4) {
      std::vector<double>& before = scratch_saved_;
      before.assign(scratch_.begin(), scratch_.end());
      for (std::size_t k = 0; k < samples_.size(); ++k) {
        if (scratch_[k] > 0 && std::abs(plane.normal_C.dot(samples_[k].p - plane.point_C)) > limit) {
          scratch_[k] = 0;
        }
      }
      DiscPlane refit;
      fit(refit);
      if (refit.fitted) plane = refit; else scratch_ = before;
    }
  }
  return plane;
}

DiscPlane CentroidEstimator::FitPlane(const tof::Frame& frame, const Segmentation& segmentation,
                                      const Component& component) {
  Gather(frame, segmentation, component);
  return FitGathered();
}

TargetObservation CentroidEstimator::Estimate(const tof::Frame& frame,
                                              const Segmentation& segmentation,
                                              const Component& component) {
  if (frame.width != camera_.width() || frame.height != camera_.height()) {
    throw std::invalid_argument("centroid: the frame is " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + " but camera '" +
                                camera_.config().name + "' is " + std::to_string(camera_.width()) +
                                "x" + std::to_string(camera_.height()));
  }
  TargetObservation obs;
  obs.pixels = component.area;
  obs.nan_pixels = component.nan_pixels;
  obs.peak_amplitude = component.peak_amplitude;
  const double saturated_weight = segmentation.frame_peak_amplitude;
  obs.pixel = PixelCentroidEq5(component, saturated_weight);
  Gather(frame, segmentation, component);
  obs.plane = FitGathered();
  if (!obs.plane.point_C.allFinite()) {
    obs.p_C = obs.sigma_C = Vector3::Constant(kNaN);
    obs.covariance_C = Eigen::Matrix3d::Constant(kNaN);
    return obs;
  }
  obs.has_position = true;
  const DiscPlane& plane = obs.plane;
  const Vector3& n = plane.normal_C;
  const std::size_t count = samples_.size();
  const std::size_t in_comp = component_samples_;

  // Per-pixel range and amplitude noise (1σ), independent between pixels, and the number of
  // frames averaged (for the common-mode offset).
  const double spread = std::max(plane.rms, config_.min_plane_sigma);
  const double range_per_radian =
      common::kSpeedOfLight / (4 * common::kPi * config_.modulation_frequency_hz);
  const double jitter = config_.common_mode_range_sigma;
  sigma_range_.resize(count);
  sigma_amplitude_.resize(count);
  const bool averaged = frame.averaged();
  int frames = 1;
  for (std::size_t k = 0; k < count; ++k) {
    const int i = samples_[k].index;
    double sd = spread, sa = kNaN;
    if (averaged && frame.count[i] >= 2) {
      const double root_n = std::sqrt(static_cast<double>(frame.count[i]));
      frames = std::max<int>(frames, frame.count[i]);
      if (std::isfinite(frame.distance_std[i])) {
        // distance_std holds the common-mode offset too; only the rest is per pixel.
        const double s = frame.distance_std[i];
        sd = std::sqrt(std::max(s * s - jitter * jitter, 0.0)) / root_n;
      }
      if (std::isfinite(frame.amplitude_std[i])) sa = frame.amplitude_std[i] / root_n;
    }
    if (!std::isfinite(sa)) sa = samples_[k].amplitude * sd / range_per_radian;
    sigma_range_[k] = sd;
    sigma_amplitude_[k] = sa;
  }

  // Range noise through the plane's offset (plane-based estimators): the plane moves along n
  // by δ with σ_δ² = Σ w² (σ_d·|n·r|)² / (Σ w)², and a point on it along its ray by δ / |n·r|.
  // Uses n_dot_ray_ of the fitted plane.
  auto plane_offset_variance = [&]() {
    double w = 0, v = 0;
    for (std::size_t k = 0; k < count; ++k) {
      if (scratch_[k] <= 0) continue;
      const double nr = n_dot_ray_[k];
      w += scratch_[k];
      v += scratch_[k] * scratch_[k] * sigma_range_[k] * sigma_range_[k] * nr * nr;
    }
    return w > 0 ? v / (w * w) : 0.0;
  };

  // The covariance of the estimate in C (sigma_C is the root of its diagonal).
  Eigen::Matrix3d var = Eigen::Matrix3d::Zero();
  IntersectRays(n, plane.point_C);
  if (config_.method == CentroidMethod::kEq6 || config_.method == CentroidMethod::kFilledEq6) {
    const bool fill = config_.method == CentroidMethod::kFilledEq6;
    double w = 0;
    Vector3 s = Vector3::Zero();
    for (std::size_t k = 0; k < in_comp; ++k) {
      const PixelSample& ps = samples_[k];
      if (!ps.valid && !fill) continue;
      const double a = ps.saturated && fill ? saturated_weight : ps.amplitude;
      const Vector3 p = ps.valid ? ps.p : plane_points_[k];
      w += a;
      s += a * p;
    }
    obs.p_C = s / w;
    for (std::size_t k = 0; k < in_comp; ++k) {
      const PixelSample& ps = samples_[k];
      if (!ps.valid && !fill) continue;
      const Vector3& r = camera_.ray(ps.index);
      const Vector3 p = ps.valid ? ps.p : plane_points_[k];
      const double a = ps.saturated && fill ? saturated_weight : ps.amplitude;
      if (ps.valid) var += (a * a * sigma_range_[k] * sigma_range_[k]) * r * r.transpose();
      if (!ps.saturated) {
        const Vector3 d = p - obs.p_C;
        var += (sigma_amplitude_[k] * sigma_amplitude_[k]) * d * d.transpose();
      }
    }
    var /= w * w;
  } else {
    obs.p_C = PlaneEstimate(component, saturated_weight, &var);
    pixel_weights_.clear();
    if (record_pixels_ && config_.method == CentroidMethod::kPlaneArea) {
      for (std::size_t k = 0; k < count; ++k) {
        const PixelSample& ps = samples_[k];
        PixelWeight pw;
        pw.u = ps.u;
        pw.v = ps.v;
        pw.in_component = ps.in_component;
        pw.interior = ps.interior;
        pw.saturated = ps.saturated;
        pw.amplitude = ps.amplitude;
        pw.background = ps.background;
        pw.t = plane_t_[k];
        pw.level = level_[k];
        pw.footprint = Footprint(k);
        pw.coverage = coverage_[k] / pw.footprint;
        pw.q_C = plane_points_[k];
        pixel_weights_.push_back(pw);
      }
    }
    if (config_.method == CentroidMethod::kPlaneArea) {
      // The footprints above leave out the pixel's solid angle, 1 / (fx·fy).
      obs.area = weight_sum_ / (camera_.intrinsics().fx * camera_.intrinsics().fy);
      obs.moments = PlaneMoments(obs.p_C);  // before TiltVariance overwrites the weights
    }
    const Vector3 ray = obs.p_C.normalized();
    const double nr = n.dot(ray);
    var += plane_offset_variance() / (nr * nr) * ray * ray.transpose();
    double area_variance = 0;  // kPlaneArea only (TiltVariance)
    var += TiltVariance(component, saturated_weight, plane, obs.p_C, &area_variance);
    if (config_.method == CentroidMethod::kPlaneArea) {
      obs.area_sigma = std::sqrt(area_variance) / (camera_.intrinsics().fx * camera_.intrinsics().fy);
    }
  }
  // A range offset common to every pixel of a frame moves the estimate along its ray.
  const double common = jitter * jitter / frames;
  const Vector3 ray = obs.p_C.normalized();
  var += common * ray * ray.transpose();
  // The estimator's own error across the ray: κ² p² (I − r rᵀ), p the pixel's footprint.
  if (config_.model_sigma_px > 0) {
    const double footprint = obs.p_C.norm() / camera_.intrinsics().fx;
    const double s = config_.model_sigma_px * footprint;
    var += (s * s) * (Eigen::Matrix3d::Identity() - ray * ray.transpose());
  }
  obs.covariance_C = var;
  obs.sigma_C = var.diagonal().cwiseMax(0.0).cwiseSqrt();
  return obs;
}

void CentroidEstimator::IntersectRays(const Vector3& n, const Vector3& point_C) {
  const std::size_t count = samples_.size();
  rays_normal_ = n;
  rays_point_ = point_C;
  const double n_dot_m = n.dot(point_C);
  plane_points_.resize(count);
  n_dot_ray_.resize(count);
  plane_t_.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const Vector3& r = camera_.ray(samples_[k].index);
    n_dot_ray_[k] = n.dot(r);
    plane_t_[k] = n_dot_m / n_dot_ray_[k];
    plane_points_[k] = r * plane_t_[k];
  }
}

CentroidEstimator::TwoSurfaces CentroidEstimator::RingSurfaces() {
  // The ring-2 pixels' phasors turned to the disc's phase at each (its ray ∩ the plane of the
  // last IntersectRays): a pixel at the disc's range has phase 0, one Δr behind it κ·Δr.
  TwoSurfaces out;
  const double kappa = 4 * common::kPi * config_.modulation_frequency_hz / common::kSpeedOfLight;
  const double n_dot_m = rays_normal_.dot(rays_point_);
  int near = 0, far = 0;
  std::vector<double>& behind_far = ring_;  // free after Gather
  behind_far.clear();
  auto behind_of = [&](const RingPixel& p) {
    const double nr = rays_normal_.dot(camera_.ray(p.index));
    return std::abs(nr) > 1e-6 ? p.distance - n_dot_m / nr : kNaN;
  };
  for (const RingPixel& p : ring2_) {
    const double behind = behind_of(p);
    if (behind < config_.near_surface_m) {
      out.near += std::polar(p.amplitude, kappa * behind);
      ++near;
    } else if (behind >= config_.far_surface_m) {
      behind_far.push_back(behind);
    }
  }
  if (near == 0 || behind_far.empty()) return out;
  // The far surface: the far pixels within kFarSpread of their median range behind the disc
  // (a ring pixel that mixes the wall with a finger lies between them, and its lower amplitude
  // would make the far surface too dark).
  constexpr double kFarSpread = 0.03;  // m
  const auto mid = behind_far.begin() + static_cast<std::ptrdiff_t>(behind_far.size() / 2);
  std::nth_element(behind_far.begin(), mid, behind_far.end());
  const double median_far = *mid;
  for (const RingPixel& p : ring2_) {
    const double behind = behind_of(p);
    if (!(behind >= config_.far_surface_m) || std::abs(behind - median_far) > kFarSpread) continue;
    out.far += std::polar(p.amplitude, kappa * behind);
    ++far;
  }
  out.near /= near;
  out.far /= far;
  // In phase (no light coming in late): the pixel's phase cannot tell the two apart.
  const std::complex<double> b = out.far - out.near;
  out.valid = std::abs(b.imag()) > 1e-3 * std::abs(out.near) + 1e-12;
  return out;
}

Vector3 CentroidEstimator::PlaneEstimate(const Component& component, double saturated_weight,
                                         Eigen::Matrix3d* amplitude_variance) {
  const std::size_t count = samples_.size();
  const std::size_t in_comp = component_samples_;
  Eigen::Matrix3d var = Eigen::Matrix3d::Zero();
  Vector3 p_C;
  if (config_.method == CentroidMethod::kRayPlane) {
    const Vector3 ray = camera_.Unproject(PixelCentroidEq5(component, saturated_weight));
    p_C = ray * (rays_normal_.dot(rays_point_) / rays_normal_.dot(ray));
    if (amplitude_variance != nullptr) {
      const double w = component.sum_amplitude + saturated_weight * component.saturated_pixels;
      for (std::size_t k = 0; k < in_comp; ++k) {
        if (samples_[k].saturated) continue;
        const Vector3 d = plane_points_[k] - p_C;
        var += (sigma_amplitude_[k] * sigma_amplitude_[k] / (w * w)) * d * d.transpose();
      }
      *amplitude_variance += var;
    }
    return p_C;
  }
  // kPlaneArea. Coverage f = (A − A_bg)·t² / L(x), over the component and the ring of pixels
  // around it (which holds the disc's faint edge below the threshold), where L is the level
  // of a fully covered pixel: (A − A_bg)·t² of the core pixels fitted as a + b·x + c·y in
  // normalised image coordinates (x, y) = (r_x / r_z, r_y / r_z) relative to their mean, so
  // that a brightness slope across the face (the 1/t² of a tilt, the sheeting's entrance-
  // angle fall-off, uneven lighting) is measured rather than predicted from the tilt. Too
  // few or too clustered core pixels: a constant level (their mean); none: the brightest.
  coverage_.resize(count);
  std::vector<Eigen::Vector3d>& basis = basis_;
  basis.assign(count, Eigen::Vector3d::Zero());
  Eigen::Vector2d mean_xy = Eigen::Vector2d::Zero();
  int core = 0;
  double max_level = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = plane_t_[k];
    coverage_[k] = (samples_[k].amplitude - samples_[k].background) * t * t;
    const Vector3& r = camera_.ray(samples_[k].index);
    basis[k] = Eigen::Vector3d(1, r.x() / r.z(), r.y() / r.z());
    if (samples_[k].saturated || !samples_[k].in_component) continue;
    max_level = std::max(max_level, coverage_[k]);
    if (scratch_[k] > 0) {
      mean_xy += basis[k].tail<2>();
      ++core;
    }
  }
  if (core > 0) mean_xy /= core;
  // profile_[k]: pixel k is in the level fit. Once fitted, the core pixels more than
  // kProfileDrop below the level are left out and it is fitted again: they are partly
  // covered (core_fraction lets pixels of 95 % through), and a pixel that crosses that
  // limit from capture to capture would otherwise tip the slopes.
  profile_.assign(count, 0);
  for (std::size_t k = 0; k < count; ++k) {
    basis[k].tail<2>() -= mean_xy;
    profile_[k] = !samples_[k].saturated && samples_[k].in_component && scratch_[k] > 0;
  }
  Eigen::Matrix3d xtx_inv = Eigen::Matrix3d::Zero();
  Eigen::Vector3d beta = Eigen::Vector3d::Zero();
  int terms = 0;
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d xtx = Eigen::Matrix3d::Zero();
    Eigen::Vector3d xtc = Eigen::Vector3d::Zero();
    int used = 0;
    for (std::size_t k = 0; k < count; ++k) {
      if (!profile_[k]) continue;
      xtx += basis[k] * basis[k].transpose();
      xtc += basis[k] * coverage_[k];
      ++used;
    }
    // Slopes only with enough pixels spread over at least ~1 pixel in every direction.
    terms = used > 0 ? 1 : 0;
    if (used >= kMinProfilePixels) {
      const Eigen::Matrix2d spread = xtx.bottomRightCorner<2, 2>() / used;
      const double pixel = 1.0 / std::max(camera_.intrinsics().fx, camera_.intrinsics().fy);
      if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(spread, Eigen::EigenvaluesOnly)
              .eigenvalues()(0) >= 0.25 * pixel * pixel) {
        terms = 3;
      }
    }
    xtx_inv.setZero();
    beta.setZero();
    if (terms == 3) {
      xtx_inv = xtx.inverse();
      beta = xtx_inv * xtc;
    } else if (terms == 1) {
      xtx_inv(0, 0) = 1.0 / xtx(0, 0);
      beta(0) = xtc(0) * xtx_inv(0, 0);
    } else {
      beta(0) = max_level;
    }
    if (pass == 1 || terms == 0) break;
    int kept = 0, dropped = 0;
    for (std::size_t k = 0; k < count; ++k) {
      if (!profile_[k]) continue;
      if (coverage_[k] < (1 - kProfileDrop) * basis[k].dot(beta)) ++dropped; else ++kept;
    }
    if (dropped == 0 || kept < 1) break;
    for (std::size_t k = 0; k < count; ++k) {
      if (profile_[k] && coverage_[k] < (1 - kProfileDrop) * basis[k].dot(beta)) profile_[k] = 0;
    }
  }
  // The two-surface background of the rim pixels (CentroidConfig::two_surface_background).
  const TwoSurfaces surfaces = config_.two_surface_background ? RingSurfaces() : TwoSurfaces{};
  const double kappa = 4 * common::kPi * config_.modulation_frequency_hz / common::kSpeedOfLight;
  // level_[k]: L at pixel k, floored at half the mean level against wild extrapolation.
  level_.resize(count);
  Vector3 s = Vector3::Zero();
  double wsum = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = plane_t_[k];
    const double footprint = Footprint(k);
    const double level = std::max(basis[k].dot(beta), 0.5 * beta(0));
    level_[k] = level;
    double f = 1.0;
    if (samples_[k].saturated) {
      f = samples_[k].in_component ? 1.0 : 0.0;
    } else if (surfaces.valid && !samples_[k].interior && level > 0 && std::isfinite(samples_[k].distance)) {
      // Z = f·D + g·Z_far + (1 − f − g)·Z_near in the disc's phase at this pixel:
      // Z − Z_near = f·(D − Z_near) + g·(Z_far − Z_near), two real equations for f and g.
      const double disc = level / (t * t) + background_;  // a fully covered pixel's amplitude
      const std::complex<double> z = std::polar(samples_[k].amplitude, kappa * (samples_[k].distance - t));
      const std::complex<double> a = disc - surfaces.near, b = surfaces.far - surfaces.near, r = z - surfaces.near;
      const double det = a.real() * b.imag() - a.imag() * b.real();
      double g = (a.real() * r.imag() - a.imag() * r.real()) / det;
      f = (r.real() * b.imag() - r.imag() * b.real()) / det;
      if (!(g >= 0 && g <= 1)) {
        // The far share outside [0, 1] (noise, or a surface of neither kind): held at the
        // bound, f by least squares.
        g = std::clamp(std::isfinite(g) ? g : 0.0, 0.0, 1.0);
        f = std::real((r - g * b) * std::conj(a)) / std::norm(a);
      }
      f = std::max(f, 0.0);
    } else if (level > 0) {
      f = std::max(coverage_[k] / level, 0.0);
    }
    coverage_[k] = f * footprint;  // now the weight ω_k
    wsum += coverage_[k];
    s += coverage_[k] * plane_points_[k];
  }
  p_C = s / wsum;
  weight_sum_ = wsum;
  if (amplitude_variance == nullptr) return p_C;
  // Amplitude noise: with c_k = (A_k − A_bg)·t_k², ω_k = c_k·a_k / L_k (a_k the footprint)
  // (the one-level coverage's derivatives; a rim pixel's two-surface coverage moves with its
  // amplitude by about the same ∂f/∂A = t²/L, its phase's share is left out)
  // and L = bᵀ(XᵀX)⁻¹Xᵀc over the core pixels,
  //   ∂p/∂c_k = [a_k / L_k·(p_k − p) − M (XᵀX)⁻¹ b_k·[k core]] / Σω,
  //   M = Σ_j ω_j / L_j·(p_j − p) b_jᵀ  over the pixels whose f comes from their amplitude.
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    if (samples_[k].saturated || !(level_[k] > 0) || !(coverage_[k] > 0)) continue;
    m += (coverage_[k] / level_[k]) * (plane_points_[k] - p_C) * basis[k].transpose();
  }
  const Eigen::Matrix3d m_inv = m * xtx_inv;
  for (std::size_t k = 0; k < count; ++k) {
    if (samples_[k].saturated) continue;
    const double t2 = plane_t_[k] * plane_t_[k];
    Vector3 d = Vector3::Zero();
    if (coverage_[k] > 0 && level_[k] > 0) {
      d += Footprint(k) / level_[k] * (plane_points_[k] - p_C);
    }
    if (profile_[k] && terms > 0) d -= m_inv * basis[k];
    var += (sigma_amplitude_[k] * t2 / wsum) * (sigma_amplitude_[k] * t2 / wsum) * d * d.transpose();
  }
  *amplitude_variance += var;
  return p_C;
}

double CentroidEstimator::Footprint(std::size_t k) const {
  const double rz = camera_.ray(samples_[k].index).z();
  return plane_t_[k] * plane_t_[k] * rz * rz * rz / std::abs(n_dot_ray_[k]);
}

Vector2 CentroidEstimator::PlaneMoments(const Vector3& centre) const {
  // coverage_ holds the weights ω of the last PlaneEstimate (kPlaneArea), plane_points_ the
  // points on its plane. Each weight is the share of its pixel's footprint the disc covers,
  // so Σ ω q qᵀ over the pixel centres samples the disc convolved with one footprint: it
  // holds the disc's moment plus the footprint's own, which is taken off. A footprint on the
  // plane is the parallelogram spanned by a = ∂q/∂x / f_x and b = ∂q/∂y / f_y,
  // (x, y) = (r_x / r_z, r_y / r_z): with d = (x, y, 1) and q = s·d, s = n·m / n·d,
  // ∂q/∂x = s·(e_x − n_x·d / n·d) (likewise y); its own second moment is (a aᵀ + b bᵀ) / 12,
  // taken at the centre (across a disc it changes by a few % of a term of a few %).
  // (A disc of 2–4 pixels radius sampled so, at random offsets: within 4 % of r²/4.)
  const Vector3& n = rays_normal_;
  const Vector3 e1 = common::AnyOrthogonal(n), e2 = n.cross(e1);
  double sxx = 0, sxy = 0, syy = 0, wsum = 0;
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const double w = coverage_[k];
    if (!(w > 0)) continue;
    const Vector3 q = plane_points_[k] - centre;
    const double x = q.dot(e1), y = q.dot(e2);
    sxx += w * x * x;
    sxy += w * x * y;
    syy += w * y * y;
    wsum += w;
  }
  if (!(wsum > 0) || !(centre.z() > 0)) return Vector2::Constant(kNaN);
  const Vector3 d = centre / centre.z();
  const double nd = n.dot(d);
  const double s = n.dot(rays_point_) / nd;
  const Vector3 a = (s / camera_.intrinsics().fx) * (Vector3::UnitX() - (n.x() / nd) * d);
  const Vector3 b = (s / camera_.intrinsics().fy) * (Vector3::UnitY() - (n.y() / nd) * d);
  const double a1 = a.dot(e1), a2 = a.dot(e2), b1 = b.dot(e1), b2 = b.dot(e2);
  // The 2 × 2 moment in the basis e1, e2 of the plane, and its eigenvalues.
  const double mxx = sxx / wsum - (a1 * a1 + b1 * b1) / 12;
  const double mxy = sxy / wsum - (a1 * a2 + b1 * b2) / 12;
  const double myy = syy / wsum - (a2 * a2 + b2 * b2) / 12;
  const double mean = 0.5 * (mxx + myy);
  const double half_gap = std::sqrt(0.25 * (mxx - myy) * (mxx - myy) + mxy * mxy);
  return {mean - half_gap, mean + half_gap};
}

Eigen::Matrix3d CentroidEstimator::TiltVariance(const Component& component, double saturated_weight,
                                                const DiscPlane& plane, const Vector3& estimate,
                                                double* area_variance) {
  if (area_variance != nullptr) *area_variance = 0;
  if (!plane.fitted) return Eigen::Matrix3d::Zero();
  // The fit's normal error δ = −S⁻¹ Σ d_k ε_k over its points (d_k their offsets in the
  // plane, ε_k = σ_d,k·|n·r_k| their noise across it, S = Σ d_k d_kᵀ):
  //   Cov(δ) = S⁻¹ (Σ ε_k² d_k d_kᵀ) S⁻¹, in the basis e1, e2 of the plane.
  const Vector3& n = plane.normal_C;
  const Vector3 e1 = common::AnyOrthogonal(n), e2 = n.cross(e1);
  Eigen::Matrix2d s = Eigen::Matrix2d::Zero(), q = Eigen::Matrix2d::Zero();
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    if (!(scratch_[k] > 0)) continue;
    const Vector3 d3 = samples_[k].p - plane.point_C;
    const Eigen::Vector2d d(d3.dot(e1), d3.dot(e2));
    const double eps = sigma_range_[k] * n.dot(camera_.ray(samples_[k].index));
    s += d * d.transpose();
    q += eps * eps * d * d.transpose();
  }
  if (!(s.determinant() > 0)) return Eigen::Matrix3d::Zero();
  const Eigen::Matrix2d s_inv = s.inverse();
  const Eigen::Matrix2d cov = s_inv * q * s_inv;
  // ∂p/∂δ by forward differences of the estimator with the plane turned about its point
  // (`estimate` is the estimator at the fitted plane; the relative error of a forward
  // difference, about the step times the curvature, is far below what a 1σ needs).
  // The weights' sum Σ ω (the area) by the same differences: PlaneEstimate leaves it in
  // weight_sum_.
  constexpr double kStep = 1e-3;  // rad
  const double weight_sum = weight_sum_;
  Eigen::Matrix<double, 3, 2> j;
  Eigen::Vector2d j_area;
  for (int a = 0; a < 2; ++a) {
    const Vector3 e = a == 0 ? e1 : e2;
    IntersectRays((n + kStep * e).normalized(), plane.point_C);
    const Vector3 plus = PlaneEstimate(component, saturated_weight, nullptr);
    j.col(a) = (plus - estimate) / kStep;
    j_area(a) = (weight_sum_ - weight_sum) / kStep;
  }
  IntersectRays(n, plane.point_C);
  weight_sum_ = weight_sum;
  if (area_variance != nullptr && config_.method == CentroidMethod::kPlaneArea) {
    *area_variance = j_area.dot(cov * j_area);
  }
  return j * cov * j.transpose();
}

std::vector<TargetObservation> CentroidEstimator::EstimateAll(const tof::Frame& frame,
                                                              const Segmentation& segmentation) {
  std::vector<TargetObservation> out;
  out.reserve(segmentation.components.size());
  for (const Component& c : segmentation.components) out.push_back(Estimate(frame, segmentation, c));
  return out;
}

}  // namespace tofarm::targets
