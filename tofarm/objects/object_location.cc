#include "tofarm/objects/object_location.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace tofarm::objects {
namespace {

// Where the amplitude-weighted centroid of an upright cylinder's visible side lies in front of
// its axis, in radii: the pixels sample the side evenly across the line of sight, and a
// diffuse surface's amplitude falls with the cosine of incidence, so the Eq. 6 weights are
// √(1 − s²) at s radii off the centre line and the centroid is ∫(1 − s²) / ∫√(1 − s²) =
// (4/3) / (π/2) ≈ 0.849 r in front. Its 1σ, 0.15 r, spans uneven lighting and mixed edge pixels.
constexpr double kAxisPrior = 4.0 / 3.0 / (std::numbers::pi / 2);
constexpr double kAxisPriorSigma = 0.15;

using common::Vector3;

std::optional<TablePlane> FitPlane(const std::vector<Vector3>& points) {
  if (points.size() < 6) return std::nullopt;
  std::vector<Vector3> used = points;
  TablePlane plane;
  for (int round = 0; round < 2; ++round) {
    Vector3 mean = Vector3::Zero();
    for (const Vector3& p : used) mean += p;
    mean /= static_cast<double>(used.size());
    common::Matrix3 cov = common::Matrix3::Zero();
    for (const Vector3& p : used) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<common::Matrix3> eig(cov);
    Vector3 n = eig.eigenvectors().col(0);
    if (n.dot(-mean) < 0) n = -n;  // face the camera, at C's origin
    plane.point_C = mean;
    plane.normal_C = n;
    std::vector<double> dist;
    for (const Vector3& p : points) dist.push_back(std::abs(n.dot(p - mean)));
    std::vector<double> sorted = dist;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = std::max(3 * 1.4826 * sorted[sorted.size() / 2], 0.002);
    double ss = 0;
    int count = 0;
    std::vector<Vector3> next;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (dist[i] <= limit) {
        next.push_back(points[i]);
        ss += dist[i] * dist[i];
        ++count;
      }
    }
    plane.rms = count > 0 ? std::sqrt(ss / count) : 0;
    plane.points = count;
    if (next.size() < 6) return std::nullopt;
    used = std::move(next);
  }
  return plane;
}

}  // namespace

std::optional<ObjectEstimate> LocateObject(const BackgroundModel& bg, const tof::Frame& f, const ChangeSegment& s,
                                           std::string* reason) {
  const int w = f.width;
  auto point = [&](const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z, int i) {
    const auto k = static_cast<std::size_t>(i);
    return Vector3(x[k], y[k], z[k]);
  };
  std::vector<std::uint8_t> in_segment(static_cast<std::size_t>(f.pixel_count()), 0);
  for (const int i : s.pixels) in_segment[static_cast<std::size_t>(i)] = 1;

  // The table: background points in a band below the segment.
  std::vector<Vector3> table_points;
  const int band = std::max(6, (s.max_v - s.min_v + 1) / 2);
  const int margin = std::max(3, (s.max_u - s.min_u + 1) / 2);
  for (int v = s.max_v + 2; v <= std::min(f.height - 1, s.max_v + 1 + band); ++v) {
    for (int u = std::max(0, s.min_u - margin); u <= std::min(w - 1, s.max_u + margin); ++u) {
      const int i = v * w + u;
      if (bg.valid(i) && !in_segment[static_cast<std::size_t>(i)]) table_points.push_back(point(bg.x, bg.y, bg.z, i));
    }
  }
  const std::optional<TablePlane> table = FitPlane(table_points);
  if (!table) {
    if (reason) *reason = "no table seen below the object in the background";
    return std::nullopt;
  }
  const Vector3 n = table->normal_C;
  auto height_of = [&](const Vector3& p) { return n.dot(p - table->point_C); };

  ObjectEstimate e;
  e.table = *table;
  std::vector<Vector3> pts;
  std::vector<double> amp;
  Vector3 sum = Vector3::Zero();
  double sum_a = 0;
  for (const int i : s.pixels) {
    if (!f.valid(i)) continue;
    const Vector3 p = point(f.x, f.y, f.z, i);
    const double a = std::max(0.0f, f.amplitude[static_cast<std::size_t>(i)]);
    pts.push_back(p);
    amp.push_back(a);
    sum += a * p;  // Eq. 6
    sum_a += a;
  }
  e.pixels = static_cast<int>(pts.size());
  if (e.pixels < 5 || !(sum_a > 0)) {
    if (reason) *reason = "the object has fewer than 5 valid pixels";
    return std::nullopt;
  }
  e.surface_C = sum / sum_a;
  for (const Vector3& p : pts) e.height = std::max(e.height, height_of(p));

  // Horizontal line of sight (away from the camera) and the across direction.
  Vector3 sight = e.surface_C - n.dot(e.surface_C) * n;
  sight.normalize();
  const Vector3 across = n.cross(sight).normalized();
  double lo = 1e9, hi = -1e9;
  for (const Vector3& p : pts) {
    lo = std::min(lo, across.dot(p));
    hi = std::max(hi, across.dot(p));
  }
  // One pixel's footprint across: the median spacing of horizontally neighbouring pixels.
  std::vector<double> spacing;
  for (const int i : s.pixels) {
    const int j = i + 1;
    if (i % w + 1 < w && f.valid(i) && f.valid(j) && in_segment[static_cast<std::size_t>(j)]) {
      spacing.push_back(std::abs(across.dot(point(f.x, f.y, f.z, j) - point(f.x, f.y, f.z, i))));
    }
  }
  double pitch = 0;
  if (!spacing.empty()) {
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    pitch = spacing[spacing.size() / 2];
  }
  e.width = hi - lo + pitch;
  {
    // Across the rows of the side (below the top quarter, above the bottom tenth): the row's
    // segment pixels, and the same grown into neighbours nearer than the background at all
    // (by > 4 mm: the partly covered edge pixels). The object's edge crosses the edge pixels,
    // so it spans on average the mean of the two counts (edge pixels at half).
    double sum = 0;
    int count = 0;
    const int rows = s.max_v - s.min_v + 1;
    for (int v = s.min_v + rows / 4; v <= s.max_v - rows / 10; ++v) {
      int a = w, b = -1;
      for (const int i : s.pixels) {
        if (i / w == v) {
          a = std::min(a, i % w);
          b = std::max(b, i % w);
        }
      }
      if (b < a) continue;
      const int plain = b - a + 1;
      // Nearer by more than 4 mm and than twice the difference's σ (the frames' noise is
      // independent: at 1.3 m σ is about 17 mm, and a 4 mm step alone grew the rows into
      // the table beside the object, 25 mm wide for 20).
      auto nearer = [&](int u) {
        const int i = v * w + u;
        if (u < 0 || u >= w || !f.valid(i) || !bg.valid(i)) return false;
        const auto k = static_cast<std::size_t>(i);
        const double n_f = f.averaged() ? std::max<double>(f.count[k], 1) : 1.0;
        return bg.distance[k] - f.distance[k] > std::max(0.004, 2 * DifferenceSigma(bg, f, k, n_f));
      };
      while (nearer(a - 1)) --a;
      while (nearer(b + 1)) ++b;
      sum += 0.5 * (plain + (b - a + 1));
      ++count;
    }
    if (count > 0 && pitch > 0) e.width = pitch * sum / count;
  }
  const double r = e.width / 2;

  // The axis: behind the side points' centroid along the horizontal line of sight.
  std::vector<Vector3> side;
  Vector3 side_sum = Vector3::Zero();
  double side_a = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (height_of(pts[i]) < 0.8 * e.height) {
      const Vector3 flat = pts[i] - height_of(pts[i]) * n;  // onto the plane
      side.push_back(flat);
      side_sum += amp[i] * flat;
      side_a += amp[i];
    }
  }
  Vector3 foot;
  if (side.size() >= 5 && side_a > 0 && r > 0) {  // r = 0: the search below would not advance
    const Vector3 c = side_sum / side_a;
    double best_t = 0, best_cost = 1e300;
    for (double t = 0; t <= 2 * r; t += r / 400) {
      const Vector3 a = c + t * sight;
      double cost = 0;
      for (const Vector3& p : side) {
        const double dr = (p - a).norm() - r;
        cost += dr * dr;
      }
      if (cost < best_cost) {
        best_cost = cost;
        best_t = t;
      }
    }
    // The fit alone wanders where the side points are few and noisy (a 20 mm cylinder 1.2 m
    // away: 20 pixels, 12 mm behind the truth once), and its noise pushes t outwards. So it is
    // weighted by its own variance (its residuals over its curvature) against the prior.
    const Vector3 a = c + best_t * sight;
    double curvature = 0;
    for (const Vector3& p : side) {
      const double d = std::max((p - a).norm(), 1e-9);
      const double j = (p - a).dot(sight) / d;
      curvature += j * j;
    }
    const double var_fit = curvature > 0 ? best_cost / static_cast<double>(side.size() - 1) / curvature : 1e300;
    const double var_prior = std::pow(kAxisPriorSigma * r, 2);
    best_t = (best_t / var_fit + kAxisPrior * r / var_prior) / (1 / var_fit + 1 / var_prior);
    foot = c + best_t * sight;
  } else {
    const Vector3 c = e.surface_C - height_of(e.surface_C) * n;
    foot = c + kAxisPrior * r * sight;
  }
  e.axis_foot_C = foot;
  e.axis_C = foot + 0.5 * e.height * n;
  return e;
}

}  // namespace tofarm::objects
