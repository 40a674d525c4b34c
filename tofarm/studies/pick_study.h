#pragma once
/// Picks on the simulator against its truth, for bench/pick_bench and the tests: random
/// placements of an object within reach, one trial per placement (background of the scene
/// without the object, find it, pick it up), and the outcome the simulator's truth gives.

#include <cstdint>
#include <string>
#include <vector>

#include "tofarm/motion/pick.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/sim/scene.h"

namespace tofarm::studies {

/// The paper's object: a wooden cylinder 20 mm across, 40 mm tall, 9 g, standing at (x, y) in
/// W on the table.
sim::SceneObject PaperCylinder(double x, double y);

/// `n` seeded placements (x, y in W, m) on the table on the camera's side of the arm:
/// 150–270 mm from the base axis, within 50° of the camera's azimuth about it and within the
/// base's ±80° (the default scene: 33.5°–80° from B's x axis towards +y).
std::vector<common::Vector2> RandomPlacements(const sim::Scene& scene, int n, std::uint32_t seed);

/// The seed of a scene's background captures: another than the scene's own, so that the
/// background's noise is independent of the frames it is compared with, as on a real camera.
std::uint64_t BackgroundSeed(std::uint64_t scene_seed);

/// The background of `scene` without its dynamic objects, with the arm at the scene's initial
/// pulse widths (what `tofarm background` takes), its noise from BackgroundSeed.
objects::BackgroundModel SceneBackground(const sim::Scene& scene, int frames = 50);

struct PickTrial {
  bool found = false;      ///< an object was found
  bool attempted = false;  ///< the pick moved (not refused)
  bool grasped = false;    ///< ≥ 40 mm above where it stood and touching both fingers after the hold
  double lifted = 0;       ///< m
  double pushed = 0;       ///< m, on the table before the gripper closed
  /// m, horizontal distance of the true tool centre point from the object's true axis once
  /// the gripper is down (grasp: end of the descent; naive: end of the approach)
  double tcp_offset = 0;
  /// m, the axis point (corrected by the calibration's range-error model, as the pick uses it)
  /// against the object's true centre
  double axis_error = 0;
  /// m, the axis point's error along the camera's line of sight to the object (+: too far),
  /// the part a range error makes
  double axis_error_along_ray = 0;
  double surface_error = 0;
  std::string approach, reason;
  double wall_s = 0;
  double real_hardware_s = 0;
};

/// One trial: the largest object found is picked and judged against the scene object nearest
/// to its estimate (dynamic). `background` from SceneBackground(scene).
PickTrial RunPickTrial(const sim::Scene& scene, const objects::BackgroundModel& background,
                       const motion::CalibratedArm& cal, motion::PickMode mode);

}  // namespace tofarm::studies
