#include "render/ground_plane.h"

#include <array>
#include <cmath>

#include "render/errors.h"

namespace dqpose::render {

double GroundScene::gridStep(double extent) {
  if (!(extent > 0) || !std::isfinite(extent)) return 1.0;
  const double raw = extent / 12.0;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * decade >= raw) return m * decade;
  }
  return 10.0 * decade;
}

GroundScene::GroundScene(EmbreeDevice& device, const Eigen::AlignedBox2d& xy, double z)
    : scene_(newScene(device)), z_(z), step_(gridStep(xy.sizes().maxCoeff())) {
  EmbreeGeometry geometry = newGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
  if (!v || !idx) throw RenderError("embree: cannot allocate the ground buffers");
  const std::array<Eigen::Vector2d, 4> corners = {
      xy.corner(Eigen::AlignedBox2d::BottomLeft), xy.corner(Eigen::AlignedBox2d::BottomRight),
      xy.corner(Eigen::AlignedBox2d::TopRight), xy.corner(Eigen::AlignedBox2d::TopLeft)};
  for (std::size_t i = 0; i < 4; ++i) {
    v[3 * i] = static_cast<float>(corners[i].x());
    v[3 * i + 1] = static_cast<float>(corners[i].y());
    v[3 * i + 2] = static_cast<float>(z);
  }
  const unsigned tri[6] = {0, 1, 2, 0, 2, 3};
  for (int i = 0; i < 6; ++i) idx[i] = tri[i];
  rtcCommitGeometry(geometry.get());
  rtcAttachGeometry(scene_.get(), geometry.get());
  rtcCommitScene(scene_.get());
  device.check("building the ground");
}

Eigen::Vector3f GroundScene::albedo(const Eigen::Vector3f& world_p) const {
  auto onLine = [this](double c) {
    const double f = c / step_ - std::floor(c / step_);  // 0..1 inside a cell
    return f < 0.0125 || f > 0.9875;
  };
  const bool line = onLine(world_p.x()) || onLine(world_p.y());
  return line ? Eigen::Vector3f(0.22f, 0.23f, 0.25f) : Eigen::Vector3f(0.55f, 0.56f, 0.57f);
}

}  // namespace dqpose::render
