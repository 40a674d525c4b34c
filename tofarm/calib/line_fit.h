#pragma once
/// The robust straight-line fit of a servo sweep: measured joint angle against pulse width,
///   angle_deg = offset_deg + gain_deg_per_us · (pulse_us − 1500)
/// (the paper's Figure 6), with r², residuals and outlier rejection.

#include <string>
#include <vector>

#include "tofarm/calib/calibration_file.h"

namespace tofarm::calib {

/// When a sweep point counts as an outlier.
struct LineFitConfig {
  /// A point is rejected when its residual from the robust line exceeds
  /// max(k_sigma · σ, floor_deg), σ = 1.4826 · median |residual|.
  double k_sigma = 4.0;
  double floor_deg = 0.5;
  /// Never keep fewer points than this (rejection stops).
  int min_points = 4;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

struct LineFit {
  bool ok = false;  ///< false: fewer than two distinct pulse widths
  double gain_deg_per_us = 0;
  double offset_deg = 0;  ///< fitted angle at 1500 µs
  double r2 = 0;          ///< 1 − SS_res / SS_tot over the kept points
  double residual_rms_deg = 0;
  /// 1σ of gain and offset from the residual scatter (ordinary least squares).
  double gain_sigma_deg_per_us = 0;
  double offset_sigma_deg = 0;
  std::vector<bool> kept;  ///< per input point
  std::vector<double> residual_deg;  ///< per input point, measured − fitted (final line)
  std::vector<RejectedPoint> rejected;
};

/// Fits a robust line first (Theil–Sen), rejects the points whose residual from it exceeds
/// the threshold (worst first, keeping at least min_points), then fits the kept points by
/// least squares; r², residuals and 1σ are those of the final line.
LineFit FitLineRobust(const std::vector<double>& pulse_us, const std::vector<double>& angle_deg,
                      const LineFitConfig& config = {});

}  // namespace tofarm::calib
