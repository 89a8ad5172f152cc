// src/analysis/sine_fit.cpp — least-squares sine fit at a known frequency.
#include "horizon/analysis/sine_fit.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace horizon::analysis {

SineFit fit_sine(std::span<const double> t, std::span<const double> y, double omega, bool fit_trend) {
  if (t.size() != y.size()) throw std::invalid_argument("fit_sine: t and y differ in length");
  if (t.size() < 5) throw std::invalid_argument("fit_sine: need at least 5 samples");
  if (!(omega > 0.0)) throw std::invalid_argument("fit_sine: omega must be > 0");
  const auto n = static_cast<Eigen::Index>(t.size());
  const Eigen::Index cols = fit_trend ? 4 : 3;
  // Centre time so the trend column is well conditioned.
  const double t0 = 0.5 * (t.front() + t.back());
  Eigen::MatrixXd a(n, cols);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ti = t[static_cast<std::size_t>(i)];
    a(i, 0) = std::sin(omega * ti);
    a(i, 1) = std::cos(omega * ti);
    a(i, 2) = 1.0;
    if (fit_trend) a(i, 3) = ti - t0;
    b(i) = y[static_cast<std::size_t>(i)];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  SineFit f;
  // a·sin + b·cos = A·sin(ωt + φ) with A cos φ = a, A sin φ = b.
  f.amplitude = std::hypot(c(0), c(1));
  f.phase_rad = std::atan2(c(1), c(0));
  f.trend = fit_trend ? c(3) : 0.0;
  f.offset = c(2) - (fit_trend ? c(3) * t0 : 0.0);
  f.residual_rms = std::sqrt((a * c - b).squaredNorm() / static_cast<double>(n));
  return f;
}

FrequencyPoint frequency_point(std::span<const double> t, std::span<const double> u,
                               std::span<const double> y, double omega) {
  const SineFit fu = fit_sine(t, u, omega);
  const SineFit fy = fit_sine(t, y, omega);
  if (!(fu.amplitude > 0.0)) throw std::invalid_argument("frequency_point: input has no component at omega");
  FrequencyPoint p;
  p.omega_rad_s = omega;
  p.input_amplitude = fu.amplitude;
  p.output_amplitude = fy.amplitude;
  p.gain = fy.amplitude / fu.amplitude;
  p.gain_db = 20.0 * std::log10(std::max(p.gain, 1e-300));
  double ph = (fy.phase_rad - fu.phase_rad) * 180.0 / std::numbers::pi;
  while (ph > 180.0) ph -= 360.0;
  while (ph <= -180.0) ph += 360.0;
  p.phase_deg = ph;
  // Sine amplitude A has RMS A/√2.
  const double rel = fy.amplitude > 0 ? fy.residual_rms / (fy.amplitude / std::numbers::sqrt2) : 1.0;
  p.coherence = std::clamp(1.0 - rel * rel, 0.0, 1.0);
  return p;
}

}  // namespace horizon::analysis
