// Point clouds: loading (XYZ text, or the vertices of any model assimp reads, e.g. a PLY with
// vertices only) and the default sphere radius from the cloud's spacing.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace dqpose::render {

/// A point cloud in the body frame. `colors` is empty (use the body colour) or one linear RGB
/// per point (a negative red channel means "no colour for this point").
struct PointCloud {
  std::string source;  ///< file it was read from (for messages)
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> colors;

  std::size_t size() const { return positions.size(); }
};

/// Reads a point cloud. `.xyz .txt .pts .asc .csv`: text, one point per line, the first three
/// numbers (separated by spaces, tabs, commas or semicolons) are x y z and the rest is ignored;
/// `#` and `//` start comments; a leading lone integer (the .pts point count) is skipped.
/// Any other extension: every vertex of the model as assimp reads it (PLY with vertices only,
/// OBJ with `v` lines only, or the vertices of a mesh), node transforms applied.
/// Throws InputError ("FILE:LINE: ..." / "FILE: ...") on a missing or unreadable file,
/// non-numeric or non-finite coordinates, coordinates beyond 1e12, or no points at all.
PointCloud loadPointCloud(const std::string& path);

/// Median distance from a point to its nearest other point, over a deterministic sample of at
/// most `max_samples` points (uniform grid search). 0 when fewer than two distinct points.
double estimatePointSpacing(const PointCloud& cloud, int max_samples = 1024);

/// Default sphere radius: half the estimated spacing (neighbouring spheres touch); without a
/// spacing (one point, or all coincident) 1 % of the bounding-box diagonal, else 0.01.
float defaultPointRadius(const PointCloud& cloud);

}  // namespace dqpose::render
