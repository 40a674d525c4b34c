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
  box_u0_ = std::max(component.min_u - 2, 0);
  box_v0_ = std::max(component.min_v - 2, 0);
  const int bu1 = std::min(component.max_u + 2, w_img - 1);
  const int bv1 = std::min(component.max_v + 2, h_img - 1);
  box_w_ = bu1 - box_u0_ + 1;
  box_h_ = bv1 - box_v0_ + 1;
  // mask_: 1 component, 2 touching it (ring 1), 3 touching ring 1 (ring 2), 0 elsewhere.
  mask_.assign(static_cast<std::size_t>(box_w_) * box_h_, 0);
  const std::uint32_t* uv = segmentation.pixel_uv.data() + component.first_pixel;
  for (int k = 0; k < component.area; ++k) {
    mask_[static_cast<std::size_t>((UnpackV(uv[k]) - box_v0_) * box_w_ + (UnpackU(uv[k]) - box_u0_))] = 1;
  }
  auto at = [&](int bu, int bv) -> std::uint8_t {
    if (bu < 0 || bv < 0 || bu >= box_w_ || bv >= box_h_) return 0;
    return mask_[static_cast<std::size_t>(bv * box_w_ + bu)];
  };
  samples_.clear();
  ring_.clear();
  ring_uv_.clear();
  auto add = [&](int i, int u, int v, bool in_component) {
    PixelSample s;
    s.index = i;
    s.amplitude = frame.amplitude[i];
    s.saturated = (frame.flags[i] & tof::kPixelSaturated) != 0;
    s.valid = Finite3(frame, i);
    s.p = s.valid ? Vector3(frame.x[i], frame.y[i], frame.z[i]) : Vector3::Constant(kNaN);
    s.in_component = in_component;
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
        if (nu < 0 || nv < 0 || nu >= box_w_ || nv >= box_h_) continue;
        std::uint8_t& m = mask_[static_cast<std::size_t>(nv * box_w_ + nu)];
        if (m != 0) continue;
        m = value;
        const int i = (nv + box_v0_) * w_img + nu + box_u0_;
        if (value == 2) {
          ring_uv_.push_back(PackUv(nu, nv));
          add(i, nu + box_u0_, nv + box_v0_, false);
        } else if (!(frame.flags[i] & tof::kPixelSaturated)) {
          ring_.push_back(frame.amplitude[i]);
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
  // Reference level of a fully covered pixel: the median over interior pixels.
  ring_.clear();
  double max_level = 0;
  for (std::size_t k = 0; k < component_samples_; ++k) {
    if (samples_[k].saturated) continue;
    const double level = samples_[k].amplitude - background_;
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
    return obs;
  }
  obs.has_position = true;
  const DiscPlane& plane = obs.plane;
  const Vector3& n = plane.normal_C;
  const double n_dot_m = n.dot(plane.point_C);
  const std::size_t count = samples_.size();
  const std::size_t in_comp = component_samples_;

  // Per-pixel range and amplitude noise (1σ).
  const double spread = std::max(plane.rms, config_.min_plane_sigma);
  const double range_per_radian =
      common::kSpeedOfLight / (4 * common::kPi * config_.modulation_frequency_hz);
  sigma_range_.resize(count);
  sigma_amplitude_.resize(count);
  const bool averaged = frame.averaged();
  for (std::size_t k = 0; k < count; ++k) {
    const int i = samples_[k].index;
    double sd = spread, sa = kNaN;
    if (averaged && frame.count[i] >= 2) {
      const double root_n = std::sqrt(static_cast<double>(frame.count[i]));
      if (std::isfinite(frame.distance_std[i])) sd = frame.distance_std[i] / root_n;
      if (std::isfinite(frame.amplitude_std[i])) sa = frame.amplitude_std[i] / root_n;
    }
    if (!std::isfinite(sa)) sa = samples_[k].amplitude * sd / range_per_radian;
    sigma_range_[k] = sd;
    sigma_amplitude_[k] = sa;
  }

  // Each pixel's ray ∩ plane: n·r, the distance t along the ray and the point.
  plane_points_.resize(count);
  n_dot_ray_.resize(count);
  plane_t_.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const Vector3& r = camera_.ray(samples_[k].index);
    n_dot_ray_[k] = n.dot(r);
    plane_t_[k] = n_dot_m / n_dot_ray_[k];
    plane_points_[k] = r * plane_t_[k];
  }

  // Range noise through the plane's offset (plane-based estimators): the plane moves along n
  // by δ with σ_δ² = Σ w² (σ_d·|n·r|)² / (Σ w)², and a point on it along its ray by δ / |n·r|.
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

  // Only the variances are reported, so only the diagonal of the covariance is summed.
  Vector3 var = Vector3::Zero();
  switch (config_.method) {
    case CentroidMethod::kEq6:
    case CentroidMethod::kFilledEq6: {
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
        if (ps.valid) var += (a * a * sigma_range_[k] * sigma_range_[k]) * r.cwiseAbs2();
        if (!ps.saturated) {
          const Vector3 d = p - obs.p_C;
          var += (sigma_amplitude_[k] * sigma_amplitude_[k]) * d.cwiseAbs2();
        }
      }
      var /= w * w;
      break;
    }
    case CentroidMethod::kRayPlane: {
      const Vector3 ray = camera_.Unproject(obs.pixel);
      const double nr = n.dot(ray);
      obs.p_C = ray * (n_dot_m / nr);
      var += plane_offset_variance() / (nr * nr) * ray.cwiseAbs2();
      const double w = component.sum_amplitude + saturated_weight * component.saturated_pixels;
      for (std::size_t k = 0; k < in_comp; ++k) {
        if (samples_[k].saturated) continue;
        const Vector3 d = plane_points_[k] - obs.p_C;
        var += (sigma_amplitude_[k] * sigma_amplitude_[k] / (w * w)) * d.cwiseAbs2();
      }
      break;
    }
    case CentroidMethod::kPlaneArea: {
      // Coverage f = (A − A_bg)·t² / (that of a fully covered pixel), over the component and
      // the ring of pixels around it (which holds the disc's faint edge below the threshold).
      coverage_.resize(count);
      double full_sum = 0, full_max = 0;
      int full_count = 0;
      for (std::size_t k = 0; k < count; ++k) {
        const double t = plane_t_[k];
        coverage_[k] = (samples_[k].amplitude - background_) * t * t;
        if (samples_[k].saturated || !samples_[k].in_component) continue;
        full_max = std::max(full_max, coverage_[k]);
        if (samples_[k].interior) {
          full_sum += coverage_[k];
          ++full_count;
        }
      }
      const double full = full_count > 0 ? full_sum / full_count : full_max;
      Vector3 s = Vector3::Zero();
      double wsum = 0;
      for (std::size_t k = 0; k < count; ++k) {
        const double rz = camera_.ray(samples_[k].index).z();
        const double t = plane_t_[k];
        // Plane area of the pixel's footprint: solid angle (∝ r_z³) · t² / |n·r|.
        const double footprint = t * t * rz * rz * rz / std::abs(n_dot_ray_[k]);
        double f = 1.0;
        if (samples_[k].saturated) {
          f = samples_[k].in_component ? 1.0 : 0.0;
        } else if (full > 0) {
          f = std::max(coverage_[k] / full, 0.0);
        }
        coverage_[k] = f * footprint;  // now the weight ω_k
        // dω/dA, for the amplitude-noise propagation.
        sigma_amplitude_[k] *= samples_[k].saturated || !(full > 0) ? 0.0 : footprint * t * t / full;
        wsum += coverage_[k];
        s += coverage_[k] * plane_points_[k];
      }
      obs.p_C = s / wsum;
      const Vector3 ray = obs.p_C.normalized();
      const double nr = n.dot(ray);
      var += plane_offset_variance() / (nr * nr) * ray.cwiseAbs2();
      for (std::size_t k = 0; k < count; ++k) {
        const Vector3 d = plane_points_[k] - obs.p_C;
        var += (sigma_amplitude_[k] * sigma_amplitude_[k] / (wsum * wsum)) * d.cwiseAbs2();
      }
      break;
    }
  }
  obs.sigma_C = var.cwiseMax(0.0).cwiseSqrt();
  return obs;
}

std::vector<TargetObservation> CentroidEstimator::EstimateAll(const tof::Frame& frame,
                                                              const Segmentation& segmentation) {
  std::vector<TargetObservation> out;
  out.reserve(segmentation.components.size());
  for (const Component& c : segmentation.components) out.push_back(Estimate(frame, segmentation, c));
  return out;
}

}  // namespace tofarm::targets
