#include "fusion/fit/model/imu_gate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion::detail {
namespace {

constexpr double kMedianGaussianNorm3 =
    1.5382;  // median of the chi distribution with 3 degrees of freedom

void count(SensorGates* g) {
  g->out = static_cast<std::size_t>(std::count(g->gate.begin(), g->gate.end(), 0.0));
}

}  // namespace

double sensorResolution(const std::vector<Eigen::Vector3d>& v) {
  double step = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j + 1 < v.size(); ++j)
    for (int a = 0; a < 3; ++a) {
      const double d = std::fabs(v[j + 1][a] - v[j][a]);
      if (d > 0.0 && d < step) step = d;
    }
  return std::isfinite(step) ? step : 0.0;
}

SensorGates firstRoundImuGates(const std::vector<Eigen::Vector3d>& v, double white_sigma) {
  const std::size_t n = v.size(), h = static_cast<std::size_t>(kImuFirstHalfWindow);
  const double floor = std::max(white_sigma, sensorResolution(v));
  SensorGates g;
  g.gate.assign(n, 1.0);
  g.limit = kImuFirstGate;
  std::vector<double> w, spread;
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t a = j >= h ? j - h : 0, b = std::min(n, j + h + 1);
    Eigen::Vector3d median;
    for (int axis = 0; axis < 3; ++axis) {
      w.clear();
      for (std::size_t k = a; k < b; ++k) w.push_back(v[k][axis]);
      auto mid = w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2);
      std::nth_element(w.begin(), mid, w.end());
      median[axis] = *mid;
    }
    const double deviation = (v[j] - median).norm();
    if (deviation <= kImuFirstGate * floor) continue;  // the common case: no spread needed
    spread.clear();
    for (std::size_t k = a; k < b; ++k)
      for (int axis = 0; axis < 3; ++axis) spread.push_back(v[k][axis] - median[axis]);
    const double scale = std::max(floor, robustScale(spread));
    if (!(deviation <= kImuFirstGate * scale)) g.gate[j] = 0.0;
    if (std::isfinite(deviation)) g.largest = std::max(g.largest, deviation / scale);
  }
  count(&g);
  return g;
}

SensorGates residualImuGates(const std::vector<double>& whitened_norms) {
  std::vector<double> finite;
  finite.reserve(whitened_norms.size());
  for (double x : whitened_norms)
    if (std::isfinite(x)) finite.push_back(x);
  double median = 0.0;
  if (!finite.empty()) {
    auto mid = finite.begin() + static_cast<std::ptrdiff_t>(finite.size() / 2);
    std::nth_element(finite.begin(), mid, finite.end());
    median = *mid;
  }
  SensorGates g;
  g.limit = kImuGateNorm * std::max(1.0, median / kMedianGaussianNorm3);
  g.gate.assign(whitened_norms.size(), 1.0);
  for (std::size_t j = 0; j < whitened_norms.size(); ++j) {
    if (!(whitened_norms[j] <= g.limit)) g.gate[j] = 0.0;
    if (std::isfinite(whitened_norms[j])) g.largest = std::max(g.largest, whitened_norms[j]);
  }
  count(&g);
  return g;
}

}  // namespace dqpose::fusion::detail
