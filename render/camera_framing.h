// Frame set-up of a camera that follows from the trajectory instead of being given: a view of
// the whole trajectory and body (`--camera auto`) and a chase camera (`--follow DIST`). The
// world's z axis is up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "render/camera.h"

namespace dqpose::render {

/// world_R_camera of the automatic view of `points`: looking 30 deg down (world z up), from the
/// side of their widest horizontal spread (the horizontal viewing direction is perpendicular to
/// the principal axis of the points' x-y spread, the one with y >= 0), image up = world up.
Eigen::Quaterniond autoViewRotation(const std::vector<Eigen::Vector3d>& points);

/// Moves the camera (keeping its orientation and intrinsics) along its viewing axis, aimed at the
/// centre of the points' bounding box, until every point grown by `margin` (a sphere of that
/// radius) is inside the image with 8 % of the half-size to spare.
void placeToSeeAll(PinholeCamera& camera, const std::vector<Eigen::Vector3d>& points,
                   double margin);

/// The chase camera: `camera`'s orientation, at `distance` behind `target` along its viewing axis.
Eigen::Vector3d followPosition(const PinholeCamera& camera, const Eigen::Vector3d& target,
                               double distance);

}  // namespace dqpose::render
