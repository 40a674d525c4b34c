#include "tofarm/targets/precision_bound.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tofarm::targets {

using common::Vector2;
using common::Vector3;

namespace {

// c (3), A₀, b, two tilts of n, radius, two brightness slopes.
constexpr int kParams = 10;
constexpr int kSlopeParams = 8;  // index of the first brightness slope
using Params = Eigen::Matrix<double, kParams, 1>;

struct Model {
  Vector3 c, n;
  double a0, b, radius;
  Vector3 slope;  // relative brightness change per metre across the face, in C
};

Model ModelOf(const Params& p, const Vector3& n0, const Vector3& e1, const Vector3& e2) {
  Model m;
  m.c = p.head<3>();
  m.a0 = p(3);
  m.b = p(4);
  m.n = (n0 + p(5) * e1 + p(6) * e2).normalized();
  m.radius = p(7);
  m.slope = (p(8) * e1 + p(9) * e2) / p(7);
  return m;
}

// Coverage of one pixel given its sub-rays: Σ w·(t_c/t)²·(1 + slope·(q − c)) / S², with an
// anti-aliased edge of one sub-ray spacing `edge`; q the sub-ray's point on the plane.
double Coverage(const std::vector<Vector3>& sub_rays, std::size_t first, int count,
                const Vector3& c, const Vector3& n, double radius, double edge,
                const Vector3& slope = Vector3::Zero()) {
  const double n_dot_c = n.dot(c);
  const double t_c = c.norm();
  double sum = 0;
  for (int k = 0; k < count; ++k) {
    const Vector3& r = sub_rays[first + static_cast<std::size_t>(k)];
    const double nr = n.dot(r);
    if (!(std::abs(nr) > 1e-9)) continue;
    const double t = n_dot_c / nr;
    if (!(t > 0)) continue;
    const Vector3 q = r * t - c;
    const double rho = q.norm();
    const double w = std::clamp((radius - rho) / edge + 0.5, 0.0, 1.0);
    sum += w * (t_c / t) * (t_c / t) * (1 + slope.dot(q));
  }
  return sum / count;
}

std::vector<Vector3> SubRays(const tof::CameraModel& camera, int index, int s) {
  std::vector<Vector3> rays;
  rays.reserve(static_cast<std::size_t>(s) * s);
  const int u = index % camera.width(), v = index / camera.width();
  for (int a = 0; a < s; ++a) {
    for (int b = 0; b < s; ++b) {
      rays.push_back(camera.Unproject(Vector2(u + (b + 0.5) / s - 0.5, v + (a + 0.5) / s - 0.5)));
    }
  }
  return rays;
}

double EdgeWidth(const tof::CameraModel& camera, const DiscModel& disc, int s) {
  const Vector3 r = disc.center_C.normalized();
  return disc.center_C.norm() / (camera.intrinsics().fx * s) / std::max(std::abs(disc.normal_C.dot(r)), 0.1);
}

}  // namespace

void DiscBoundInputs::Validate(int pixel_count) const {
  if (!(full_amplitude > 0) || !std::isfinite(full_amplitude)) {
    throw std::invalid_argument("disc bound: full_amplitude must be > 0");
  }
  if (!std::isfinite(background_amplitude)) {
    throw std::invalid_argument("disc bound: background_amplitude must be finite");
  }
  if (static_cast<int>(sigma_range.size()) != pixel_count ||
      static_cast<int>(sigma_amplitude.size()) != pixel_count) {
    throw std::invalid_argument("disc bound: sigma_range and sigma_amplitude need " +
                                std::to_string(pixel_count) + " values, one per pixel");
  }
  if (!(common_mode_range_sigma >= 0)) {
    throw std::invalid_argument("disc bound: common_mode_range_sigma must be >= 0");
  }
  if (!(common_mode_pan_sigma >= 0 && common_mode_tilt_sigma >= 0)) {
    throw std::invalid_argument("disc bound: common_mode_pan_sigma and _tilt_sigma must be >= 0");
  }
  if (supersample < 1 || supersample > 64) {
    throw std::invalid_argument("disc bound: supersample must be in [1, 64]");
  }
  if (sensor_supersample < 0 || sensor_supersample > 64) {
    throw std::invalid_argument("disc bound: sensor_supersample must be in [0, 64]");
  }
  if (!(full_coverage > 0 && full_coverage <= 1)) {
    throw std::invalid_argument("disc bound: full_coverage must be in (0, 1]");
  }
}

double DiscCoverage(const tof::CameraModel& camera, const DiscModel& disc, int index,
                    int supersample) {
  const std::vector<Vector3> rays = SubRays(camera, index, supersample);
  return Coverage(rays, 0, supersample * supersample, disc.center_C, disc.normal_C.normalized(),
                  disc.radius, EdgeWidth(camera, disc, supersample));
}

DiscBound DiscCentreBound(const tof::CameraModel& camera, const DiscModel& disc,
                          const DiscBoundInputs& inputs) {
  inputs.Validate(camera.pixel_count());
  if (!(disc.radius > 0)) throw std::invalid_argument("disc bound: radius must be > 0");
  const auto centre_px = camera.Project(disc.center_C);
  if (!centre_px) throw std::invalid_argument("disc bound: the disc is not in front of the camera");
  const int s = inputs.supersample, per_pixel = s * s;
  const Vector3 n0 = disc.normal_C.normalized();
  const Vector3 e1 = common::AnyOrthogonal(n0), e2 = n0.cross(e1);
  const double edge = EdgeWidth(camera, disc, s);

  // The window: every pixel within the disc's projected radius plus three pixels.
  const double ray_cos = std::max(std::abs(n0.dot(disc.center_C.normalized())), 0.2);
  const double r_px = disc.radius / disc.center_C.norm() * camera.intrinsics().fx / ray_cos + 3;
  std::vector<int> window;
  for (int v = std::max(0, int(centre_px->y() - r_px)); v <= std::min(camera.height() - 1, int(centre_px->y() + r_px)); ++v) {
    for (int u = std::max(0, int(centre_px->x() - r_px)); u <= std::min(camera.width() - 1, int(centre_px->x() + r_px)); ++u) {
      window.push_back(v * camera.width() + u);
    }
  }
  std::vector<Vector3> sub_rays;
  sub_rays.reserve(window.size() * static_cast<std::size_t>(per_pixel));
  for (int i : window) {
    const std::vector<Vector3> r = SubRays(camera, i, s);
    sub_rays.insert(sub_rays.end(), r.begin(), r.end());
  }

  Params theta0;
  theta0 << disc.center_C, inputs.full_amplitude, inputs.background_amplitude, 0, 0, disc.radius, 0, 0;
  const std::size_t m = window.size();
  // Model outputs: m amplitudes, then m ranges.
  auto evaluate = [&](const Params& p, Eigen::VectorXd& out) {
    const Model model = ModelOf(p, n0, e1, e2);
    out.resize(static_cast<Eigen::Index>(2 * m));
    for (std::size_t k = 0; k < m; ++k) {
      const double f = Coverage(sub_rays, k * per_pixel, per_pixel, model.c, model.n, model.radius,
                                edge, model.slope);
      out(static_cast<Eigen::Index>(k)) = model.b + model.a0 * f;
      const Vector3& r = camera.ray(window[k]);
      out(static_cast<Eigen::Index>(m + k)) = model.n.dot(model.c) / model.n.dot(r);
    }
  };
  Eigen::VectorXd base, plus, minus;
  evaluate(theta0, base);
  std::vector<bool> full(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (inputs.sensor_supersample > 0) {
      // Flying-free as the sensor samples it: every one of its sub-rays hits the disc.
      const Vector3 n_true = disc.normal_C.normalized();
      bool all = true;
      for (const Vector3& r : SubRays(camera, window[k], inputs.sensor_supersample)) {
        const double t = n_true.dot(disc.center_C) / n_true.dot(r);
        all = all && t > 0 && (r * t - disc.center_C).norm() <= disc.radius;
      }
      full[k] = all;
    } else {
      full[k] = (base(static_cast<Eigen::Index>(k)) - inputs.background_amplitude) /
                    inputs.full_amplitude >= inputs.full_coverage;
    }
  }
  Eigen::MatrixXd J(static_cast<Eigen::Index>(2 * m), kParams);
  const double h[kParams] = {1e-5, 1e-5, 1e-5, 1e-4 * inputs.full_amplitude,
                             1e-4 * std::max(std::abs(inputs.background_amplitude), 1.0), 1e-4, 1e-4,
                             1e-5, 1e-4, 1e-4};
  for (int j = 0; j < kParams; ++j) {
    Params p = theta0, q = theta0;
    p(j) += h[j];
    q(j) -= h[j];
    evaluate(p, plus);
    evaluate(q, minus);
    J.col(j) = (plus - minus) / (2 * h[j]);
  }
  // Without the brightness slopes (a known profile) the problem has kSlopeParams parameters.
  const int used = inputs.known_brightness_profile ? kSlopeParams : kParams;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(used, used);
  DiscBound bound;
  for (std::size_t k = 0; k < m; ++k) {
    const int i = window[k];
    const double sa = inputs.sigma_amplitude[static_cast<std::size_t>(i)];
    if (std::isfinite(sa) && sa > 0) {
      const auto row = J.row(static_cast<Eigen::Index>(k)).head(used);
      F += row.transpose() * row / (sa * sa);
      ++bound.amplitude_pixels;
    }
    const double sd = inputs.sigma_range[static_cast<std::size_t>(i)];
    if (full[k] && std::isfinite(sd) && sd > 0) {
      const auto row = J.row(static_cast<Eigen::Index>(m + k)).head(used);
      F += row.transpose() * row / (sd * sd);
      ++bound.range_pixels;
    }
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(F);
  if (!lu.isInvertible()) {
    bound.covariance_C = common::Matrix3::Constant(std::numeric_limits<double>::infinity());
    bound.sigma_C = Vector3::Constant(std::numeric_limits<double>::infinity());
    bound.tilt_sigma = Vector2::Constant(std::numeric_limits<double>::infinity());
    return bound;
  }
  const Eigen::MatrixXd crb = lu.inverse();
  bound.tilt_sigma = crb.diagonal().segment<2>(5).cwiseMax(0.0).cwiseSqrt();
  const Vector3 r_c = disc.center_C.normalized();
  bound.covariance_C = crb.topLeftCorner<3, 3>() +
                       inputs.common_mode_range_sigma * inputs.common_mode_range_sigma * r_c * r_c.transpose();
  const double z = disc.center_C.z();
  bound.covariance_C(0, 0) += std::pow(z * inputs.common_mode_pan_sigma, 2);
  bound.covariance_C(1, 1) += std::pow(z * inputs.common_mode_tilt_sigma, 2);
  bound.sigma_C = bound.covariance_C.diagonal().cwiseMax(0.0).cwiseSqrt();
  return bound;
}

}  // namespace tofarm::targets
