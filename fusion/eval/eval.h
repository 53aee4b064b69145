// Trajectory evaluation: timestamp association, Umeyama alignment, absolute and relative
// pose error (APE / RPE) with the same definitions as evo (Grupp, "evo: Python package for
// the evaluation of odometry and SLAM", 2017) and the TUM RGB-D benchmark (Sturm et al. 2012).
//
// Poses are world_T_body. With ref pose Q_i and estimated pose P_i (after alignment):
//   APE translation   e_i = | t(Q_i) - t(P_i) |                      [m]    = evo_ape -r trans_part
//   APE rotation      e_i = angle( R(Q_i)^-1 R(P_i) )                [deg]  = evo_ape -r angle_deg
//   RPE               E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)
//                     translation |t(E_ij)| [m], rotation angle(R(E_ij)) [deg] = evo_rpe -r
//                     trans_part / angle_deg
// angle(q) = 2 atan2(|vec q|, |w|) in [0, 180] deg (q and -q give the same angle).
//
// RPE pairs: over the matched poses (sorted by ref time t_k), for every i the partner j > i
// is the matched pose whose time is nearest to t_i + delta, kept if within max_dt of it.
// delta is in SECONDS (like the TUM benchmark's evaluate_rpe.py), where evo counts frames:
// for a log at a constant rate r, our delta d equals evo_rpe `--delta (d * r) --delta_unit f
// --all_pairs`; with rpe_all_pairs = false the pairs do not overlap (i, j, then j, ...),
// which is evo's default without --all_pairs.
//
// Alignment (evo -a / -as): est is mapped onto ref by the similarity S = (s, R, t) minimising
// sum_k |p_ref,k - (s R p_est,k + t)|^2 over the matched positions (Umeyama 1991; s = 1 for
// se3). The aligned est pose is (R R_est, s R p_est + t); APE and RPE use the aligned est.
//
// Statistics are those of evo (numpy): rmse = sqrt(sse / n), mean, median (mean of the two
// middle values for even n), std (population, ddof 0), min, max, sse = sum e^2.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/io/pose_log.h"

namespace dqpose::fusion {

enum class Alignment { kNone, kSe3, kSim3 };

/// "none", "se3", "sim3" -> Alignment; nullopt otherwise.
std::optional<Alignment> parseAlignment(std::string_view name);
/// The name parseAlignment() accepts.
const char* alignmentName(Alignment alignment);

/// One associated pair: row `ref` of the reference and row `est` of the estimate.
struct MatchedPair {
  std::size_t ref = 0;
  std::size_t est = 0;
  friend bool operator==(const MatchedPair&, const MatchedPair&) = default;
};

/// Associates timestamps (both strictly increasing): every candidate pair with
/// |t_est - t_ref| <= max_dt_ns, taken nearest first (ties: earlier ref, then earlier est),
/// each ref and each est row used at most once. Sorted by ref row.
/// Throws std::invalid_argument if a sequence is not strictly increasing or max_dt_ns < 0.
std::vector<MatchedPair> associateTimestamps(const std::vector<std::int64_t>& ref_t_ns,
                                             const std::vector<std::int64_t>& est_t_ns,
                                             std::int64_t max_dt_ns);

/// A similarity p -> scale * rotation * p + translation (here it maps est onto ref).
struct Sim3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const {
    return scale * (rotation * p) + translation;
  }
};

/// Umeyama (1991) least-squares similarity with target_k ~= s R source_k + t:
///   mu_x, mu_y means; Sigma = 1/n sum (y_k - mu_y)(x_k - mu_x)^T = U D V^T;
///   S = diag(1, 1, det(U) det(V) < 0 ? -1 : 1); R = U S V^T;
///   s = trace(D S) / sigma_x^2 (with_scale, sigma_x^2 = 1/n sum |x_k - mu_x|^2; else 1);
///   t = mu_y - s R mu_x.
/// Throws InputError if the sizes differ or the rotation is not determined (fewer than 3
/// points, or all on one line: second singular value of Sigma <= 1e-12 of the first).
Sim3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& source,
                      const std::vector<Eigen::Vector3d>& target, bool with_scale);

struct ErrorStats {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;  ///< all other fields are NaN when count == 0
  double rmse = kNaN;
  double mean = kNaN;
  double median = kNaN;
  double stddev = kNaN;  ///< population standard deviation (ddof 0); JSON key "std"
  double min = kNaN;
  double max = kNaN;
  double sse = kNaN;  ///< sum of squares
};

/// The statistics of `values` (see the header comment).
ErrorStats errorStats(std::vector<double> values);

struct EvalOptions {
  Alignment alignment = Alignment::kNone;
  std::int64_t max_dt_ns = 1'000'000;         ///< association tolerance (default 1 ms)
  std::int64_t rpe_delta_ns = 1'000'000'000;  ///< RPE interval (default 1 s), > 0
  bool rpe_all_pairs = true;                  ///< false: non-overlapping pairs (evo default)
};

/// The RPE pair (matches[first], matches[second]), first < second.
struct RpePair {
  std::size_t first = 0;
  std::size_t second = 0;
};

struct EvalResult {
  std::string ref_path, est_path;
  std::size_t ref_poses = 0, est_poses = 0;
  EvalOptions options;

  std::vector<MatchedPair> matches;  ///< sorted by ref time
  std::int64_t max_abs_dt_ns = 0;    ///< largest |t_est - t_ref| among the matches

  Sim3 alignment;  ///< est -> ref; identity for Alignment::kNone

  std::vector<double> ape_translation_m;     ///< per match
  std::vector<double> ape_rotation_deg;      ///< per match
  ErrorStats ape_translation, ape_rotation;  ///< [m], [deg]

  std::vector<RpePair> rpe_pairs;
  std::vector<double> rpe_translation_m;     ///< per RPE pair
  std::vector<double> rpe_rotation_deg;      ///< per RPE pair
  ErrorStats rpe_translation, rpe_rotation;  ///< [m], [deg]
};

/// Associates, aligns and computes APE and RPE of `est` against `ref`.
/// Throws InputError when no timestamps match within max_dt (the message gives both spans)
/// or the alignment is degenerate; std::invalid_argument for bad options (max_dt < 0,
/// delta <= 0) or malformed logs (sizes differ, time not strictly increasing).
EvalResult evaluate(const PoseLog& ref, const PoseLog& est, const EvalOptions& options = {});

/// A human-readable report (several lines, ends with '\n').
std::string formatEvalTable(const EvalResult& result);

/// One JSON object (2-space indented, ends with '\n'); keys are listed in tools/cmd_eval.cpp.
/// Statistics of an empty set are null.
std::string formatEvalJson(const EvalResult& result);

}  // namespace dqpose::fusion
