// APE / RPE evaluation (definitions in fusion/eval/eval.h).
#include "fusion/eval/eval.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>
#include <queue>
#include <stdexcept>

#include "dq/exp_log.h"

namespace dqpose::fusion {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
/// Umeyama: the rotation is undetermined when Sigma's second singular value is this small.
constexpr double kDegenerateSingularRatio = 1e-12;

void checkIncreasing(const std::vector<std::int64_t>& t, const char* which) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] <= t[i - 1]) {
      throw std::invalid_argument(std::string("associateTimestamps: ") + which +
                                  " timestamps are not strictly increasing at row " +
                                  std::to_string(i));
    }
  }
}

/// |a - b| without overflow.
std::uint64_t absDiff(std::int64_t a, std::int64_t b) {
  return a >= b ? static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b)
                : static_cast<std::uint64_t>(b) - static_cast<std::uint64_t>(a);
}

/// Union-find "next unused index" over est rows, in one direction.
class NextFree {
 public:
  explicit NextFree(std::size_t n) : parent_(n + 1) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t find(std::size_t k) {
    while (parent_[k] != k) {
      parent_[k] = parent_[parent_[k]];
      k = parent_[k];
    }
    return k;
  }
  void link(std::size_t k, std::size_t to) { parent_[k] = to; }

 private:
  std::vector<std::size_t> parent_;
};

void checkLog(const PoseLog& log, const char* which) {
  if (log.rotation.size() != log.size() || log.position.size() != log.size()) {
    throw std::invalid_argument(std::string("evaluate: ") + which + " log " + log.path +
                                ": t_ns, rotation and position have different sizes");
  }
}

double angleDeg(const Eigen::Quaterniond& q) { return dq::rotationAngle(q) * kRadToDeg; }

std::string seconds(std::int64_t t_ns) { return formatTimestamp(t_ns); }

/// Shortest text of a duration in seconds: 1000000 ns -> "0.001".
std::string durationText(std::int64_t t_ns) {
  std::string s = formatTimestamp(t_ns);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

std::optional<Alignment> parseAlignment(std::string_view name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  if (name == "sim3") return Alignment::kSim3;
  return std::nullopt;
}

const char* alignmentName(Alignment alignment) {
  switch (alignment) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSe3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
  }
  return "none";
}

std::vector<MatchedPair> associateTimestamps(const std::vector<std::int64_t>& ref_t_ns,
                                             const std::vector<std::int64_t>& est_t_ns,
                                             std::int64_t max_dt_ns) {
  if (max_dt_ns < 0) throw std::invalid_argument("associateTimestamps: max_dt_ns < 0");
  checkIncreasing(ref_t_ns, "ref");
  checkIncreasing(est_t_ns, "est");
  const std::size_t n_est = est_t_ns.size();
  const auto max_dt = static_cast<std::uint64_t>(max_dt_ns);

  // right.find(k): smallest unused est row >= k (n_est: none).
  // left.find(k):  1 + largest unused est row < k (0: none).
  NextFree right(n_est), left(n_est);
  std::vector<std::size_t> split(ref_t_ns.size());  // first est row with t_est >= t_ref
  for (std::size_t i = 0; i < ref_t_ns.size(); ++i) {
    split[i] = static_cast<std::size_t>(
        std::lower_bound(est_t_ns.begin(), est_t_ns.end(), ref_t_ns[i]) - est_t_ns.begin());
  }

  struct Candidate {
    std::uint64_t dt;
    std::size_t ref, est;
    bool operator>(const Candidate& o) const {
      if (dt != o.dt) return dt > o.dt;
      if (ref != o.ref) return ref > o.ref;
      return est > o.est;
    }
  };
  // The nearest unused est row of ref row i within max_dt (ties: the earlier est row).
  auto nearest = [&](std::size_t i, Candidate& c) {
    const std::size_t r = right.find(split[i]);
    const std::size_t l1 = left.find(split[i]);
    bool found = false;
    if (l1 > 0) {
      c = {absDiff(ref_t_ns[i], est_t_ns[l1 - 1]), i, l1 - 1};
      found = true;
    }
    if (r < n_est) {
      const std::uint64_t d = absDiff(est_t_ns[r], ref_t_ns[i]);
      if (!found || d < c.dt) c = {d, i, r};
      found = true;
    }
    return found && c.dt <= max_dt;
  };

  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> queue;
  Candidate c{};
  for (std::size_t i = 0; i < ref_t_ns.size(); ++i) {
    if (nearest(i, c)) queue.push(c);
  }
  std::vector<char> used(n_est, 0);
  std::vector<MatchedPair> out;
  while (!queue.empty()) {
    const Candidate top = queue.top();
    queue.pop();
    if (used[top.est]) {  // taken by a nearer pair: look again for this ref row
      if (nearest(top.ref, c)) queue.push(c);
      continue;
    }
    used[top.est] = 1;
    right.link(top.est, top.est + 1);
    left.link(top.est + 1, top.est);
    out.push_back({top.ref, top.est});
  }
  std::sort(out.begin(), out.end(),
            [](const MatchedPair& a, const MatchedPair& b) { return a.ref < b.ref; });
  return out;
}

Sim3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& source,
                      const std::vector<Eigen::Vector3d>& target, bool with_scale) {
  if (source.size() != target.size()) {
    throw InputError("alignment: " + std::to_string(source.size()) + " source but " +
                     std::to_string(target.size()) + " target positions");
  }
  const std::size_t n = source.size();
  if (n < 3)
    throw InputError("alignment needs at least 3 matched positions, got " + std::to_string(n));
  const double inv_n = 1.0 / static_cast<double>(n);
  Eigen::Vector3d mu_x = Eigen::Vector3d::Zero(), mu_y = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    mu_x += source[k];
    mu_y += target[k];
  }
  mu_x *= inv_n;
  mu_y *= inv_n;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  double var_x = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d dx = source[k] - mu_x;
    sigma += (target[k] - mu_y) * dx.transpose();
    var_x += dx.squaredNorm();
  }
  sigma *= inv_n;
  var_x *= inv_n;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (!(d[0] > 0.0) || d[1] <= kDegenerateSingularRatio * d[0]) {
    throw InputError("alignment is degenerate: the " + std::to_string(n) +
                     " matched positions do not span a plane (all on one line or one point)");
  }
  Eigen::Vector3d s_diag(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s_diag[2] = -1.0;
  const Eigen::Matrix3d r = svd.matrixU() * s_diag.asDiagonal() * svd.matrixV().transpose();

  Sim3 out;
  out.rotation = Eigen::Quaterniond(r).normalized();
  out.scale = with_scale ? d.dot(s_diag) / var_x : 1.0;
  out.translation = mu_y - out.scale * (r * mu_x);
  return out;
}

ErrorStats errorStats(std::vector<double> values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  const double n = static_cast<double>(values.size());
  double sum = 0.0, sse = 0.0;
  s.min = values.front();
  s.max = values.front();
  for (double v : values) {
    sum += v;
    sse += v * v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean = sum / n;
  double var = 0.0;
  for (double v : values) var += (v - s.mean) * (v - s.mean);
  s.stddev = std::sqrt(var / n);
  s.sse = sse;
  s.rmse = std::sqrt(sse / n);
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  s.median = values[mid];
  if (values.size() % 2 == 0) {
    const double below =
        *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (below + s.median);
  }
  return s;
}

EvalResult evaluate(const PoseLog& ref, const PoseLog& est, const EvalOptions& options) {
  checkLog(ref, "ref");
  checkLog(est, "est");
  if (options.max_dt_ns < 0) throw std::invalid_argument("evaluate: max_dt_ns < 0");
  if (options.rpe_delta_ns <= 0) throw std::invalid_argument("evaluate: rpe_delta_ns <= 0");

  EvalResult res;
  res.ref_path = ref.path;
  res.est_path = est.path;
  res.ref_poses = ref.size();
  res.est_poses = est.size();
  res.options = options;
  res.matches = associateTimestamps(ref.t_ns, est.t_ns, options.max_dt_ns);
  if (res.matches.empty()) {
    auto span = [](const PoseLog& log) {
      return log.empty()
                 ? std::string("no poses")
                 : "[" + seconds(log.t_ns.front()) + ", " + seconds(log.t_ns.back()) + "] s";
    };
    throw InputError("no timestamps of " + est.path + " match " + ref.path + " within max-dt " +
                     durationText(options.max_dt_ns) + " s (ref spans " + span(ref) +
                     ", est spans " + span(est) + ")");
  }
  const std::size_t m = res.matches.size();
  for (const MatchedPair& p : res.matches) {
    res.max_abs_dt_ns = std::max<std::int64_t>(
        res.max_abs_dt_ns, static_cast<std::int64_t>(absDiff(ref.t_ns[p.ref], est.t_ns[p.est])));
  }

  if (options.alignment != Alignment::kNone) {
    std::vector<Eigen::Vector3d> source(m), target(m);
    for (std::size_t k = 0; k < m; ++k) {
      source[k] = est.position[res.matches[k].est];
      target[k] = ref.position[res.matches[k].ref];
    }
    try {
      res.alignment = umeyamaAlignment(source, target, options.alignment == Alignment::kSim3);
    } catch (const InputError& e) {
      throw InputError("cannot align " + est.path + " to " + ref.path + " (" +
                       alignmentName(options.alignment) + "): " + e.what());
    }
  }

  // Matched poses: ref as read, est aligned.
  std::vector<Eigen::Quaterniond> q_ref(m), q_est(m);
  std::vector<Eigen::Vector3d> p_ref(m), p_est(m);
  std::vector<std::int64_t> t(m);
  for (std::size_t k = 0; k < m; ++k) {
    const MatchedPair& p = res.matches[k];
    q_ref[k] = ref.rotation[p.ref];
    p_ref[k] = ref.position[p.ref];
    q_est[k] = res.alignment.rotation * est.rotation[p.est];
    p_est[k] = res.alignment.apply(est.position[p.est]);
    t[k] = ref.t_ns[p.ref];
  }

  res.ape_translation_m.resize(m);
  res.ape_rotation_deg.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    res.ape_translation_m[k] = (p_ref[k] - p_est[k]).norm();
    res.ape_rotation_deg[k] = angleDeg(q_ref[k].conjugate() * q_est[k]);
  }
  res.ape_translation = errorStats(res.ape_translation_m);
  res.ape_rotation = errorStats(res.ape_rotation_deg);

  // RPE pairs: j > i with t_j nearest to t_i + delta, within max_dt of it.
  auto partner = [&](std::size_t i, std::size_t& j) {
    const std::int64_t goal = t[i] + options.rpe_delta_ns;
    const auto it = std::lower_bound(t.begin() + static_cast<std::ptrdiff_t>(i) + 1, t.end(), goal);
    const auto k = static_cast<std::size_t>(it - t.begin());
    bool found = false;
    std::uint64_t best = 0;
    if (k > i + 1) {
      best = absDiff(goal, t[k - 1]);
      j = k - 1;
      found = true;
    }
    if (k < m && (!found || absDiff(t[k], goal) < best)) {
      best = absDiff(t[k], goal);
      j = k;
      found = true;
    }
    return found && best <= static_cast<std::uint64_t>(options.max_dt_ns);
  };
  for (std::size_t i = 0; i + 1 < m;) {
    std::size_t j = 0;
    const bool ok = partner(i, j);
    if (ok) res.rpe_pairs.push_back({i, j});
    if (options.rpe_all_pairs || !ok) {
      ++i;
    } else {
      i = j;
    }
  }
  res.rpe_translation_m.reserve(res.rpe_pairs.size());
  res.rpe_rotation_deg.reserve(res.rpe_pairs.size());
  for (const RpePair& pair : res.rpe_pairs) {
    const std::size_t i = pair.first, j = pair.second;
    // Q_ij = Q_i^-1 Q_j, P_ij = P_i^-1 P_j, E = Q_ij^-1 P_ij:
    // R_E = R(Q_ij)^T R(P_ij), t_E = R(Q_ij)^T (t(P_ij) - t(Q_ij)), |t_E| = |t(P_ij) - t(Q_ij)|.
    const Eigen::Quaterniond q_ref_ij = q_ref[i].conjugate() * q_ref[j];
    const Eigen::Quaterniond q_est_ij = q_est[i].conjugate() * q_est[j];
    const Eigen::Vector3d p_ref_ij = q_ref[i].conjugate() * (p_ref[j] - p_ref[i]);
    const Eigen::Vector3d p_est_ij = q_est[i].conjugate() * (p_est[j] - p_est[i]);
    res.rpe_translation_m.push_back((q_ref_ij.conjugate() * (p_est_ij - p_ref_ij)).norm());
    res.rpe_rotation_deg.push_back(angleDeg(q_ref_ij.conjugate() * q_est_ij));
  }
  res.rpe_translation = errorStats(res.rpe_translation_m);
  res.rpe_rotation = errorStats(res.rpe_rotation_deg);
  return res;
}

namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

std::string statsRow(const char* name, const ErrorStats& s) {
  char head[64];
  std::snprintf(head, sizeof(head), "%-16s%8zu", name, s.count);
  std::string row = head;
  for (double v : {s.rmse, s.mean, s.median, s.stddev, s.min, s.max}) {
    row += std::isnan(v) ? std::string("           -") : fmt(" %11.6g", v);
  }
  return row + "\n";
}

std::string vec(const double* v, int n) {
  std::string s = "(";
  for (int k = 0; k < n; ++k) {
    if (k) s += " ";
    s += fmt("%.9g", v[k]);
  }
  return s + ")";
}

nlohmann::ordered_json statsJson(const ErrorStats& s) {
  auto num = [](double v) {
    return std::isnan(v) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(v);
  };
  nlohmann::ordered_json j;
  j["count"] = s.count;
  j["rmse"] = num(s.rmse);
  j["mean"] = num(s.mean);
  j["median"] = num(s.median);
  j["std"] = num(s.stddev);
  j["min"] = num(s.min);
  j["max"] = num(s.max);
  j["sse"] = num(s.sse);
  return j;
}

}  // namespace

std::string formatEvalTable(const EvalResult& r) {
  const Sim3& a = r.alignment;
  const double q[4] = {a.rotation.x(), a.rotation.y(), a.rotation.z(), a.rotation.w()};
  const double t[3] = {a.translation.x(), a.translation.y(), a.translation.z()};
  std::string out;
  out += "ref        " + r.ref_path + " (" + std::to_string(r.ref_poses) + " poses)\n";
  out += "est        " + r.est_path + " (" + std::to_string(r.est_poses) + " poses)\n";
  out += "matched    " + std::to_string(r.matches.size()) + " pairs within max-dt " +
         durationText(r.options.max_dt_ns) + " s (largest |dt| " + durationText(r.max_abs_dt_ns) +
         " s)\n";
  out += std::string("alignment  ") + alignmentName(r.options.alignment);
  if (r.options.alignment != Alignment::kNone) {
    out += ": est -> ref  scale " + fmt("%.12g", a.scale) + ", rotation (x y z w) " + vec(q, 4) +
           ", translation [m] " + vec(t, 3);
  }
  out += "\n";
  out += "RPE pairs  delta " + durationText(r.options.rpe_delta_ns) + " s, " +
         (r.options.rpe_all_pairs ? "all pairs" : "non-overlapping pairs") + "\n\n";
  out +=
      "                   count        rmse        mean      median         std         min        "
      " max\n";
  out += statsRow("APE trans [m]", r.ape_translation);
  out += statsRow("APE rot [deg]", r.ape_rotation);
  out += statsRow("RPE trans [m]", r.rpe_translation);
  out += statsRow("RPE rot [deg]", r.rpe_rotation);
  return out;
}

std::string formatEvalJson(const EvalResult& r) {
  using Json = nlohmann::ordered_json;
  const Sim3& a = r.alignment;
  Json j;
  j["ref"] = {{"path", r.ref_path}, {"poses", r.ref_poses}};
  j["est"] = {{"path", r.est_path}, {"poses", r.est_poses}};
  j["max_dt_s"] = static_cast<double>(r.options.max_dt_ns) * 1e-9;
  j["matched"] = r.matches.size();
  j["max_abs_dt_s"] = static_cast<double>(r.max_abs_dt_ns) * 1e-9;
  j["alignment"] = {
      {"method", alignmentName(r.options.alignment)},
      {"rotation_xyzw", {a.rotation.x(), a.rotation.y(), a.rotation.z(), a.rotation.w()}},
      {"translation_m", {a.translation.x(), a.translation.y(), a.translation.z()}},
      {"scale", a.scale}};
  j["ape"] = {{"translation_m", statsJson(r.ape_translation)},
              {"rotation_deg", statsJson(r.ape_rotation)}};
  j["rpe"] = {{"delta_s", static_cast<double>(r.options.rpe_delta_ns) * 1e-9},
              {"all_pairs", r.options.rpe_all_pairs},
              {"pairs", r.rpe_pairs.size()},
              {"translation_m", statsJson(r.rpe_translation)},
              {"rotation_deg", statsJson(r.rpe_rotation)}};
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace dqpose::fusion
