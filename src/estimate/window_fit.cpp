// The main-window line fit (see window_fit.hpp).
#include "window_fit.hpp"

#include <algorithm>
#include <cmath>

#include "line_fit.hpp"

namespace horizon::estimate::detail {
namespace {

/// The polarity evidence and the ON/OFF residual gap along the final line f.
void polarity_sums(const EventWindow& window, const PolarityShift& shift, const LineFit& f, double nru, double nrv,
                   double tol_px, WindowFit& r) noexcept {
  const double du = std::cos(f.beta_rad);
  const double dv = std::sin(f.beta_rad);
  // Fitted normal expressed in the n_ref frame (±1).
  const double frame = (-dv * nru + du * nrv) >= 0.0 ? 1.0 : -1.0;
  double psum = 0.0;
  int pn = 0;
  double res_sum[2] = {0.0, 0.0};
  int res_n[2] = {0, 0};
  window.for_each([&](std::size_t, const WindowEvent& e) {
    double u, v;
    shift.position(e, u, v);
    const double d = (u - f.mu_u) * -dv + (v - f.mu_v) * du;
    if (std::abs(d) > tol_px) return;
    res_sum[e.polarity] += d * frame;
    ++res_n[e.polarity];
    const double along = e.u_px * du + e.v_px * dv;  // position along the line from the image centre
    if (std::abs(along) < 3.0) return;
    const double sg = along > 0.0 ? 1.0 : -1.0;
    psum += e.polarity != 0 ? sg : -sg;
    ++pn;
  });
  r.polarity_sum = psum;
  r.polarity_n = pn;
  const double min_group = std::max(8.0, 0.2 * f.n);
  if (res_n[0] >= min_group && res_n[1] >= min_group) {
    r.offset_valid = true;
    r.offset_residual_px = 0.5 * (res_sum[1] / res_n[1] - res_sum[0] / res_n[0]);
  }
}

/// The fit after pass 1 (moments m of the selected events).
WindowFit finish_fit(const EventWindow& window, PolarityMoments m, const PolarityShift& shift, double nru, double nrv,
                     std::int64_t t_us, double tol_px, int min_inliers) noexcept;

}  // namespace

WindowFit fit_window_line(const EventWindow& window, const HoughAccumulator& acc, const HoughPeak& peak,
                          std::int64_t t_us, double pred_angle, double offset_px, double tol_px,
                          int min_inliers) noexcept {
  const int k = peak.theta_index;
  const int j = peak.rho_index;
  // ON/OFF offset correction along the predicted line's normal (β_ref = −α_pred):
  // ON events are moved by −Δ̂·n_ref, OFF events by +Δ̂·n_ref.
  const double nru = -std::sin(-pred_angle);
  const double nrv = std::cos(-pred_angle);
  const PolarityShift shift{offset_px * nru, offset_px * nrv};
  PolarityMoments m;
  window.for_each([&](std::size_t slot, const WindowEvent& e) {
    const int b = acc.slot_rho_index(slot, k);
    if (b >= j - 1 && b <= j + 1) {
      double u, v;
      shift.position(e, u, v);
      m.add(u, v, static_cast<double>(e.t_us - t_us), e.polarity);
    }
  });
  return finish_fit(window, m, shift, nru, nrv, t_us, tol_px, min_inliers);
}

WindowFit fit_band_line(const EventWindow& window, double nu, double nv, double c, double band_px, std::int64_t t_us,
                        double pred_angle, double offset_px, double tol_px, int min_inliers, int& support) noexcept {
  const double nru = -std::sin(-pred_angle);
  const double nrv = std::cos(-pred_angle);
  const PolarityShift shift{offset_px * nru, offset_px * nrv};
  PolarityMoments m;
  window.for_each([&](std::size_t, const WindowEvent& e) {
    double u, v;
    shift.position(e, u, v);
    if (std::abs(u * nu + v * nv - c) <= band_px) m.add(u, v, static_cast<double>(e.t_us - t_us), e.polarity);
  });
  support = static_cast<int>(m.n());
  if (support < min_inliers) return WindowFit{};
  return finish_fit(window, m, shift, nru, nrv, t_us, tol_px, min_inliers);
}

namespace {

WindowFit finish_fit(const EventWindow& window, PolarityMoments m, const PolarityShift& shift, double nru, double nrv,
                     std::int64_t t_us, double tol_px, int min_inliers) noexcept {
  WindowFit r;
  LineFit f = m.fit();
  if (!f.ok) return r;
  refit(window, shift, tol_px, min_inliers, 2, t_us, f, m);
  r.ok = true;
  r.beta = f.beta_rad;
  r.alpha_raw = -f.beta_rad;
  r.inliers = f.n;
  r.residual_px = std::sqrt(f.var_perp);
  r.mu_u = f.mu_u;
  r.mu_v = f.mu_v;
  r.var_along = f.var_along;
  // Angle variance of a TLS fit: σ⊥² / (n · σ∥²); floor σ⊥ at the pixel
  // quantisation (1/12 px²) so a lucky perfect fit is not over-trusted.
  r.var_angle = std::max(f.var_perp, 1.0 / 12.0) / (m.n() * f.var_along);
  r.t_mean_rel_us = m.st / m.n();
  polarity_sums(window, shift, f, nru, nrv, tol_px, r);
  return r;
}

}  // namespace
}  // namespace horizon::estimate::detail
