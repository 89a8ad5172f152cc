// src/analysis/delay_regression.cpp — RMSE-vs-speed slope as a delay estimate.
#include "horizon/analysis/delay_regression.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace horizon::analysis {

LineFit fit_line(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size() || x.size() < 2) {
    throw std::invalid_argument("fit_line: need ≥ 2 (x, y) pairs of equal length");
  }
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx <= 0.0) throw std::invalid_argument("fit_line: all x values are equal");
  LineFit f;
  f.n = x.size();
  f.b = sxy / sxx;
  f.a = my - f.b * mx;
  double sse = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = y[i] - (f.a + f.b * x[i]);
    sse += r * r;
  }
  f.r2 = syy > 0 ? 1.0 - sse / syy : 1.0;
  if (x.size() > 2) {
    const double s2 = sse / (n - 2.0);
    f.se_b = std::sqrt(s2 / sxx);
    f.se_a = std::sqrt(s2 * (1.0 / n + mx * mx / sxx));
  }
  return f;
}

DelayFit fit_delay_from_rmse(std::span<const SpeedRmsePoint> points, const DelayFitOptions& options) {
  DelayFit fit;
  fit.used.assign(points.size(), false);
  if (points.empty()) return fit;
  for (const auto& p : points) {
    if (!(p.speed >= 0.0) || !(p.rmse >= 0.0)) {
      throw std::invalid_argument("fit_delay_from_rmse: speed and rmse must be finite and ≥ 0");
    }
  }
  // Floor: the RMSE of the slowest point, or the smallest RMSE if that is lower.
  std::size_t slowest = 0;
  double min_rmse = points[0].rmse;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].speed < points[slowest].speed) slowest = i;
    min_rmse = std::min(min_rmse, points[i].rmse);
  }
  fit.floor = std::min(points[slowest].rmse, min_rmse);

  std::vector<double> x, y;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (p.speed < options.min_speed) continue;
    if (options.model == DelayModel::kLinear && p.rmse < options.floor_ratio * fit.floor) continue;
    fit.used[i] = true;
    if (options.model == DelayModel::kLinear) {
      x.push_back(p.speed);
      y.push_back(p.rmse);
    } else {
      x.push_back(p.speed * p.speed);
      y.push_back(p.rmse * p.rmse);
    }
  }
  fit.n_used = x.size();
  fit.status = DelayFitStatus::kTooFewPoints;
  if (x.size() < 2) return fit;
  LineFit line;
  try {
    line = fit_line(x, y);
  } catch (const std::invalid_argument&) {
    fit.status = DelayFitStatus::kNoSpread;
    return fit;  // all speeds equal: no slope
  }
  double delay = 0, se = 0, intercept = 0;
  if (options.model == DelayModel::kLinear) {
    delay = line.b;
    se = line.se_b;
    intercept = line.a;
  } else {
    delay = std::sqrt(std::max(0.0, line.b));
    se = delay > 0 ? line.se_b / (2.0 * delay) : 0.0;
    intercept = std::sqrt(std::max(0.0, line.a));
  }
  if (options.axis == SpeedAxis::kMeanAbsSinusoid) {
    // mean|θ̇| = (2√2/π)·RMS(θ̇) for a sinusoid, so the raw slope is τ·π/(2√2).
    const double k = std::numbers::pi / (2.0 * std::numbers::sqrt2);
    delay /= k;
    se /= k;
  }
  fit.delay_s = delay;
  fit.delay_stderr_s = se;
  fit.intercept = intercept;
  fit.r2 = line.r2;
  if (x.size() < std::max<std::size_t>(2, options.min_points)) {
    fit.status = DelayFitStatus::kTooFewPoints;
  } else if (options.require_rising && options.model == DelayModel::kLinear && !(line.b > 0.0)) {
    fit.status = DelayFitStatus::kFallsWithSpeed;
  } else {
    fit.status = DelayFitStatus::kOk;
    fit.ok = true;
  }
  return fit;
}

const char* to_string(DelayFitStatus status) {
  switch (status) {
    case DelayFitStatus::kOk: return "ok";
    case DelayFitStatus::kTooFewPoints: return "too few points";
    case DelayFitStatus::kNoSpread: return "no spread in speed";
    case DelayFitStatus::kFallsWithSpeed: return "RMSE falls with speed";
  }
  return "?";
}

}  // namespace horizon::analysis
