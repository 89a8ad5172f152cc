// Holding one line: the pivot estimate and re-acquisition (see line_track.hpp).
#include "line_track.hpp"

#include <algorithm>
#include <cmath>

#include "horizon/estimate/angles.hpp"

namespace horizon::estimate::detail {
namespace {
constexpr double kPivotForget = 0.999;  ///< per accepted line (≈ the last 1000 lines)
constexpr double kRidge = 0.02;         ///< towards the image centre, relative to the mean weight
constexpr std::size_t kMaxCandidates = 8;
constexpr double kOffsetSigmaPx = 8.0;  ///< offset mismatch that halves a candidate's score (~1.18σ)
constexpr double kOffsetGatePx = 10.0;  ///< a consistent candidate passes this close to the pivot
}  // namespace

void PivotEstimate::add(double nu, double nv, double c) noexcept {
  a00_ = kPivotForget * a00_ + nu * nu;
  a01_ = kPivotForget * a01_ + nu * nv;
  a11_ = kPivotForget * a11_ + nv * nv;
  b0_ = kPivotForget * b0_ + nu * c;
  b1_ = kPivotForget * b1_ + nv * c;
  known_ = true;
}

double PivotEstimate::offset(double nu, double nv) const noexcept {
  if (!known_) return 0.0;  // the image centre
  // p0 = (A + εI)⁻¹ b: well-seen directions from the lines, the rest from the image centre.
  const double eps = kRidge * 0.5 * (a00_ + a11_) + 1e-9;
  const double m00 = a00_ + eps, m11 = a11_ + eps, m01 = a01_;
  const double r0 = b0_, r1 = b1_;
  const double det = m00 * m11 - m01 * m01;
  const double pu = (m11 * r0 - m01 * r1) / det;
  const double pv = (m00 * r1 - m01 * r0) / det;
  return nu * pu + nv * pv;
}

double innovation_gate(const EstimatorConfig& c, double var_pred, double var_fit) noexcept {
  const double r =
      std::clamp(c.r_fit_scale * var_fit, c.r_meas_min * kRadPerDeg * kRadPerDeg, c.r_meas * kRadPerDeg * kRadPerDeg);
  return std::clamp(4.0 * std::sqrt(var_pred + r), c.track_gate_deg * kRadPerDeg, c.gate_deg * kRadPerDeg);
}

Reacquisition reacquire(const EventWindow& window, HoughAccumulator& acc, const PivotEstimate& pivot,
                        const TrackPrediction& pred, const EstimatorConfig& c, std::int64_t t_us, double offset_px,
                        bool allow_switch, const BandExclusion& exclude, FitEvents& scratch) noexcept {
  Reacquisition out;
  const int min_votes = std::max(1, static_cast<int>(std::ceil(c.refine_candidate_fraction * c.min_votes)));
  HoughPeak peaks[kMaxCandidates];
  const std::size_t n = acc.local_peaks(peaks, kMaxCandidates, min_votes);
  double best = -1.0, second = -1.0, strongest = -1.0;
  WindowFit strongest_fit;
  double strongest_delta = 0.0, strongest_offset = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const WindowFit f = fit_window_line(window, acc, peaks[i], t_us, pred.angle_rad, offset_px, c.refine_inlier_px,
                                        c.refine_min_inliers, exclude, scratch);
    if (!f.ok || f.inliers < c.refine_min_inliers) continue;
    ++out.candidates;
    // The prediction at the candidate's mean event time, then the angle error modulo 180°.
    const double predicted = pred.angle_rad + pred.rate_rad_s * f.t_mean_rel_us * 1e-6;
    const double delta = wrap_centered(f.alpha_raw - predicted, kPi);
    const double nu = -std::sin(f.beta), nv = std::cos(f.beta);
    const double doff = nu * f.mu_u + nv * f.mu_v - pivot.offset(nu, nv);
    const double gate = innovation_gate(c, pred.var_angle, f.var_angle);
    const double z = pred.known ? delta / (0.5 * gate) : 0.0;
    const double score =
        f.inliers * std::exp(-0.5 * z * z) * std::exp(-0.5 * (doff / kOffsetSigmaPx) * (doff / kOffsetSigmaPx));
    if (f.inliers > strongest) {
      strongest = f.inliers;
      strongest_fit = f;
      strongest_delta = delta;
      strongest_offset = doff;
    }
    // Consistent: within the gate in angle and passing near the pivot (a
    // parallel edge elsewhere, a static bar, is not the tracked line).
    if (pred.known && (std::abs(delta) > gate || std::abs(doff) > kOffsetGatePx)) continue;
    if (score > best) {
      second = best;
      best = score;
      out.fit = f;
      out.delta_rad = delta;
      out.offset_px = doff;
    } else if (score > second) {
      second = score;
    }
  }
  if (best > 0.0) {
    out.found = true;
    out.consistent = true;
    out.ambiguous = second >= c.ambiguity_ratio * best;
  } else if (allow_switch && strongest > 0.0) {
    out.found = true;
    out.fit = strongest_fit;
    out.delta_rad = strongest_delta;
    out.offset_px = strongest_offset;
  }
  return out;
}

}  // namespace horizon::estimate::detail
