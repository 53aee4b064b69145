// Input validation, time conversion, the default knot spacing and the initial trajectory of
// the fitter (fit.h, fit_internal.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <string>

#include "dq/average.h"
#include "dq/exp_log.h"
#include "dq/hemisphere.h"
#include "dq/slerp.h"
#include "fusion/fit/fit.h"
#include "fusion/fit/fit_internal.h"
#include "fusion/fit/solver/noise_estimation.h"

namespace dqpose::fusion {

namespace {

constexpr std::size_t kMinPoses = 4;

std::string seconds(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", s);
  return buf;
}

double medianPeriod(const std::vector<std::int64_t>& t_ns) {
  if (t_ns.size() < 2) return 0.0;
  std::vector<std::int64_t> d(t_ns.size() - 1);
  for (std::size_t i = 1; i < t_ns.size(); ++i) d[i - 1] = t_ns[i] - t_ns[i - 1];
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return static_cast<double>(d[d.size() / 2]) * 1e-9;
}

/// The densest full-pose stream's median period (the first stream's if none is denser).
double posePeriod(const FitInputs& inputs) {
  double best = 0.0;
  for (const PoseStream& s : inputs.streams) {
    if (s.rotation_only) continue;
    const double p = medianPeriod(s.log.t_ns);
    if (p > 0.0 && (best == 0.0 || p < best)) best = p;
  }
  return best;
}

}  // namespace

// Default knot spacing (documented in fit.h and the CLI help):
//  - without IMU: one knot per sample of the densest pose stream (median period), clamped
//    to [2.5 ms, 50 ms]: the spline can follow everything the poses resolve and the
//    smoothness prior decides between samples;
//  - with IMU: 10 ms (100 knots/s, MoCap2GT's and Kalibr's choice), but never finer than 4 IMU
//    periods (a knot needs a few samples of its own), never coarser than the pose period.
double defaultKnotSpacing(const FitInputs& inputs, const FitOptions& options) {
  (void)options;
  const double pose_dt = posePeriod(inputs);
  if (!inputs.imu || inputs.imu->size() < 2)
    return std::clamp(pose_dt > 0 ? pose_dt : 0.01, 0.0025, 0.05);
  const double imu_dt = medianPeriod(inputs.imu->t_ns);
  double dt = std::max(0.01, 4.0 * imu_dt);
  if (pose_dt > 0.0) dt = std::min(dt, std::max(pose_dt, 4.0 * imu_dt));
  return std::clamp(dt, 0.0025, 0.05);
}

namespace detail {

namespace {
/// The earlier stream s repeats (same times, rotations and, unless s is rotation-only, positions),
/// or null.
const PreparedStream* repeatedStream(const std::vector<PreparedStream>& earlier,
                                     const PreparedStream& s) {
  for (const PreparedStream& e : earlier) {
    if (e.t != s.t || (!s.rotation_only && e.p != s.p)) continue;
    bool same = true;
    for (std::size_t k = 0; k < s.q.size() && same; ++k) same = e.q[k].coeffs() == s.q[k].coeffs();
    if (same) return &e;
  }
  return nullptr;
}
}  // namespace

FitSetup prepareFit(const FitInputs& inputs, const FitOptions& options) {
  if (options.order < 3 || options.order > 6)
    throw InputError("spline order must be 3 .. 6, got " + std::to_string(options.order));
  if (inputs.streams.empty()) throw InputError("fuse needs at least one pose stream (--poses)");
  if (inputs.streams[0].rotation_only)
    throw InputError("the first stream must be a full pose stream (--poses), not --orientations");
  if (!(options.gravity_magnitude > 0.0) || !std::isfinite(options.gravity_magnitude))
    throw InputError("gravity magnitude must be a positive number");
  FitSetup setup;
  setup.order = options.order;
  const PoseLog& first = inputs.streams[0].log;
  for (const PoseStream& s : inputs.streams) {
    if (s.log.size() < kMinPoses)
      throw InputError(s.log.path + ": too few poses (" + std::to_string(s.log.size()) +
                       "); the fit needs at least " + std::to_string(kMinPoses));
    for (const auto& noise : {s.rotation_noise_rad, s.translation_noise_m})
      if (noise && !(*noise > 0.0 && std::isfinite(*noise)))
        throw InputError(s.log.path + ": pose noise must be positive");
  }
  setup.origin_ns = first.t_ns.front();
  // The poses' own span (the IMU must overlap it), then the fitted span: its union with the
  // IMU's coverage (fit_span.h).
  std::int64_t pose_begin = first.t_ns.front(), pose_end = first.t_ns.back();
  for (const PoseStream& s : inputs.streams) {
    pose_begin = std::min(pose_begin, s.log.t_ns.front());
    pose_end = std::max(pose_end, s.log.t_ns.back());
  }
  const TimeSpan fitted = fitSpan(inputs, options);
  setup.span_begin_ns = fitted.begin_ns;
  setup.span_end_ns = fitted.end_ns;
  setup.t_begin = secondsSince(setup.span_begin_ns, setup.origin_ns);
  setup.t_end = secondsSince(setup.span_end_ns, setup.origin_ns);

  for (const PoseStream& s : inputs.streams) {
    PreparedStream p;
    p.path = s.log.path;
    p.rotation_only = s.rotation_only;
    p.rotation_noise = s.rotation_noise_rad;
    p.translation_noise = s.translation_noise_m;
    p.t.reserve(s.log.size());
    for (std::int64_t t : s.log.t_ns) p.t.push_back(secondsSince(t, setup.origin_ns));
    p.q = s.log.rotation;
    for (auto& q : p.q) q.normalize();
    dq::alignSequence(p.q);
    if (!s.rotation_only) p.p = s.log.position;
    p.median_period = medianPeriod(s.log.t_ns);
    // A stream with estimated noise that repeats an earlier one sample for sample (the same file
    // twice, --orientations of the poses' own file) is left out: it adds no information, and as
    // its residuals are the original's, the leverage-corrected noise estimate of the pair runs
    // away to zero against the smoothness estimate (measured: 1 mm -> 3e-12 m in 11 rounds).
    const PreparedStream* original = repeatedStream(setup.streams, p);
    if (original != nullptr && !p.rotation_noise && (p.rotation_only || !p.translation_noise)) {
      setup.warnings.push_back(
          p.path + ": repeats " + original->path +
          " sample for sample (same times and values): left out, a copy adds no information");
      continue;
    }
    setup.streams.push_back(std::move(p));
  }

  if (inputs.imu) {
    const ImuLog& imu = *inputs.imu;
    if (imu.empty()) throw InputError(imu.path + ": no IMU samples");
    bool any_accel = false;
    for (const auto& a : imu.accel) any_accel = any_accel || a.cwiseAbs().maxCoeff() > 0.0;
    if (!any_accel)
      throw InputError(imu.path +
                       ": the accelerometer reads zero in every sample (no specific force: cannot "
                       "estimate gravity; is this column really the accelerometer?)");
    PreparedImu out;
    out.path = imu.path;
    out.t.reserve(imu.size());
    out.gyro.reserve(imu.size());
    out.accel.reserve(imu.size());
    std::size_t overlap = 0;
    for (std::size_t k = 0; k < imu.size(); ++k) {
      std::int64_t t_pose = imu.t_ns[k] - options.time_offset_ns;
      if (options.time_drift != 0.0)  // t_pose - t0 = (t_imu - offset - t0) / (1 + drift) (fit.h)
        t_pose = setup.origin_ns + std::llround(static_cast<double>(t_pose - setup.origin_ns) /
                                                (1.0 + options.time_drift));
      if (t_pose < setup.span_begin_ns ||
          t_pose > setup.span_end_ns) {  // (never: the span covers the IMU)
        ++out.outside_dropped;
        continue;
      }
      if (t_pose >= pose_begin && t_pose <= pose_end) ++overlap;
      // A row identical in all six values to the previous one is a stale repeat of the
      // sensor's output register (the real log has hundreds while static), not a new sample.
      if (k > 0 && imu.gyro[k] == imu.gyro[k - 1] && imu.accel[k] == imu.accel[k - 1]) {
        ++out.repeats_dropped;
        continue;
      }
      out.t.push_back(secondsSince(t_pose, setup.origin_ns));
      out.gyro.push_back(imu.gyro[k]);
      out.accel.push_back(imu.accel[k]);
    }
    if (overlap < 10) {
      const double imu_begin =
          secondsSince(imu.t_ns.front() - options.time_offset_ns, setup.origin_ns);
      const double imu_end =
          secondsSince(imu.t_ns.back() - options.time_offset_ns, setup.origin_ns);
      throw InputError(
          imu.path + ": no time overlap between the IMU and the poses: the IMU covers [" +
          seconds(imu_begin) + ", " + seconds(imu_end) + "] s and the poses [" +
          seconds(secondsSince(pose_begin, setup.origin_ns)) + ", " +
          seconds(secondsSince(pose_end, setup.origin_ns)) + "] s after the first pose (" +
          first.path + "), with t_pose = t_imu - " +
          seconds(static_cast<double>(options.time_offset_ns) * 1e-9) + " s (--time-offset)");
    }
    std::vector<std::int64_t> kept_ns;
    kept_ns.reserve(out.t.size());
    for (double t : out.t) kept_ns.push_back(static_cast<std::int64_t>(std::llround(t * 1e9)));
    out.median_period = medianPeriod(kept_ns);
    setup.imu = std::move(out);
  }

  const double span = setup.t_end - setup.t_begin;
  if (!(span > 0.0)) throw InputError(first.path + ": the poses span no time");
  if (options.knot_dt_s) {
    if (!(*options.knot_dt_s > 0.0) || !std::isfinite(*options.knot_dt_s))
      throw InputError("knot spacing must be a positive number of seconds");
    setup.knot_dt = *options.knot_dt_s;
    setup.knot_dt_default = false;
  } else {
    setup.knot_dt = defaultKnotSpacing(inputs, options);
  }
  const double segments_real = std::ceil(span / setup.knot_dt - 1e-9);
  if (segments_real > 2e7)
    throw InputError("knot spacing too small for a " + seconds(span) + " s log");
  const int segments = std::max(1, static_cast<int>(segments_real));
  setup.knots = dq::KnotVector::uniform(setup.order, setup.t_begin, span / segments,
                                        segments + setup.order - 1);
  return setup;
}

void initialControlPoints(const FitSetup& setup, std::vector<Eigen::Quaterniond>* rotations,
                          std::vector<Eigen::Vector3d>* positions) {
  const PreparedStream& s = setup.streams[0];
  const dq::KnotVector& kv = setup.knots;
  const int K = kv.order();
  const int n = kv.numControlPoints();
  const double half = 0.5 * kv.uniformSpacing();
  rotations->resize(static_cast<std::size_t>(n));
  positions->resize(static_cast<std::size_t>(n));
  std::vector<Eigen::Quaterniond> window_q;
  for (int i = 0; i < n; ++i) {
    double xi = 0.0;
    for (int m = 1; m < K; ++m) xi += kv.knot(i + m);
    xi /= (K - 1);
    const double tc = std::clamp(xi, s.t.front(), s.t.back());
    const auto lo = std::lower_bound(s.t.begin(), s.t.end(), tc - half);
    const auto hi = std::upper_bound(s.t.begin(), s.t.end(), tc + half);
    const std::size_t a = static_cast<std::size_t>(lo - s.t.begin());
    const std::size_t b = static_cast<std::size_t>(hi - s.t.begin());
    Eigen::Quaterniond q;
    Eigen::Vector3d p;
    if (b >= a + 3) {
      window_q.assign(s.q.begin() + static_cast<std::ptrdiff_t>(a),
                      s.q.begin() + static_cast<std::ptrdiff_t>(b));
      q = dq::markleyMean<double>(std::span<const Eigen::Quaterniond>(window_q)).mean;
      p.setZero();
      for (std::size_t k = a; k < b; ++k) p += s.p[k];
      p /= static_cast<double>(b - a);
    } else {
      const auto it = std::upper_bound(s.t.begin(), s.t.end(), tc);
      std::size_t j = it == s.t.begin() ? 0 : static_cast<std::size_t>(it - s.t.begin()) - 1;
      j = std::min(j, s.t.size() - 2);
      const double u = std::clamp((tc - s.t[j]) / (s.t[j + 1] - s.t[j]), 0.0, 1.0);
      q = dq::slerp<double>(s.q[j], s.q[j + 1], u);
      p = (1.0 - u) * s.p[j] + u * s.p[j + 1];
    }
    (*rotations)[static_cast<std::size_t>(i)] = q.normalized();
    (*positions)[static_cast<std::size_t>(i)] = p;
  }
  dq::alignSequence(*rotations);
}

Eigen::Vector3d initialGravityDirection(const PreparedImu& imu,
                                        const dq::RotationSpline<double>& rotation,
                                        const Eigen::Matrix3d& R_MI) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < imu.t.size(); ++k)
    sum += rotation.rotation(imu.t[k]) * (R_MI * imu.accel[k]);
  if (!(sum.norm() > 1e-9 * static_cast<double>(imu.t.size())))
    throw InputError(imu.path +
                     ": the mean specific force is zero: cannot initialize the gravity direction");
  return -sum.normalized();
}

namespace {
std::vector<double> differenceComponents(const std::vector<Eigen::Vector3d>& v, int order) {
  std::vector<Eigen::Vector3d> d = v;
  for (int o = 0; o < order; ++o) {
    if (d.size() < 2) return {};
    for (std::size_t i = 0; i + 1 < d.size(); ++i) d[i] = d[i + 1] - d[i];
    d.pop_back();
  }
  std::vector<double> c;
  c.reserve(3 * d.size());
  for (const auto& x : d)
    for (int a = 0; a < 3; ++a) c.push_back(x[a]);
  return c;
}

std::vector<Eigen::Vector3d> bodyIncrements(const PreparedStream& s) {
  std::vector<Eigen::Vector3d> d;
  for (std::size_t i = 0; i + 1 < s.q.size(); ++i)
    d.push_back(dq::quatLog(Eigen::Quaterniond(s.q[i].conjugate() * s.q[i + 1])));
  return d;
}

double psdFromSecondDifferences(const std::vector<double>& c, double sigma, double dt) {
  // Robust (MAD) variance: differences across a dropout or an outlier would dominate the mean
  // square and start lambda orders of magnitude too small.
  const double scale = robustScale(c);
  const double var = scale * scale;
  const double signal = std::max(var - 6.0 * sigma * sigma, 0.1 * var);
  return std::max(signal / (2.0 / 3.0 * dt * dt * dt), 1e-12);
}
}  // namespace

std::vector<double> firstRoundGates(const PreparedStream& s, bool rotation, double sigma,
                                    double gate_norm) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(s.t.size());
  std::vector<double> gates(static_cast<std::size_t>(n), 1.0);
  const double reach = 3.0 * std::max(s.median_period, 1e-9);
  const double limit = gate_norm * std::sqrt(1.5) * sigma;
  const std::ptrdiff_t pairs[4][2] = {{-1, 1}, {-2, 2}, {-2, -1}, {1, 2}};
  // The smallest disagreement of sample j with a prediction from kept neighbours (inf: none).
  auto disagreement = [&](std::ptrdiff_t j) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& pr : pairs) {
      const std::ptrdiff_t a = j + pr[0], b = j + pr[1];
      if (a < 0 || b >= n || gates[static_cast<std::size_t>(a)] == 0.0 ||
          gates[static_cast<std::size_t>(b)] == 0.0)
        continue;
      const std::size_t ia = static_cast<std::size_t>(a), ib = static_cast<std::size_t>(b),
                        ij = static_cast<std::size_t>(j);
      if (std::fabs(s.t[ia] - s.t[ij]) > reach || std::fabs(s.t[ib] - s.t[ij]) > reach ||
          !(s.t[ib] > s.t[ia]))
        continue;
      const double u = (s.t[ij] - s.t[ia]) / (s.t[ib] - s.t[ia]);
      double d;
      if (rotation) {
        const Eigen::Quaterniond pred =
            s.q[ia] * dq::quatPow(Eigen::Quaterniond(s.q[ia].conjugate() * s.q[ib]), u);
        d = dq::quatLog(Eigen::Quaterniond(pred.conjugate() * s.q[ij])).norm();
      } else {
        d = (s.p[ij] - ((1.0 - u) * s.p[ia] + u * s.p[ib])).norm();
      }
      best = std::min(best, d);
    }
    return best;
  };
  // Two passes: the second re-judges the kept samples without the gated ones as predictors
  // (an outlier next to another can match a prediction the other one bent). A sample is judged
  // against the noise AND against its neighbours' own disagreements (their median, +-kWindow
  // samples, as a per-axis scale): fast motion at a low rate makes every prediction around it
  // miss by more than the noise, an outlier stands out alone.
  constexpr std::ptrdiff_t kWindow = 5;
  std::vector<double> d(static_cast<std::size_t>(n));
  std::vector<double> local;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::ptrdiff_t j = 0; j < n; ++j) d[static_cast<std::size_t>(j)] = disagreement(j);
    std::vector<double> next = gates;
    for (std::ptrdiff_t j = 0; j < n; ++j) {
      const double dj = d[static_cast<std::size_t>(j)];
      if (gates[static_cast<std::size_t>(j)] == 0.0 || !std::isfinite(dj) || dj <= limit) continue;
      local.clear();
      for (std::ptrdiff_t k = std::max<std::ptrdiff_t>(0, j - kWindow);
           k <= std::min(n - 1, j + kWindow); ++k)
        if (k != j && std::isfinite(d[static_cast<std::size_t>(k)]))
          local.push_back(d[static_cast<std::size_t>(k)]);
      double motion =
          0.0;  // per-axis scale of the neighbours' disagreements (median |3D| = 1.54 sigma)
      if (!local.empty()) {
        std::nth_element(local.begin(),
                         local.begin() + static_cast<std::ptrdiff_t>(local.size() / 2),
                         local.end());
        motion = local[local.size() / 2] / 1.54;
      }
      if (dj > gate_norm * motion) next[static_cast<std::size_t>(j)] = 0.0;
    }
    gates.swap(next);
  }
  return gates;
}

double initialTranslationNoise(const PreparedStream& s) {
  return std::max(robustScale(differenceComponents(s.p, 3)) / std::sqrt(20.0), 1e-7);
}

double initialRotationNoise(const PreparedStream& s) {
  return std::max(robustScale(differenceComponents(bodyIncrements(s), 2)) / std::sqrt(20.0), 1e-7);
}

double initialImuNoise(const std::vector<Eigen::Vector3d>& v) {
  return std::max(robustScale(differenceComponents(v, 2)) / std::sqrt(6.0), 1e-7);
}

double initialTranslationPsd(const PreparedStream& s, double sigma) {
  return psdFromSecondDifferences(differenceComponents(s.p, 2), sigma,
                                  std::max(s.median_period, 1e-4));
}

double initialRotationPsd(const PreparedStream& s, double sigma) {
  // Second differences of the rotation ~ first differences of the body increments.
  return psdFromSecondDifferences(differenceComponents(bodyIncrements(s), 1), sigma,
                                  std::max(s.median_period, 1e-4));
}

}  // namespace detail
}  // namespace dqpose::fusion
