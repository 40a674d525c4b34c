#pragma once
/// Calibrating and evaluating on the simulator, shared by `tofarm calibrate`, `tofarm
/// evaluate`, bench/calibration_bench and the examples: the simulator is one implementation
/// of the controller and camera interfaces, and its truth is what evaluation compares with.
///
/// The calibration starts from a nominal arm that a user would have (the AL5D preset, or the
/// arm file they pass), never from the simulator's true geometry or maps: a scene whose links
/// differ from the nominal is calibrated as a real arm would be, and the refinement estimates
/// the links it can see (docs/calibration.md).

#include <cstdint>

#include "tofarm/calib/evaluation.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/calib/session_calibration.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::studies {

/// calib::MakeTargetFinder for the simulated camera, knowing the scene's common-mode range
/// jitter (the sensor's `range_jitter_mm`), so that the targets' covariances and their
/// correlation within a capture hold it (calib::PoseObservation::common_mode_range_variance);
/// the rest of the finder is `config`. `simulation` must outlive the function.
calib::FindTargetsFn SimulatedTargetFinder(sim::Simulation& simulation, const arm::ArmModel& nominal,
                                           targets::TargetFinderConfig config = {});

/// Runs the calibration procedure and estimator on `simulation`, starting from `nominal`,
/// with SimulatedTargetFinder.
/// Throws std::invalid_argument when the scene has no arm or the plan would leave one of
/// `nominal`'s limits.
calib::CalibrationRun CalibrateInSimulation(sim::Simulation& simulation, const arm::ArmModel& nominal,
                                            const calib::ProcedureConfig& procedure = {},
                                            const calib::EstimatorConfig& estimator = {},
                                            const calib::ProgressFn& progress = {});

/// Seeds `simulation`'s sensor before each capture of a session from `seed` and the capture's
/// number, so that capture k draws the same noise whether the session ran straight through or
/// was resumed in a new simulator (whose sensor would otherwise start its sequence again).
calib::BeforeCaptureFn SeedByCaptureNumber(sim::Simulation& simulation, std::uint64_t seed);

/// Moves the simulated arm, through a control::JointCommander with the calibration's arm
/// (its limits and workspace, as a user's moves would), to `poses` random pulse vectors that
/// the commander accepts and that keep the tool centre point, the wrist and the elbow at
/// least 20 mm above the table by the true model; waits, settles 0.5 s and reads the true
/// tool centre point; compares with the calibration (calib::CompareWithTruth). With
/// `calibrated_side` (the default) every move keeps each joint on the side the calibration
/// measured from (control::CommanderConfig::calibrated_side: an overshoot 40 µs below and
/// back for the joints that would arrive from above), so the figure is what a move through
/// the commander sees; false: straight to each pose, the backlash included. The poses are the
/// same either way (their approach from below must be accepted too).
calib::CalibrationErrors EvaluateInSimulation(sim::Simulation& simulation,
                                              const calib::Calibration& calibration, int poses,
                                              std::uint64_t seed, bool calibrated_side = true);

}  // namespace tofarm::studies
