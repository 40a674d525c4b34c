#pragma once
/// One quality gate of a calibration with the value it judged: the disc-based estimator's
/// (report::QualityGates) and the markerless shape fit's (markerless::QualityGates), as the
/// results file's `gates` carry them (docs/formats.md).

#include <string>

namespace tofarm::calib {

struct QualityGate {
  std::string name;
  double value = 0;
  double bar = 0;
  bool at_most = true;  ///< the value must be ≤ bar (else ≥ bar)
  std::string unit;
  bool pass = true;
};

}  // namespace tofarm::calib
