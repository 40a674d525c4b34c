#include "tofarm/calib/line_fit.h"

#include "tofarm/arm/arm_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace tofarm::calib {
namespace {

struct Ols {
  bool ok = false;
  double gain = 0, offset = 0, gain_sigma = 0, offset_sigma = 0, r2 = 0, rms = 0;
};

Ols FitOls(const std::vector<double>& x, const std::vector<double>& y,
           const std::vector<bool>& kept) {
  Ols f;
  double n = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!kept[i]) continue;
    n += 1;
    mx += x[i] - arm::kNeutralPulseUs;
    my += y[i];
  }
  if (n < 2) return f;
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!kept[i]) continue;
    const double dx = x[i] - arm::kNeutralPulseUs - mx, dy = y[i] - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  if (sxx <= 0) return f;
  f.ok = true;
  f.gain = sxy / sxx;
  f.offset = my - f.gain * mx;
  double ss_res = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!kept[i]) continue;
    const double r = y[i] - (f.offset + f.gain * (x[i] - arm::kNeutralPulseUs));
    ss_res += r * r;
  }
  f.r2 = syy > 0 ? 1.0 - ss_res / syy : 1.0;
  f.rms = std::sqrt(ss_res / n);
  if (n > 2) {
    const double s2 = ss_res / (n - 2);
    f.gain_sigma = std::sqrt(s2 / sxx);
    f.offset_sigma = std::sqrt(s2 * (1.0 / n + mx * mx / sxx));
  }
  return f;
}

double Median(std::vector<double> v) {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + m));
}

}  // namespace

void LineFitConfig::Validate() const {
  if (!(k_sigma > 0)) throw std::invalid_argument("LineFitConfig.k_sigma must be > 0");
  if (!(floor_deg >= 0)) throw std::invalid_argument("LineFitConfig.floor_deg must be >= 0");
  if (min_points < 3) throw std::invalid_argument("LineFitConfig.min_points must be >= 3");
}

LineFit FitLineRobust(const std::vector<double>& pulse_us, const std::vector<double>& angle_deg,
                      const LineFitConfig& config) {
  config.Validate();
  if (pulse_us.size() != angle_deg.size()) {
    throw std::invalid_argument("FitLineRobust: pulse and angle lists differ in length");
  }
  const std::size_t n = pulse_us.size();
  LineFit fit;
  fit.kept.assign(n, true);
  fit.residual_deg.assign(n, 0.0);
  std::vector<std::string> reasons(n);
  if (!FitOls(pulse_us, angle_deg, fit.kept).ok) return fit;
  // A line that outliers cannot pull (Theil–Sen: the median of the pairwise slopes, the
  // median intercept): least squares would drag the line towards an outlier at the end of
  // a sweep, where the paper's first-point deviation sits, and hide it.
  std::vector<double> slopes;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = i + 1; k < n; ++k) {
      if (pulse_us[k] != pulse_us[i]) slopes.push_back((angle_deg[k] - angle_deg[i]) / (pulse_us[k] - pulse_us[i]));
    }
  }
  const double slope = Median(slopes);
  std::vector<double> intercepts(n);
  for (std::size_t i = 0; i < n; ++i) intercepts[i] = angle_deg[i] - slope * (pulse_us[i] - arm::kNeutralPulseUs);
  const double intercept = Median(intercepts);
  std::vector<double> robust_residual(n), abs_res(n);
  for (std::size_t i = 0; i < n; ++i) {
    robust_residual[i] = angle_deg[i] - (intercept + slope * (pulse_us[i] - arm::kNeutralPulseUs));
    abs_res[i] = std::abs(robust_residual[i]);
  }
  const double sigma = 1.4826 * Median(abs_res);
  const double threshold = std::max(config.k_sigma * sigma, config.floor_deg);
  // Reject the worst first, never below min_points.
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return abs_res[a] > abs_res[b]; });
  int kept = static_cast<int>(n);
  for (std::size_t i : order) {
    if (abs_res[i] <= threshold || kept <= config.min_points) break;
    fit.kept[i] = false;
    --kept;
    std::ostringstream why;
    why.precision(3);
    why << "residual " << robust_residual[i] << " deg from the robust line exceeds " << threshold
        << " deg (max of " << config.k_sigma << " x robust sigma " << sigma << " deg and floor "
        << config.floor_deg << " deg)";
    reasons[i] = why.str();
  }
  Ols ols = FitOls(pulse_us, angle_deg, fit.kept);
  if (!ols.ok) {
    fit.kept.assign(n, true);
    ols = FitOls(pulse_us, angle_deg, fit.kept);
  }
  for (std::size_t i = 0; i < n; ++i) {
    fit.residual_deg[i] = angle_deg[i] - (ols.offset + ols.gain * (pulse_us[i] - arm::kNeutralPulseUs));
    if (!fit.kept[i]) {
      fit.rejected.push_back({pulse_us[i], fit.residual_deg[i], reasons[i]});
    }
  }
  fit.ok = true;
  fit.gain_deg_per_us = ols.gain;
  fit.offset_deg = ols.offset;
  fit.r2 = ols.r2;
  fit.residual_rms_deg = ols.rms;
  fit.gain_sigma_deg_per_us = ols.gain_sigma;
  fit.offset_sigma_deg = ols.offset_sigma;
  return fit;
}

}  // namespace tofarm::calib
