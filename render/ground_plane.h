// The ground (`--ground`): a horizontal grid plane (world z up) under the trajectory, as a
// committed Embree scene of two triangles, and its albedo: light grey with darker lines at
// round-numbered spacing. It receives the key light's shadows; it casts none.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "render/embree_device.h"

namespace dqpose::render {

class GroundScene {
 public:
  /// The rectangle `xy` (its x-y extent) at height z; Throws RenderError on Embree failures.
  GroundScene(EmbreeDevice& device, const Eigen::AlignedBox2d& xy, double z);

  RTCScene scene() const { return scene_.get(); }
  double height() const { return z_; }
  double step() const { return step_; }

  /// Linear albedo at a world point on the plane: grid lines every step(), 2.5 % of it wide.
  Eigen::Vector3f albedo(const Eigen::Vector3f& world_p) const;

  /// A round grid step (1, 2 or 5 times a power of ten) giving about 12 cells across `extent`.
  static double gridStep(double extent);

 private:
  EmbreeScene scene_;
  double z_ = 0.0;
  double step_ = 1.0;
};

}  // namespace dqpose::render
