#pragma once
/// The paper's Table 1 experiment in the simulator, shared by `tofarm precision` and
/// bench/precision_study: static retro-reflective discs, many captures (each an average of
/// frames), the scatter of each disc's estimated centre beside the Cramér–Rao bound of the
/// simulated noise and the estimator's own 1σ (docs/targets.md, "Figures").

#include <functional>
#include <optional>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/targets/centroid.h"
#include "tofarm/targets/precision_bound.h"

namespace tofarm::studies {

/// The paper's Table 1: standard deviations (mm) of x, y and z of points 1–4.
inline constexpr double kPaperStdMm[3][4] = {{0.134, 0.073, 0.165, 0.054},
                                             {0.121, 0.074, 0.153, 0.040},
                                             {0.237, 0.241, 0.226, 0.251}};
inline constexpr double kPaperDiameterMm[4] = {28, 14, 28, 20};

/// One static disc of the experiment, in C.
struct PrecisionDisc {
  targets::DiscModel model;
  double diameter = 0;  ///< m
};

/// The default Table 1 scene: the default scene's camera, table and wall, no arm, and four
/// discs (28, 14, 28, 20 mm) 1 mm thick facing the camera, 900 mm along its view and 70 mm
/// apart across it.
sim::Scene TableOneScene();

/// The mount vibration of each Table 1 target (SceneObject::vibration_um, µm, 1σ per axis;
/// correlation time kTableOneVibrationCorrelationTimeS), fitted to the paper's Table 1 with
/// the `realism: sr4000` sensor (docs/tof_model.md, "Realism"): effective values, not
/// measured properties of the paper's mounts.
inline constexpr double kTableOneVibrationUm[4] = {140, 100, 178, 50};
inline constexpr double kTableOneVibrationCorrelationTimeS = 2;

/// Gives the Table 1 scene's four targets their mount vibration (kTableOneVibrationUm), in
/// the order of TableOneScene. Throws std::invalid_argument when the scene has not four
/// objects.
void ApplyTableOneTargetVibration(sim::Scene& scene);

/// The scene's retro-reflective cylinders as discs in C (face towards the camera).
std::vector<PrecisionDisc> RetroDiscsOf(const sim::Scene& scene);

/// The estimator's settings for the scene's sensor: its modulation frequency and its
/// common-mode range jitter (for the 1σ).
targets::CentroidConfig CentroidConfigFor(const sim::Scene& scene, targets::CentroidMethod method);

struct PrecisionConfig {
  int captures = 100;
  int average = 50;  ///< frames per capture
  targets::CentroidConfig centroid;  ///< normally CentroidConfigFor(the scene, a method)
  /// Called after each capture with the captures done so far (for progress); may be empty.
  std::function<void(int done)> progress;
};

/// One disc's figures, m.
struct PrecisionRow {
  int captures_found = 0;
  common::Vector3 std_C = common::Vector3::Constant(NAN);       ///< sample std over captures
  common::Vector3 bound_C = common::Vector3::Constant(NAN);     ///< Cramér–Rao bound, one capture
  common::Vector3 reported_C = common::Vector3::Constant(NAN);  ///< mean reported 1σ
  common::Vector3 bias_C = common::Vector3::Constant(NAN);      ///< mean estimate − truth
  std::vector<targets::TargetObservation> observations;         ///< one per capture found
  /// The bound and its inputs (from the first capture); bound_C is its sigma_C.
  std::optional<targets::DiscBoundInputs> bound_inputs;
  targets::DiscBound bound;
};

/// The bound's inputs for `disc` from one capture (an average of `frames` frames): per-pixel
/// σ_d and σ_A from its averaging statistics (the per-frame common-mode jitter
/// `jitter_per_frame` m removed in quadrature from σ_d and given separately), the background
/// as the median amplitude of the uncovered pixels near the disc and the full level as the
/// coverage-weighted least-squares fit. nullopt when the capture has no statistics or the
/// fit gives no positive level.
std::optional<targets::DiscBoundInputs> BoundInputsFromCapture(const tof::Frame& capture,
                                                               const tof::CameraModel& camera,
                                                               const targets::DiscModel& disc,
                                                               int frames, double jitter_per_frame);

/// Runs the experiment on `simulation` (its camera's next frames): each disc takes, per
/// capture, the observation nearest to its true centre within its radius. The bound is
/// computed from the first capture.
std::vector<PrecisionRow> RunPrecision(sim::Simulation& simulation,
                                       const std::vector<PrecisionDisc>& discs,
                                       const PrecisionConfig& config);

}  // namespace tofarm::studies
