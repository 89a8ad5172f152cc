// src/analysis/step_metrics.cpp — rise, overshoot, settling, steady-state fluctuation.
#include "horizon/analysis/step_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace horizon::analysis {

StepMetrics step_metrics(std::span<const double> t, std::span<const double> y, const StepOptions& o) {
  if (t.size() != y.size()) throw std::invalid_argument("step_metrics: t and y differ in length");
  if (t.size() < 3) throw std::invalid_argument("step_metrics: need at least 3 samples");
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (!(t[i] > t[i - 1])) throw std::invalid_argument("step_metrics: time must be strictly increasing");
  }
  const double step = o.y_ref - o.y0;
  if (step == 0.0) throw std::invalid_argument("step_metrics: y_ref equals y0 (no step)");
  // Work on the normalised response r = (y − y0)/step so that a negative step behaves the same.
  auto norm = [&](std::size_t i) { return (y[i] - o.y0) / step; };
  // Linear interpolation of the first crossing of `level` after t_step.
  auto crossing = [&](double level, double& t_out) {
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (t[i] < o.t_step_s) continue;
      const double a = norm(i - 1), b = norm(i);
      if (b >= level) {
        if (a >= level || t[i - 1] < o.t_step_s) {
          t_out = t[i];
        } else {
          t_out = t[i - 1] + (level - a) / (b - a) * (t[i] - t[i - 1]);
        }
        return true;
      }
    }
    return false;
  };
  StepMetrics m;
  double t10 = 0, t90 = 0;
  if (crossing(0.1, t10) && crossing(0.9, t90)) {
    m.rose = true;
    m.rise_time_s = t90 - t10;
  }
  double peak = -1e300;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < o.t_step_s) continue;
    if (norm(i) > peak) {
      peak = norm(i);
      m.peak_time_s = t[i] - o.t_step_s;
    }
  }
  m.overshoot_pct = std::max(0.0, (peak - 1.0) * 100.0);
  // Settling: the last sample outside the band; settled if it is not the final sample.
  std::size_t last_out = t.size();
  for (std::size_t i = t.size(); i-- > 0;) {
    if (t[i] < o.t_step_s) break;
    if (std::abs(norm(i) - 1.0) > o.settle_band) {
      last_out = i;
      break;
    }
  }
  if (last_out == t.size()) {
    m.settled = true;
    m.settling_time_s = 0.0;
  } else if (last_out + 1 < t.size()) {
    m.settled = true;
    m.settling_time_s = t[last_out + 1] - o.t_step_s;
  }
  const double t_end = t.back();
  double sum = 0, sum_sq = 0, lo = 1e300, hi = -1e300;
  std::size_t n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t_end - o.steady_window_s || t[i] < o.t_step_s) continue;
    sum += y[i];
    sum_sq += y[i] * y[i];
    lo = std::min(lo, y[i]);
    hi = std::max(hi, y[i]);
    ++n;
  }
  if (n > 0) {
    const double mean = sum / static_cast<double>(n);
    m.steady_error = mean - o.y_ref;
    m.steady_fluct_rms = std::sqrt(std::max(0.0, sum_sq / static_cast<double>(n) - mean * mean));
    m.steady_fluct_pp = hi - lo;
  }
  return m;
}

LagEstimate cross_correlation_lag(std::span<const double> x, std::span<const double> y, double dt_s, double max_lag_s) {
  if (x.size() != y.size()) throw std::invalid_argument("cross_correlation_lag: x and y differ in length");
  if (!(dt_s > 0.0) || !(max_lag_s >= 0.0))
    throw std::invalid_argument("cross_correlation_lag: need dt_s > 0 and max_lag_s >= 0");
  const auto n = static_cast<std::ptrdiff_t>(x.size());
  const auto max_lag = std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor(max_lag_s / dt_s)), n - 2);
  LagEstimate best;
  double best_r = -2.0;
  for (std::ptrdiff_t lag = -max_lag; lag <= max_lag; ++lag) {
    // Overlap: x[i] with y[i + lag] for 0 ≤ i, i + lag < n.
    const std::ptrdiff_t i0 = std::max<std::ptrdiff_t>(0, -lag), i1 = std::min(n, n - lag);
    const auto m = static_cast<double>(i1 - i0);
    if (i1 - i0 < 2) continue;
    double sx = 0, sy = 0;
    for (std::ptrdiff_t i = i0; i < i1; ++i) {
      sx += x[static_cast<std::size_t>(i)];
      sy += y[static_cast<std::size_t>(i + lag)];
    }
    const double mx = sx / m, my = sy / m;
    double sxx = 0, syy = 0, sxy = 0;
    for (std::ptrdiff_t i = i0; i < i1; ++i) {
      const double dx = x[static_cast<std::size_t>(i)] - mx, dy = y[static_cast<std::size_t>(i + lag)] - my;
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
    if (!(sxx > 0.0) || !(syy > 0.0)) continue;
    const double r = sxy / std::sqrt(sxx * syy);
    if (r > best_r) {
      best_r = r;
      best = {true, static_cast<double>(lag) * dt_s, r};
    }
  }
  return best;
}

}  // namespace horizon::analysis
