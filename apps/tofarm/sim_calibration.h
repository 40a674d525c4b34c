#pragma once
/// Calibrating and evaluating on the simulator, shared by `tofarm calibrate`, `tofarm
/// evaluate` and bench/calibration_bench: the simulator is one implementation of the
/// controller and camera interfaces, and its truth is what evaluation compares with.

#include <cstdint>

#include "tofarm/calib/evaluation.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/sim/simulation.h"

namespace tofarm::apps {

/// The nominal arm a user would start from for the scene's arm: the AL5D preset's maps
/// with the scene's geometry, channels and limits (the true maps stay hidden).
arm::ArmModel NominalArmFor(const sim::Scene& scene);

/// Runs the calibration procedure and estimator on `simulation`.
calib::CalibrationRun CalibrateInSimulation(sim::Simulation& simulation,
                                            const calib::ProcedureConfig& procedure = {},
                                            const calib::EstimatorConfig& estimator = {},
                                            const calib::ProgressFn& progress = {});

/// Moves the simulated arm to `poses` random reachable pulse vectors (tool centre point and
/// wrist at least 20 mm above the table by the true model), waits, settles 0.5 s and reads
/// the true tool centre point; compares with the calibration (calib::CompareWithTruth).
calib::CalibrationErrors EvaluateInSimulation(sim::Simulation& simulation,
                                              const calib::Calibration& calibration, int poses,
                                              std::uint32_t seed);

}  // namespace tofarm::apps
