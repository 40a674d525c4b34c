#pragma once
/// Designed calibration poses (issue #16, `--plan designed`): instead of the paper's fixed
/// sweeps, the fit poses are chosen from candidates for what they tell the joint refinement
/// (refinement.h) about its parameters: greedy D-optimal selection on the refinement's
/// information JᵀJ (InformationOf) at the nominal model.
///
/// Candidates keep the shape the step-by-step estimator needs: base rotation poses (the base
/// alone turned, every other joint at the plan's centre, for the base axis circles) and, per
/// swept joint, poses labelled as its sweep with that joint on a grid over the paper's span
/// and the other positioning joints (not the base) at the centre or ± designed_others_fraction
/// of their spans, so that the sweep's line sees its joint from several configurations of
/// the others. A candidate is kept only when its approach passes the joint commander's checks
/// (CheckApproach: limits, table, behind the base) and its targets stay apart (every pair at
/// least two disc diameters apart, a pair that is not neighbours on the arm not within a disc
/// diameter of a neighbours' separation, so identification stays unambiguous). The discs'
/// facing depends on the base yaw alone, which the plan's centre sets from the probe.
///
/// Selection: first every phase gets designed_min_poses poses (the estimator's minimum for a
/// sweep's line), each step adding the candidate of a phase still short that increases
/// log det(JᵀJ) most; then any candidate, until every parameter's variance is at most what
/// the paper plan of the same config gives (the same frames a pose), or designed_max_fit_poses.
/// Ties go to the earlier candidate: the result is a function of the nominal model and the
/// config alone (no randomness), so a session replays and resumes under its PlanId.

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tofarm/calib/procedure.h"
#include "tofarm/calib/refinement.h"

namespace tofarm::calib {

/// The designed fit poses (roles kBase and kSweep), centred on `base_centre_us`, ordered by
/// phase (base rotation, shoulder, elbow, wrist) and within a phase by pulses (small moves).
/// Throws std::invalid_argument when a phase has fewer admissible candidates than
/// designed_min_poses.
/// With a finite `facing_us` (the probe's, PlanCalibration), a base rotation candidate that turns
/// the discs more than designed_max_facing_deg from it (by the nominal base gain) is left out.
std::vector<PlannedPose> DesignFitPoses(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                        double base_centre_us = arm::kNeutralPulseUs,
                                        double facing_us = std::numeric_limits<double>::quiet_NaN());

/// The refinement's information about its parameters from the fit poses (kBase and kSweep)
/// of `plan`, at the nominal model, for every target of `nominal` measured with unit variance
/// per axis (mm²). Its inverse is the parameters' covariance in units of the noise variance.
RefinementInformation PlanInformation(const arm::ArmModel& nominal, const std::vector<PlannedPose>& plan);

/// Whether the candidate pose keeps its targets apart and unambiguous for `nominal` (see the
/// file comment).
bool TargetsDistinct(const arm::ArmModel& nominal, const arm::PulseWidths& pulses);

}  // namespace tofarm::calib
