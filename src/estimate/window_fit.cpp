// The main-window line fit (see window_fit.hpp).
#include "window_fit.hpp"

#include <algorithm>
#include <cmath>

#include "line_fit.hpp"

namespace horizon::estimate::detail {
namespace {

/// The polarity evidence and the ON/OFF residual gap along the final line f.
void polarity_sums(const FitEvents& events, const LineFit& f, double nru, double nrv, double tol_px,
                   WindowFit& r) noexcept {
  const double du = std::cos(f.beta_rad);
  const double dv = std::sin(f.beta_rad);
  // Fitted normal expressed in the n_ref frame (±1).
  const double frame = (-dv * nru + du * nrv) >= 0.0 ? 1.0 : -1.0;
  double psum = 0.0;
  int pn = 0;
  double res_sum[2] = {0.0, 0.0};
  int res_n[2] = {0, 0};
  for (const FitEvents::Item& e : events) {
    const double d = (e.u - f.mu_u) * -dv + (e.v - f.mu_v) * du;
    if (std::abs(d) > tol_px) continue;
    res_sum[e.polarity] += d * frame;
    ++res_n[e.polarity];
    const double along = e.ru * du + e.rv * dv;  // position along the line from the image centre
    if (std::abs(along) < 3.0) continue;
    const double sg = along > 0.0 ? 1.0 : -1.0;
    psum += e.polarity != 0 ? sg : -sg;
    ++pn;
  }
  r.polarity_sum = psum;
  r.polarity_n = pn;
  const double min_group = std::max(8.0, 0.2 * f.n);
  if (res_n[0] >= min_group && res_n[1] >= min_group) {
    r.offset_valid = true;
    r.offset_residual_px = 0.5 * (res_sum[1] / res_n[1] - res_sum[0] / res_n[0]);
  }
}

/// Two refits over `events` within tol_px of the previous line (a pass with
/// fewer than min_inliers ends them), then the fit's numbers and polarity sums.
WindowFit finish_fit(const FitEvents& events, PolarityMoments m, double nru, double nrv, double tol_px,
                     int min_inliers) noexcept {
  WindowFit r;
  LineFit f = m.fit();
  if (!f.ok) return r;
  for (int pass = 0; pass < 2; ++pass) {
    const double nu = -std::sin(f.beta_rad);
    const double nv = std::cos(f.beta_rad);
    PolarityMoments next;
    for (const FitEvents::Item& e : events) {
      if (std::abs((e.u - f.mu_u) * nu + (e.v - f.mu_v) * nv) <= tol_px) next.add(e.u, e.v, e.t, e.polarity);
    }
    const LineFit g = next.fit();
    if (!g.ok || g.n < min_inliers) break;
    f = g;
    m = next;
  }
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
  polarity_sums(events, f, nru, nrv, tol_px, r);
  return r;
}

/// The predicted line's normal n_ref (β_ref = −α_pred) and the ON/OFF offset correction along it:
/// ON events are moved by −Δ̂·n_ref, OFF events by +Δ̂·n_ref.
struct ReferenceFrame {
  double nru, nrv;
  PolarityShift shift;
  ReferenceFrame(double pred_angle, double offset_px) noexcept
      : nru(-std::sin(-pred_angle)), nrv(std::cos(-pred_angle)), shift{offset_px * nru, offset_px * nrv} {}
};

enum class Use { kSkip, kNear, kFit };  ///< an event left out, kept for the refits only, or also fitted at first

/// Every window event, corrected by the frame's shift, that `use(slot, u, v)` keeps goes to
/// `scratch` (time relative to t_us); the moments of those it marks kFit are returned.
template <typename Select>
PolarityMoments gather(const EventWindow& window, std::int64_t t_us, const ReferenceFrame& ref, FitEvents& scratch,
                       Select use) noexcept {
  PolarityMoments m;
  scratch.clear();
  window.for_each([&](std::size_t slot, const WindowEvent& e) {
    double u, v;
    ref.shift.position(e, u, v);
    const Use how = use(slot, u, v);
    if (how == Use::kSkip) return;
    const double t = static_cast<double>(e.t_us - t_us);
    scratch.push(u, v, t, e);
    if (how == Use::kFit) m.add(u, v, t, e.polarity);
  });
  return m;
}

}  // namespace

WindowFit fit_window_line(const EventWindow& window, const HoughAccumulator& acc, const HoughPeak& peak,
                          std::int64_t t_us, double pred_angle, double offset_px, double tol_px, int min_inliers,
                          const BandExclusion& exclude, FitEvents& scratch) noexcept {
  const int k = peak.theta_index;
  const int j = peak.rho_index;
  const ReferenceFrame ref(pred_angle, offset_px);
  const PolarityMoments m = gather(window, t_us, ref, scratch, [&](std::size_t slot, double, double) {
    if (exclude(slot)) return Use::kSkip;
    const int b = acc.slot_rho_index(slot, k);
    return b >= j - 1 && b <= j + 1 ? Use::kFit : Use::kNear;
  });
  return finish_fit(scratch, m, ref.nru, ref.nrv, tol_px, min_inliers);
}

WindowFit fit_band_line(const EventWindow& window, double nu, double nv, double c, double band_px, double reach_px,
                        std::int64_t t_us, double pred_angle, double offset_px, double tol_px, int min_inliers,
                        const BandExclusion& exclude, FitEvents& scratch, int& support) noexcept {
  const ReferenceFrame ref(pred_angle, offset_px);
  const PolarityMoments m = gather(window, t_us, ref, scratch, [&](std::size_t slot, double u, double v) {
    const double d = std::abs(u * nu + v * nv - c);
    if (d > reach_px || exclude(slot)) return Use::kSkip;
    return d <= band_px ? Use::kFit : Use::kNear;
  });
  support = static_cast<int>(m.n());
  if (support < min_inliers) return WindowFit{};
  return finish_fit(scratch, m, ref.nru, ref.nrv, tol_px, min_inliers);
}

}  // namespace horizon::estimate::detail
