// Cross-validation windows, folds and the log-grid search (fit_weight_selection.h).
#include "fusion/fit/fit_weight_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dqpose::fusion {

std::vector<CvWindow> crossValidationWindows(double t_begin, double t_end, const CvSettings& s) {
  const double span = t_end - t_begin;
  if (!(span > 0.0)) return {};
  if (span < 2.0 * s.window_s || s.max_windows <= 1) return {{t_begin, t_end, t_begin, t_end}};
  const int count =
      std::max(1, std::min(s.max_windows, static_cast<int>(span / (2.0 * s.window_s))));
  std::vector<CvWindow> out;
  for (int k = 0; k < count; ++k) {
    const double centre = t_begin + span * (k + 0.5) / count;
    CvWindow w;
    w.begin_s = std::max(t_begin, centre - 0.5 * s.window_s);
    w.end_s = std::min(t_end, centre + 0.5 * s.window_s);
    w.score_begin_s = w.begin_s > t_begin ? w.begin_s + s.margin_s : w.begin_s;
    w.score_end_s = w.end_s < t_end ? w.end_s - s.margin_s : w.end_s;
    out.push_back(w);
  }
  return out;
}

int crossValidationFold(double t, double window_begin, const CvSettings& s) {
  const double c = std::floor((t - window_begin) / s.chunk_s);
  const long long chunk = c < 0.0 ? 0 : static_cast<long long>(c);
  return static_cast<int>(chunk % std::max(1, s.folds));
}

double minimizeOnLogGrid(const std::function<double(double)>& score, double lo, double hi,
                         double step, std::vector<CvPoint>* curve) {
  std::vector<CvPoint> seen;
  auto eval = [&](double x) {
    x = std::clamp(x, lo, hi);
    for (const CvPoint& p : seen)
      if (std::fabs(p.log10_weight - x) < 1e-12) return p.score;
    const double v = score(x);
    seen.push_back({x, v});
    return v;
  };
  const int n = std::max(1, static_cast<int>(std::floor((hi - lo) / step + 1e-9)) + 1);
  double best = lo, best_score = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double x = lo + i * step, v = eval(x);
    if (v < best_score) best = x, best_score = v;
  }
  // Halve the step twice around the best point, then a parabola through the best and its
  // neighbours at the finest step.
  double h = step;
  for (int k = 0; k < 2 && std::isfinite(best_score); ++k) {
    h *= 0.5;
    for (double x : {best - h, best + h}) {
      if (x < lo - 1e-12 || x > hi + 1e-12) continue;
      const double v = eval(x);
      if (v < best_score) best = x, best_score = v;
    }
  }
  if (std::isfinite(best_score) && best - h >= lo - 1e-12 && best + h <= hi + 1e-12) {
    const double a = eval(best - h), b = best_score, c = eval(best + h);
    const double den = a - 2.0 * b + c;
    if (den > 0.0) {
      const double x = std::clamp(best + 0.5 * h * (a - c) / den, best - h, best + h);
      const double v = eval(x);
      if (v < best_score) best = x, best_score = v;
    }
  }
  if (curve) {
    std::sort(seen.begin(), seen.end(),
              [](const CvPoint& p, const CvPoint& q) { return p.log10_weight < q.log10_weight; });
    curve->insert(curve->end(), seen.begin(), seen.end());
  }
  return best;
}

}  // namespace dqpose::fusion
