#include "render/motion_blur.h"

#include <algorithm>
#include <cmath>

#include "dq/exp_log.h"

namespace dqpose::render {
namespace {

Pose blend(const Pose& a, const Pose& b, double w) {
  Pose out;
  // a * (a^-1 b)^w: SLERP along the shortest way (quatLog treats q and -q alike).
  out.rotation =
      (a.rotation * dq::quatPow(Eigen::Quaterniond(a.rotation.conjugate() * b.rotation), w))
          .normalized();
  out.position = (1.0 - w) * a.position + w * b.position;
  return out;
}

double poseError(const Pose& a, const Pose& b, double body_radius) {
  const double angle = dq::rotationAngle(Eigen::Quaterniond(a.rotation.conjugate() * b.rotation));
  return (a.position - b.position).norm() + body_radius * angle;
}

std::vector<Pose> sampleKeys(const PoseSampler& sampler, double t0_s, double t1_s, int count) {
  std::vector<Pose> keys;
  keys.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double t = i + 1 == count ? t1_s : t0_s + (t1_s - t0_s) * i / (count - 1);
    Pose p = sampler(t);
    p.rotation.normalize();
    if (!keys.empty() && keys.back().rotation.coeffs().dot(p.rotation.coeffs()) < 0) {
      p.rotation.coeffs() = -p.rotation.coeffs();
    }
    keys.push_back(p);
  }
  return keys;
}

}  // namespace

Pose interpolateKeys(const std::vector<Pose>& keys, double u) {
  if (keys.size() == 1) return keys.front();
  const double x = std::clamp(u, 0.0, 1.0) * static_cast<double>(keys.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(x), keys.size() - 2);
  return blend(keys[i], keys[i + 1], x - static_cast<double>(i));
}

std::vector<Pose> motionKeys(const PoseSampler& sampler, double t0_s, double t1_s,
                             double body_radius, double tolerance, int fixed_count) {
  if (fixed_count >= 2) return sampleKeys(sampler, t0_s, t1_s, fixed_count);
  std::vector<Pose> keys;
  for (int count = kMinMotionKeys;; count = 2 * count - 1) {
    keys = sampleKeys(sampler, t0_s, t1_s, count);
    if (count >= kMaxMotionKeys) break;
    double worst = 0;
    const double dt = (t1_s - t0_s) / (count - 1);
    for (int i = 0; i + 1 < count && worst <= tolerance; ++i) {
      for (double f : {0.25, 0.5, 0.75}) {
        Pose truth = sampler(t0_s + (i + f) * dt);
        truth.rotation.normalize();
        worst = std::max(worst, poseError(truth,
                                          blend(keys[static_cast<std::size_t>(i)],
                                                keys[static_cast<std::size_t>(i) + 1], f),
                                          body_radius));
      }
    }
    if (!(worst > tolerance)) break;  // NaN poses are caught by the caller's validation
  }
  return keys;
}

}  // namespace dqpose::render
