#pragma once
/// Naming targets shoulder, elbow, wrist (and tool) from their known separations, as the
/// paper does: every assignment of observed targets to names is scored by how well its
/// chain separations match the arm's, and the best one within a tolerance wins. When two
/// assignments fit about equally (the paper's failure case: the wrist as far from the
/// shoulder as a link is long) the result says so instead of guessing; predicted positions
/// (from the kinematic model) decide between such assignments.
///
/// Positions are in any one frame (C in practice), metres.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"

namespace tofarm::targets {

/// Names are arm::Target (one identity for targets, calib and sim); arm::TargetName spells them.
using arm::Target;

/// The separations between consecutive targets along the arm, m. The targets sit on the
/// joint axes at the same distance from the arm's centre plane, so these equal the joint
/// separations (the AL5D's L1 and L2, and the tool target's distance from the wrist).
struct TargetSeparations {
  double shoulder_elbow = 0.1465;
  double elbow_wrist = 0.1865;
  /// nullopt: three targets, as in the paper.
  std::optional<double> wrist_tool = 0.060;

  int target_count() const { return wrist_tool ? 4 : 3; }
  /// Throws std::invalid_argument when a separation is not positive and finite.
  void Validate() const;
};

struct IdentificationConfig {
  TargetSeparations separations;
  /// The largest error of any one separation an assignment may have, m.
  double tolerance = 0.010;
  /// Two assignments whose RMS separation errors differ by less than this are ambiguous, m.
  /// Targets measured to 0.1–0.3 mm give RMS separation errors below 0.3 mm, so 1 mm is
  /// several standard deviations.
  double ambiguity_margin = 0.001;
  /// With predictions: the largest RMS distance between the assigned targets and their
  /// predicted positions, m, and the margin that separates two candidate assignments.
  double prediction_tolerance = 0.050;
  double prediction_margin = 0.010;
  /// Only the first this many observations (the brightest, from the segmentation) are
  /// considered.
  int max_candidates = 10;

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;
};

struct Identification {
  enum class Status {
    kIdentified,  ///< one assignment fits clearly best
    kAmbiguous,   ///< two or more assignments fit about equally; see `reason`
    kNotFound,    ///< too few observations, or none fits within the tolerance
  };
  Status status = Status::kNotFound;
  std::string reason;  ///< why not identified (empty when identified)
  /// Per name (arm::Target order, target_count() entries): the observation's index, or -1.
  std::vector<int> observation_of_name;
  /// Per observation: its name, or nullopt when unnamed (an extra blob, or not identified).
  std::vector<std::optional<Target>> name_of_observation;
  double rms_separation_error = 0;   ///< of the chosen assignment, m
  /// Of the best alternative assignment (infinity when there is none), m.
  double runner_up_rms_separation_error = 0;
  /// RMS distance to the predictions of the chosen assignment (NaN without predictions), m.
  double rms_prediction_error = 0;

  bool identified() const { return status == Status::kIdentified; }
};

/// Names `positions` (observations in one frame). `predicted`, when given, holds the
/// predicted position of each name in arm::Target order (target_count() entries) in the same
/// frame; it decides between assignments that fit the separations about equally. Throws
/// std::invalid_argument for a bad config or a wrong number of predictions.
Identification IdentifyTargets(const std::vector<common::Vector3>& positions,
                               const IdentificationConfig& config,
                               const std::optional<std::vector<common::Vector3>>& predicted =
                                   std::nullopt);

}  // namespace tofarm::targets
