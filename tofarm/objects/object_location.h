#pragma once
/// Where a new object is. The paper located it "by applying the centroiding algorithm to the
/// x,y,z data in the segmented section" (Eq. 6: Σ p·A / Σ A): that is the centre of the
/// surface the camera sees, not the object's. A grasp needs the axis, so this also estimates
///
/// - the table plane under the object, fitted to the background's x, y, z in a band of pixels
///   just below the segment in the image (the table in front of the object: the camera looks
///   down on it), least squares with one robust refit;
/// - the object's height above that plane (its highest segment point) and its width across
///   the line of sight: one pixel's footprint across (the median spacing of neighbouring
///   segment pixels) times the mean, over the side's image rows, of the row's segment pixels
///   with its partly covered edge pixels counted as half (the row grown into neighbours
///   nearer than the background by more than 4 mm counts them whole; the mean of the two
///   counts). A 20 mm cylinder 700–900 mm away is only 5–7 pixels across;
/// - for an upright cylinder, the axis: the visible side is an arc of radius r = width/2
///   whose centre lies behind the side points' centroid along the horizontal line of sight.
///   Its distance t behind is fitted (the points' horizontal distances from the axis equal r,
///   least squares over t) and weighted by its variance against a prior t = 0.849 r ± 0.15 r
///   (the amplitude-weighted centroid of a diffuse cylinder's side seen square on); with fewer
///   than 5 side points, the prior alone. The axis point is reported at mid-height.
///
/// Boxes and spheres get the same estimate (a cylinder of the same width): reported, not
/// gated (docs/objects.md). Frame C. Lengths in metres.

#include <optional>
#include <string>

#include "tofarm/common/geometry.h"
#include "tofarm/objects/background_model.h"
#include "tofarm/objects/change_detection.h"
#include "tofarm/tof/frame.h"

namespace tofarm::objects {

/// A plane n·p = n·point, n a unit normal facing the camera (above the table).
struct TablePlane {
  common::Vector3 point_C = common::Vector3::Zero();
  common::Vector3 normal_C = common::Vector3::UnitY();
  double rms = 0;  ///< RMS distance of the points used, m
  int points = 0;
};

struct ObjectEstimate {
  int pixels = 0;                                      ///< segment pixels with a valid x, y, z
  common::Vector3 surface_C = common::Vector3::Zero();  ///< Eq. 6 centroid of the visible surface
  common::Vector3 axis_C = common::Vector3::Zero();     ///< the axis at mid-height
  common::Vector3 axis_foot_C = common::Vector3::Zero();  ///< the axis on the table plane
  double width = 0;   ///< m
  double height = 0;  ///< above the table plane, m
  TablePlane table;
};

/// Locates one segment. nullopt, with `reason`, when the segment has too few valid pixels or
/// no table is seen below it.
std::optional<ObjectEstimate> LocateObject(const BackgroundModel& background, const tof::Frame& scene,
                                           const ChangeSegment& segment, std::string* reason);

}  // namespace tofarm::objects
