// src/analysis/latency_budget.cpp — budget sums and closed-form stage models.
#include "horizon/analysis/latency_budget.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

namespace horizon::analysis {

double LatencyBudget::total_ms(StagePath path) const {
  double s = 0.0;
  for (const auto& st : stages) {
    if (st.path == path) s += st.mean_ms;
  }
  return s;
}

double LatencyBudget::total_ms() const {
  double s = 0.0;
  for (const auto& st : stages) s += st.mean_ms;
  return s;
}

std::size_t LatencyBudget::find(const std::string& name) const {
  for (std::size_t i = 0; i < stages.size(); ++i) {
    if (stages[i].name == name) return i;
  }
  return stages.size();
}

BudgetCheck check_budget(double budget_ms, double measured_ms, double tolerance_ms) {
  BudgetCheck c;
  c.budget_ms = budget_ms;
  c.measured_ms = measured_ms;
  c.difference_ms = budget_ms - measured_ms;
  c.within = std::abs(c.difference_ms) <= tolerance_ms;
  return c;
}

const char* to_string(StageSource s) {
  switch (s) {
    case StageSource::kModel: return "model";
    case StageSource::kSimulator: return "simulator";
    case StageSource::kTrace: return "trace";
    case StageSource::kMeasured: return "measured";
  }
  return "?";
}

const char* to_string(StagePath p) {
  switch (p) {
    case StagePath::kEstimation: return "estimation";
    case StagePath::kActuation: return "actuation";
  }
  return "?";
}

double periodic_release_mean_wait_s(double period_s) {
  if (period_s < 0.0) throw std::invalid_argument("periodic_release_mean_wait_s: period must be ≥ 0");
  return 0.5 * period_s;
}

double window_mean_age_s(double rate_hz, double n, double window_s) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("window_mean_age_s: event rate must be > 0");
  if (!(n > 0.0) || !(window_s > 0.0)) throw std::invalid_argument("window_mean_age_s: N and window must be > 0");
  return 0.5 * std::min(n / rate_hz, window_s);
}

double uart_frame_s(double bytes, double baud) {
  if (!(baud > 0.0) || bytes < 0.0) throw std::invalid_argument("uart_frame_s: need baud > 0 and bytes ≥ 0");
  return bytes * 10.0 / baud;
}

double dshot_frame_s(double bitrate_bps) {
  if (!(bitrate_bps > 0.0)) throw std::invalid_argument("dshot_frame_s: bitrate must be > 0");
  return 16.0 / bitrate_bps;
}

double kalman_group_delay_s(double q_angle, double q_rate, double r, double dt, double omega) {
  if (!(dt > 0.0) || !(r > 0.0) || q_angle < 0.0 || q_rate < 0.0 || !(omega > 0.0)) {
    throw std::invalid_argument("kalman_group_delay_s: need dt, r, omega > 0 and q ≥ 0");
  }
  Eigen::Matrix2d f;
  f << 1.0, dt, 0.0, 1.0;
  const Eigen::Matrix2d q = Eigen::Vector2d(q_angle, q_rate).asDiagonal();
  const Eigen::RowVector2d h(1.0, 0.0);
  Eigen::Matrix2d p = Eigen::Matrix2d::Identity() * 1e3;
  Eigen::Vector2d k = Eigen::Vector2d::Zero();
  for (int it = 0; it < 100000; ++it) {
    const Eigen::Matrix2d pp = f * p * f.transpose() + q;
    const Eigen::Vector2d kn = pp * h.transpose() / (h * pp * h.transpose() + r);
    p = (Eigen::Matrix2d::Identity() - kn * h) * pp;
    if ((kn - k).norm() < 1e-14) {
      k = kn;
      break;
    }
    k = kn;
  }
  // x̂_k = A·x̂_{k−1} + K·z_k with A = (I − K H) F, so X(z) = (I − A z⁻¹)⁻¹ K Z(z).
  const Eigen::Matrix2d a = (Eigen::Matrix2d::Identity() - k * h) * f;
  const std::complex<double> zinv = std::exp(std::complex<double>(0.0, -omega * dt));
  Eigen::Matrix2cd m = Eigen::Matrix2cd::Identity() - a.cast<std::complex<double>>() * zinv;
  const Eigen::Vector2cd x = m.inverse() * k.cast<std::complex<double>>();
  return -std::arg(x(0)) / omega;
}

}  // namespace horizon::analysis
