// Shading model: Lambert with a headlight (light at the eye) and one directional key light,
// optional hard shadows for the key light and ambient occlusion on the ambient term:
//   rgb = albedo * (headlight * max(0, n.v) + key * max(0, n.l) * visible + ambient * (1 -
//   occlusion))
// with v the direction to the eye and l the direction to the key light. Colours are linear.
#pragma once

#include <Eigen/Core>

namespace dqpose::render {

struct ShadingOptions {
  Eigen::Vector3f body_color{0.69f, 0.60f, 0.45f};  ///< linear albedo when the model has no colours
  Eigen::Vector3f path_color{0.95f, 0.33f, 0.05f};  ///< travelled part of the trajectory (linear)
  Eigen::Vector3f path_future_color{0.18f, 0.24f, 0.35f};  ///< part still ahead (linear)
  Eigen::Vector3f path_knot_color{0.03f, 0.03f, 0.03f};    ///< keyframe dots on the path (linear)
  Eigen::Vector3f strobe_first_color{0.10f, 0.25f,
                                     0.55f};  ///< strobe copies: the earliest (linear) ...
  Eigen::Vector3f strobe_last_color{0.85f, 0.45f, 0.08f};  ///< ... to the latest, blended linearly
  /// Direction towards the key light, in the CAMERA frame (x right, y down, z forward):
  /// from above, to the left and behind the viewer.
  Eigen::Vector3f key_direction_camera{-0.45f, -0.8f, -0.4f};
  float headlight = 0.45f;
  float key = 0.55f;
  float ambient = 0.12f;
  bool shadows = false;        ///< hard shadows of the key light
  int ao_samples = 0;          ///< ambient-occlusion rays per camera sample (0: off)
  float ao_radius = 0.0f;      ///< AO ray length; 0: half the body's bounding radius
  float ghost_opacity = 0.5f;  ///< opacity of the most recent ghost; older ones fade linearly
};

}  // namespace dqpose::render
