#include "tofarm/calib/circle_fit.h"

#include <Eigen/SVD>
#include <cmath>

namespace tofarm::calib {
namespace {

using common::Vector2;
using common::Vector3;

double RadialRms(const std::vector<Vector3>& points, const Circle3& c) {
  double sum = 0;
  for (const Vector3& p : points) {
    const Vector3 d = p - c.center;
    const double h = d.dot(c.normal);
    const double radial = (d - h * c.normal).norm() - c.radius;
    sum += radial * radial + h * h;
  }
  return std::sqrt(sum / points.size());
}

std::optional<Circle3> Circumcircle(const Vector3& p0, const Vector3& p1, const Vector3& p2) {
  const Vector3 a = p1 - p0, b = p2 - p0;
  const Vector3 n = a.cross(b);
  const double n2 = n.squaredNorm();
  if (n2 <= 1e-18 * a.squaredNorm() * b.squaredNorm() || n2 == 0.0) return std::nullopt;
  Circle3 c;
  c.center = p0 + (a.squaredNorm() * b - b.squaredNorm() * a).cross(n) / (2.0 * n2);
  c.normal = n.normalized();
  c.radius = (p0 - c.center).norm();
  return c;
}

}  // namespace

std::optional<Circle3> FitCircle(const std::vector<Vector3>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 3) return std::nullopt;
  if (n == 3) return Circumcircle(points[0], points[1], points[2]);

  Vector3 mean = Vector3::Zero();
  for (const Vector3& p : points) mean += p;
  mean /= n;
  Eigen::MatrixXd centered(n, 3);
  for (int i = 0; i < n; ++i) centered.row(i) = (points[i] - mean).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centered, Eigen::ComputeThinV);
  const Eigen::Vector3d s = svd.singularValues();
  if (s[1] <= 1e-9 * s[0] || s[0] == 0.0) return std::nullopt;  // collinear
  const Vector3 e1 = svd.matrixV().col(0), e2 = svd.matrixV().col(1);
  const Vector3 normal = svd.matrixV().col(2);

  std::vector<Vector2> q(n);
  for (int i = 0; i < n; ++i) q[i] = Vector2((points[i] - mean).dot(e1), (points[i] - mean).dot(e2));
  // Algebraic (Kåsa) fit: x² + y² + D x + E y + F = 0.
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd rhs(n);
  for (int i = 0; i < n; ++i) {
    A.row(i) << q[i].x(), q[i].y(), 1.0;
    rhs[i] = -q[i].squaredNorm();
  }
  const Eigen::Vector3d def = A.colPivHouseholderQr().solve(rhs);
  Vector2 c2(-def[0] / 2, -def[1] / 2);
  double r = std::sqrt(std::max(0.0, c2.squaredNorm() - def[2]));
  // Geometric refinement: minimise Σ (|q − c| − r)² by Gauss–Newton.
  for (int iteration = 0; iteration < 20; ++iteration) {
    Eigen::MatrixXd J(n, 3);
    Eigen::VectorXd res(n);
    for (int i = 0; i < n; ++i) {
      const Vector2 d = q[i] - c2;
      const double len = d.norm();
      if (len == 0.0) return std::nullopt;
      res[i] = len - r;
      J.row(i) << -d.x() / len, -d.y() / len, -1.0;
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-res);
    c2 += step.head<2>();
    r += step[2];
    if (step.norm() < 1e-15 * std::max(1.0, r)) break;
  }
  Circle3 c;
  c.center = mean + c2.x() * e1 + c2.y() * e2;
  c.normal = normal;
  c.radius = std::abs(r);
  c.rms_residual = RadialRms(points, c);
  return c;
}

std::optional<AxisFit> FitCommonAxis(const std::vector<std::vector<Vector3>>& point_sets) {
  AxisFit fit;
  std::vector<double> weights;
  for (const auto& set : point_sets) {
    if (set.size() < 3) continue;
    std::optional<Circle3> c = FitCircle(set);
    if (!c) continue;
    if (!fit.circles.empty() && c->normal.dot(fit.circles.front().normal) < 0) {
      c->normal = -c->normal;
    }
    fit.circles.push_back(*c);
    weights.push_back(set.size() * c->radius * c->radius);
  }
  if (fit.circles.empty()) return std::nullopt;
  Vector3 direction = Vector3::Zero();
  for (std::size_t k = 0; k < fit.circles.size(); ++k) direction += weights[k] * fit.circles[k].normal;
  fit.direction = direction.normalized();
  for (Circle3& c : fit.circles) c.normal = fit.direction;  // the combined axis
  Vector3 point = Vector3::Zero();
  for (const Circle3& c : fit.circles) point += c.center;
  fit.point = point / fit.circles.size();
  double sum = 0;
  for (const Circle3& c : fit.circles) {
    const Vector3 d = c.center - fit.point;
    sum += (d - d.dot(fit.direction) * fit.direction).squaredNorm();
  }
  fit.center_rms = std::sqrt(sum / fit.circles.size());
  return fit;
}

}  // namespace tofarm::calib
