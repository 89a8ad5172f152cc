// HorizonEstimator: the fusion of window, Hough peak, line fits and Kalman filter.
//
// Angle bookkeeping (docs/estimator.md): the Hough θ is the normal direction of
// the line, so the line direction is β = θ − 90° and the roll is α = −β = 90° − θ,
// known modulo 180° from the accumulator. The Kalman state is α in radians,
// unwrapped: each measurement is moved by k·180° to the value closest to the
// prediction. The refined mode additionally decides the dark side (α mod 360°).
//
// The parts: window_ingest (events → window and votes), window_fit and
// line_fit (the refined sub-bin line), line_memory (slow motion and rest),
// estimator_config (validation). This file only combines them, tick by tick.
#include "horizon/estimate/horizon_estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/kalman_filter.hpp"
#include "horizon/units.hpp"
#include "line_memory.hpp"
#include "line_track.hpp"
#include "window_fit.hpp"
#include "window_ingest.hpp"

namespace horizon::estimate {
namespace {
constexpr double kDeg2ToRad2 = kRadPerDeg * kRadPerDeg;
constexpr double kSingleEdge = 0.5;  ///< |mean sign(r)·polarity| of a single edge's fit (1 = ideal)
/// First acquisition: a line passing farther than kCentralPx from the image
/// centre is taken only after this many ticks of acquisition (a static edge
/// that dominates a slow window is not the disk's line).
constexpr int kAcquireWaitTicks = 100;
/// The dark side's rotation sign is also read over this baseline: the filter's
/// angle now against its angle at least this long ago (docs/estimator.md,
/// "360° from polarity"). At rest the one-tick predicted rate is noise.
constexpr std::int64_t kSideBaselineUs = 20'000;
/// Past filter angles kept for that baseline (64 ticks: 64 ms at 1 kHz).
constexpr std::size_t kAngleHistory = 64;

const EstimatorConfig& validated(const EstimatorConfig& c) {
  validate(c);
  return c;
}
}  // namespace

struct HorizonEstimator::Impl {
  explicit Impl(const EstimatorConfig& c)
      : config(validated(c)),
        ingest(c),
        kf(c.q_angle * kDeg2ToRad2, c.q_rate * kDeg2ToRad2, c.r_meas * kDeg2ToRad2),
        fit_events(ingest.window().capacity()) {}

  /// One tick's measurement, before it is fed to the filter.
  struct Measurement {
    bool valid = false;
    double angle = 0.0;   ///< unwrapped near the prediction once locked [rad]
    double r = 0.0;       ///< variance [rad²]
    bool reinit = false;  ///< a line switch: restart the angle at this measurement
  };

  EstimatorConfig config;
  detail::WindowIngest ingest;
  KalmanFilter kf;
  detail::FitEvents fit_events;  ///< the events of the fit under way (scratch)

  /// What the fusion carries from tick to tick (besides the filter); reset() clears it.
  struct Track {
    bool ticked = false;
    std::int64_t last_tick_us = 0;
    int gate_misses = 0;
    double side_evidence = 0.0;
    double polarity_offset_px = 0.0;  ///< slow estimate of the ON/OFF line offset (n_ref frame)
    int main_misses = 0;              ///< consecutive ticks without a line from the main window
    double line_mu_u = 0.0;           ///< centroid of the last accepted fit [px]
    double line_mu_v = 0.0;
    double half_length_px = 0.0;  ///< half length of the last accepted fit's line [px]
    detail::PivotEstimate pivot;  ///< where the tracked line turns (hold_line)
    int acquire_ticks = 0;        ///< ticks of the first acquisition so far
    /// The filter's angle after each locked tick (ring, newest at angle_head - 1),
    /// on the current line: cleared by a line switch, shifted with a side flip.
    std::array<std::pair<std::int64_t, double>, kAngleHistory> angles{};
    std::size_t angle_head = 0;
    std::size_t angle_count = 0;
  };
  Track track;
  std::uint64_t flips = 0;     ///< side flips since construction (kept by reset())
  std::uint64_t switches = 0;  ///< line switches since construction (kept by reset())

  void reset_state() noexcept {
    ingest.clear();
    kf.reset();
    track = Track{};
  }

  [[nodiscard]] bool refined() const noexcept { return config.mode == Mode::kRefined; }

  [[nodiscard]] double clamp_r(double var_angle) const noexcept {
    return std::clamp(config.r_fit_scale * var_angle, config.r_meas_min * kDeg2ToRad2, config.r_meas * kDeg2ToRad2);
  }

  void remember_line(double mu_u, double mu_v, double var_along) noexcept {
    track.line_mu_u = mu_u;
    track.line_mu_v = mu_v;
    track.half_length_px = std::sqrt(3.0 * var_along);  // uniform along a segment: var = L²/12
  }

  /// The Kalman prediction to t_us (dt from the previous tick, clamped).
  void predict(std::int64_t t_us, double input_accel) noexcept {
    std::int64_t dt_us = config.nominal_dt_us;
    if (track.ticked) dt_us = std::clamp<std::int64_t>(t_us - track.last_tick_us, 0, config.max_dt_us);
    track.ticked = true;
    track.last_tick_us = t_us;
    if (kf.initialized()) kf.predict(static_cast<double>(dt_us) * 1e-6, input_accel);
  }

  HoughGate last_gate;  ///< the columns find_peak() searched last (read by last_gate())

  /// Records the ±gate_deg columns around the prediction as the last gate (last_gate()).
  void note_gate() noexcept {
    const HoughAccumulator& acc = ingest.accumulator();
    // Predicted line: β = −α, normal θ = β + 90°.
    last_gate.active = true;
    last_gate.center_column = acc.column_of(-kf.angle() + 0.5 * units::kPi);
    last_gate.half_width = static_cast<int>(std::ceil(config.gate_deg * kRadPerDeg / acc.theta_step_rad()));
  }

  /// The strongest line: global, or (refined, locked) within ±gate_deg of the prediction.
  HoughPeak find_peak(bool gated) noexcept {
    HoughAccumulator& acc = ingest.accumulator();
    last_gate.active = gated;
    if (!gated) return acc.peak();
    note_gate();
    return acc.peak_near(last_gate.center_column, last_gate.half_width);
  }

  /// Refined: the sub-bin fit around the peak, carried to the tick, with R from the fit.
  Measurement measure_refined(const HoughPeak& pk, std::int64_t t_us, Estimate& out) noexcept {
    Measurement m;
    const bool use_offset = config.refine_split_polarity && kf.initialized();
    const detail::WindowFit rf = detail::fit_window_line(
        ingest.window(), ingest.accumulator(), pk, t_us, kf.angle(), use_offset ? track.polarity_offset_px : 0.0,
        config.refine_inlier_px, config.refine_min_inliers, detail::BandExclusion{}, fit_events);
    update_polarity_offset(rf);
    // A thin main fit at slow motion (few inliers, window mostly noise) is left
    // to the line memory when that is on and holds more evidence.
    const bool thin = config.line_memory && kf.initialized() && rf.inliers < config.line_memory_below_inliers &&
                      ingest.memory().size() > static_cast<std::size_t>(rf.inliers);
    if (!rf.ok || rf.inliers < config.refine_min_inliers || thin) return m;
    return accept_fit(rf, out);
  }

  /// The slow ON/OFF offset estimate (the offset is a property of the sensor, not of one tick).
  void update_polarity_offset(const detail::WindowFit& rf) noexcept {
    const bool moving = std::abs(kf.rate() * kDegPerRad) >= config.polarity_min_rate_dps;
    if (!config.refine_split_polarity || !kf.initialized() || !moving) return;
    if (!rf.ok || !rf.offset_valid || rf.inliers < config.refine_min_inliers) return;
    // The ON/OFF gap is that of one edge only where ON and OFF lie on opposite
    // halves of the line (the disk turning, |e| ≈ 1); a bar's two edges give
    // both polarities on both halves (e ≈ 0), and learning a gap there tilts
    // the fit (a spoke bar: +0.9° at 90 °/s). Part of holding one line.
    if (config.hold_line && (rf.polarity_n <= 0 || std::abs(rf.polarity_sum) < kSingleEdge * rf.polarity_n)) return;
    track.polarity_offset_px += config.refine_offset_gain * rf.offset_residual_px;
    track.polarity_offset_px = std::clamp(track.polarity_offset_px, -2.0, 2.0);
  }

  /// A refined fit becomes the measurement: carried from the inliers' mean time
  /// to the tick with the predicted rate, R from the fit, the dark side updated.
  Measurement accept_fit(const detail::WindowFit& rf, Estimate& out) noexcept {
    Measurement m;
    const double pred_angle = kf.angle();
    const double pred_rate = kf.rate();
    remember_line(rf.mu_u, rf.mu_v, rf.var_along);
    out.inliers = rf.inliers;
    out.fit_residual_px = rf.residual_px;
    m.angle = rf.alpha_raw;
    if (kf.initialized()) m.angle += pred_rate * (-rf.t_mean_rel_us * 1e-6);
    m.r = clamp_r(rf.var_angle);
    m.valid = true;
    if (kf.initialized()) m.angle = unwrap_to(m.angle, pred_angle, units::kPi);
    if (config.polarity_disambiguation) update_side(rf, m.angle, pred_rate, out.t_us);
    if (config.hold_line) {
      const double nu = -std::sin(rf.beta), nv = std::cos(rf.beta);
      track.pivot.add(nu, nv, nu * rf.mu_u + nv * rf.mu_v);
    }
    return m;
  }

  /// Holding one line (refined, locked): the support within the band of the
  /// predicted line is fitted, without the events of another line that crosses
  /// the band (a static edge, another spoke); when the band holds no consistent
  /// line, the Hough candidates are scored against the prediction instead.
  Measurement measure_held(std::int64_t t_us, Estimate& out) noexcept {
    const double alpha = kf.angle();
    const double nu = std::sin(alpha), nv = std::cos(alpha);  // n = (−sin β, cos β), β = −α
    const double c = track.pivot.offset(nu, nv);
    const detail::BandExclusion crossing = find_competitor(nu, nv, c, out);
    const double offset = config.refine_split_polarity ? track.polarity_offset_px : 0.0;
    int support = 0;
    const detail::WindowFit rf = detail::fit_band_line(
        ingest.window(), nu, nv, c, config.track_band_px, config.track_band_px + 2.0 * config.track_inlier_px, t_us,
        alpha, offset, config.track_inlier_px, config.track_min_inliers, crossing, fit_events, support);
    out.support = support;
    update_polarity_offset(rf);
    const bool thin = config.line_memory && rf.inliers < config.line_memory_below_inliers &&
                      ingest.memory().size() > static_cast<std::size_t>(rf.inliers);
    if (rf.ok && rf.inliers >= config.track_min_inliers && !thin && consistent(rf)) {
      out.tracked = true;
      return accept_fit(rf, out);
    }
    // Lost this tick (the line left the band: a rate not yet known, a gap):
    // the Hough candidates consistent with the prediction, at once.
    return reacquire(t_us, out);
  }

  /// The fit's angle (at its mean time) agrees with the prediction: within 4σ of
  /// the innovation (at least track_gate_deg, at most gate_deg). A line that
  /// crosses the band at an angle (a static edge, another spoke) fails this.
  [[nodiscard]] bool consistent(const detail::WindowFit& rf) const noexcept {
    const double predicted = kf.angle() + kf.rate() * rf.t_mean_rel_us * 1e-6;
    const double limit = detail::innovation_gate(config, kf.covariance()(0, 0), rf.var_angle);
    return std::abs(wrap_centered(rf.alpha_raw - predicted, units::kPi)) <= limit;
  }

  /// Refined, not yet locked: the Hough candidate with the most inliers, weighed
  /// by how close its line passes to the image centre (where the disk's line
  /// does). For the first kAcquireWaitTicks a line farther than kCentralPx from
  /// the centre is not taken, and the events of the strongest line, if it is
  /// such a line, are left out of every candidate's fit (a static edge that
  /// fills a slow window is neither the line to lock on nor part of it).
  Measurement acquire(std::int64_t t_us, Estimate& out) noexcept {
    detail::TrackPrediction pred;
    pred.known = false;
    const bool waiting = track.acquire_ticks < kAcquireWaitTicks;
    detail::BandExclusion off_centre;
    HoughAccumulator& acc = ingest.accumulator();
    if (waiting) {
      const HoughPeak pk = acc.peak();
      if (pk.votes >= candidate_votes() && std::abs(acc.rho_px(pk.rho_index)) > detail::kCentralPx) {
        off_centre = detail::BandExclusion{&acc, pk.theta_index, std::max(candidate_votes(), (pk.votes + 1) / 2)};
      }
    }
    const detail::Reacquisition ra =
        detail::reacquire(ingest.window(), acc, track.pivot, pred, config, t_us, 0.0, true, off_centre, fit_events);
    out.candidates = ra.candidates;
    out.ambiguous = ra.ambiguous;
    if (ra.found && (!waiting || std::abs(ra.offset_px) <= detail::kCentralPx)) return accept_fit(ra.fit, out);
    if (waiting) ++track.acquire_ticks;
    return Measurement{};
  }

  /// A Hough peak with this many votes is a line worth fitting.
  [[nodiscard]] int candidate_votes() const noexcept {
    return std::max(1, static_cast<int>(std::ceil(config.refine_candidate_fraction * config.min_votes)));
  }

  /// The strongest line within the gate around the predicted line (normal
  /// (nu, nv), offset c): if it is another line (own_line(): a static edge,
  /// another spoke), its votes are
  /// the competitor's, ambiguous is set when they reach ambiguity_ratio × the
  /// tracked line's own, and the band leaves out the events that vote for its
  /// column's strong bins (≥ half its votes): that line's events where it
  /// crosses the band. Sets votes, competitor_votes, ambiguous.
  detail::BandExclusion find_competitor(double nu, double nv, double c, Estimate& out) noexcept {
    HoughAccumulator& acc = ingest.accumulator();
    const int nt = acc.theta_columns();
    const int center = acc.column_of(std::atan2(nv, nu));
    const int half =
        std::min(static_cast<int>(std::ceil(config.gate_deg * kRadPerDeg / acc.theta_step_rad())), (nt - 1) / 2);
    const HoughPeak pk = acc.peak_near(center, half);
    const int own_j = acc.rho_index_of(center, nu * c, nv * c);
    int votes = 0;
    for (int j = std::max(own_j - 1, 0); j <= std::min(own_j + 1, acc.rho_bins() - 1); ++j) {
      votes = std::max(votes, acc.searched_count(center, j));
    }
    out.votes = votes;
    const bool own = own_line(pk, nu, nv, c);
    const int candidate_votes = this->candidate_votes();
    detail::BandExclusion ex;
    if (own || pk.votes < candidate_votes) return ex;
    out.competitor_votes = pk.votes;
    out.ambiguous = pk.votes >= config.ambiguity_ratio * votes;
    ex.acc = &acc;
    ex.column = pk.theta_index;
    ex.keep_bin = acc.rho_index_of(pk.theta_index, nu * c, nv * c);
    ex.min_votes = std::max(candidate_votes, (pk.votes + 1) / 2);
    return ex;
  }

  /// A Hough bin is the tracked line itself: within one ρ bin of the
  /// predicted line (normal (nu, nv), offset c) in its column, at an angle the
  /// predicted line took (within one θ column) during the window's span
  /// (window_us back at the filter's rate: a fast line's older events vote a
  /// few columns behind it).
  [[nodiscard]] bool own_line(const HoughPeak& pk, double nu, double nv, double c) const noexcept {
    const HoughAccumulator& acc = ingest.accumulator();
    if (std::abs(pk.rho_index - acc.rho_index_of(pk.theta_index, nu * c, nv * c)) > 1) return false;
    // Normal angle θ = 90° − α: now, and back over the window (α earlier by rate · window_us).
    const double now = 0.5 * units::kPi - kf.angle();
    const double swept = kf.rate() * static_cast<double>(config.window_us) * 1e-6;
    const double mid = wrap_centered(acc.theta_rad(pk.theta_index) - (now + 0.5 * swept), units::kPi);
    return std::abs(mid) <= 0.5 * std::abs(swept) + acc.theta_step_rad();
  }

  /// The track's band held no consistent line: the candidate most consistent
  /// with the prediction (angle and pivot); after switch_after_ticks without one,
  /// also an inconsistent one (a switch).
  Measurement reacquire(std::int64_t t_us, Estimate& out) noexcept {
    detail::TrackPrediction pred;
    pred.angle_rad = kf.angle();
    pred.rate_rad_s = kf.rate();
    pred.var_angle = kf.covariance()(0, 0);
    const bool allow_switch = track.gate_misses + 1 >= config.switch_after_ticks;
    const double offset = config.refine_split_polarity ? track.polarity_offset_px : 0.0;
    const detail::Reacquisition ra = detail::reacquire(ingest.window(), ingest.accumulator(), track.pivot, pred, config,
                                                       t_us, offset, allow_switch, detail::BandExclusion{}, fit_events);
    out.candidates = ra.candidates;
    out.ambiguous = ra.ambiguous;
    if (!ra.found) return Measurement{};
    out.reacquired = true;
    if (ra.consistent) return accept_fit(ra.fit, out);
    // A switch: the old line is given up; the new one starts its own pivot and side.
    ++switches;
    out.line_switch = true;
    track.pivot.reset();
    track.side_evidence = 0.0;
    track.angle_count = 0;
    Measurement m = accept_fit(ra.fit, out);
    m.reinit = true;
    return m;
  }

  /// The main window's measurement (paper: the peak column; refined: the fit).
  Measurement measure(const HoughPeak& pk, std::int64_t t_us, Estimate& out) noexcept {
    if (!refined()) {
      Measurement m;
      if (!pk.accepted) return m;
      m.angle = 0.5 * units::kPi - pk.theta_rad;  // α = −β = −(θ − 90°)
      m.r = kf.r();
      m.valid = true;
      return m;
    }
    const int candidate_votes = this->candidate_votes();
    if (pk.votes < candidate_votes) return Measurement{false, 0.0, kf.r()};
    return measure_refined(pk, t_us, out);
  }

  /// Refined, slow motion or rest (the 3 ms / N window starved or full of
  /// noise): the rate from the memory's event times or the event-count bound,
  /// then the memory's line as a measurement of the past.
  void update_from_memory(std::int64_t t_us, Estimate& out) noexcept {
    const double shift = config.refine_split_polarity ? track.polarity_offset_px : 0.0;
    const detail::MemoryFit mf = detail::fit_line_memory(ingest.memory(), config, t_us, kf.angle(), shift);
    const double bound = detail::rate_bound(config, track.half_length_px, mf.recent);
    const double rate_floor = config.rate_floor_dps * kRadPerDeg;
    // The fitted rate is the mean over up to line_memory_us: used only if the
    // recent inflow could have come from it (a decelerating or reversing line
    // leaves a stale, too fast fit). Otherwise the bound is a rate ≈ 0
    // pseudo-measurement with σ = bound, which stops the predict-only drift of a
    // stale rate at rest. Either comes before the angle, so that the angle is
    // not read as rate (P_rate is huge after the paper's Q).
    if (mf.ok && mf.rate_ok && config.line_memory_fit_rate && std::abs(mf.rate) <= bound) {
      kf.update_rate(mf.rate, std::max(config.r_fit_scale * mf.var_rate, rate_floor * rate_floor));
      out.meas_rate_rad_s = mf.rate;
    } else {
      const double sigma = std::max(bound, rate_floor);
      kf.update_rate(0.0, sigma * sigma);
      out.rate_bounded = true;
    }
    if (!mf.ok) return;
    remember_line(mf.mu_u, mf.mu_v, mf.var_along);
    // The fit is the line at the remembered events' mean time t̄ (tens of ms ago
    // at rest): a measurement of α(t̄) = α − (t − t̄)·α̇, H = [1, −age].
    const double age_s = -mf.t_mean_rel_us * 1e-6;
    const double z = unwrap_to(mf.alpha_raw, kf.angle() - age_s * kf.rate(), units::kPi);
    kf.update_linear(1.0, -age_s, z, clamp_r(mf.var_angle));
    out.inliers = mf.inliers;
    out.fit_residual_px = mf.residual_px;
    out.from_line_memory = true;
    out.meas_valid = true;
    out.meas_angle_rad = z;
    track.gate_misses = 0;
  }

  /// Feeds the main measurement (or counts a gated miss).
  void update(Measurement m, bool gated, Estimate& out) noexcept {
    if (m.valid) {
      if (!kf.initialized()) {
        m.angle = wrap_centered(m.angle, units::kPi);
        kf.initialize(m.angle, 0.0, m.r, config.q_rate * kDeg2ToRad2);
      } else if (m.reinit) {
        m.angle = unwrap_to(m.angle, kf.angle(), units::kPi);
        kf.initialize(m.angle, kf.rate(), m.r, config.q_rate * kDeg2ToRad2);
      } else {
        m.angle = unwrap_to(m.angle, kf.angle(), units::kPi);
        kf.update(m.angle, m.r);
      }
      track.gate_misses = 0;
      out.meas_valid = true;
      out.meas_angle_rad = m.angle;
    } else if (gated && !out.from_line_memory) {
      ++track.gate_misses;
    }
  }

  /// Refined, locked: collect the events near the line as now estimated into
  /// the memory, n = (−sin β, cos β), β = −α.
  void set_memory_band() noexcept {
    const double alpha = kf.angle();
    ingest.set_band(static_cast<float>(std::sin(alpha)), static_cast<float>(std::cos(alpha)),
                    static_cast<float>(track.line_mu_u * std::sin(alpha) + track.line_mu_v * std::cos(alpha)));
  }

  Estimate on_tick(std::int64_t t_us, double input_accel) noexcept {
    ingest.prepare_tick(t_us);
    Estimate out;
    out.t_us = t_us;
    predict(t_us, input_accel);
    const bool held = refined() && config.hold_line && kf.initialized();
    const bool gated = refined() && kf.initialized() && (held || track.gate_misses < config.reacquire_ticks);
    out.gated = gated;
    out.window_size = ingest.window().size();
    Measurement m;
    if (held) {
      note_gate();  // the band and the candidates are judged within the gate around the prediction
      m = measure_held(t_us, out);
    } else if (refined() && config.hold_line) {
      last_gate.active = false;
      m = acquire(t_us, out);
    } else {
      const HoughPeak pk = find_peak(gated);
      out.votes = pk.votes;
      m = measure(pk, t_us, out);
    }
    track.main_misses = m.valid ? 0 : track.main_misses + 1;
    if (refined() && config.line_memory && kf.initialized() && !m.valid &&
        track.main_misses >= config.line_memory_after_misses) {
      update_from_memory(t_us, out);
    }
    update(m, gated, out);
    if (refined() && config.polarity_disambiguation && kf.initialized()) remember_angle(t_us);  // update_side's
    out.locked = kf.initialized();
    out.line_memory_size = ingest.memory().size();
    if (refined() && config.line_memory && out.locked) set_memory_band();
    out.side_evidence = track.side_evidence;
    out.polarity_offset_px = track.polarity_offset_px;
    out.angle_rad = kf.angle();
    out.rate_rad_s = kf.rate();
    if (refined() && out.locked) out.angle_rad += kf.rate() * config.latency_compensation_us * 1e-6;
    out.line_switches = switches;
    return out;
  }

  void remember_angle(std::int64_t t_us) noexcept {
    track.angles[track.angle_head] = {t_us, kf.angle()};
    track.angle_head = (track.angle_head + 1) % kAngleHistory;
    track.angle_count = std::min(track.angle_count + 1, kAngleHistory);
  }

  /// The rotation rate over the baseline: (angle now − the newest remembered
  /// angle at least kSideBaselineUs old) / their time apart; 0 without one.
  [[nodiscard]] double baseline_rate(std::int64_t t_us, double angle_now) const noexcept {
    for (std::size_t k = 1; k <= track.angle_count; ++k) {
      const auto& [t, a] = track.angles[(track.angle_head + kAngleHistory - k) % kAngleHistory];
      if (t_us - t >= kSideBaselineUs) return (angle_now - a) / (static_cast<double>(t_us - t) * 1e-6);
    }
    return 0.0;
  }

  /// Dark-side bookkeeping (docs/estimator.md, "360° from polarity"): for the
  /// line direction d = (cos β, sin β) with the dark side on the −n side, a
  /// counter-clockwise image rotation (β̇ > 0) turns the pixels at +r along d
  /// from white to dark (OFF) and those at −r from dark to white (ON).
  /// The rotation's sign is taken only where the one-tick predicted rate and the
  /// rate over the baseline agree, both at least polarity_min_rate_dps.
  void update_side(const detail::WindowFit& rf, double& meas, double pred_rate, std::int64_t t_us) noexcept {
    if (!kf.initialized() || rf.polarity_n < 10) return;
    const double rate_dps = pred_rate * kDegPerRad;
    if (std::abs(rate_dps) < config.polarity_min_rate_dps) return;
    const double base_dps = baseline_rate(t_us, kf.angle()) * kDegPerRad;
    if (std::abs(base_dps) < config.polarity_min_rate_dps || (base_dps > 0.0) != (rate_dps > 0.0)) return;
    // The unwrapped measurement is −β_fit + m·π; odd m reverses the direction.
    const long m = std::lround((meas - rf.alpha_raw) / units::kPi);
    const double dir_sign = (m % 2 == 0) ? 1.0 : -1.0;
    const double beta_rate_sign = rate_dps > 0.0 ? -1.0 : 1.0;  // β̇ = −α̇
    // Consistent with the current side: Σ sign(r)·pol has the sign of −β̇ (ON =
    // brighter; the other convention reverses every polarity).
    const double convention = config.polarity_convention == PolarityConvention::kOnBrighter ? 1.0 : -1.0;
    const double e = -beta_rate_sign * dir_sign * convention * rf.polarity_sum / rf.polarity_n;
    track.side_evidence = config.polarity_decay * track.side_evidence + e;
    if (track.side_evidence < -config.polarity_flip_threshold) {
      const double shift = kf.angle() > 0.0 ? -units::kPi : units::kPi;
      kf.shift_angle(shift);
      meas += shift;
      for (auto& entry : track.angles) entry.second += shift;
      track.side_evidence = -track.side_evidence;
      track.polarity_offset_px = -track.polarity_offset_px;
      ++flips;
    }
  }
};

HorizonEstimator::HorizonEstimator(const EstimatorConfig& config) : impl_(std::make_unique<Impl>(config)) {}
HorizonEstimator::~HorizonEstimator() = default;
HorizonEstimator::HorizonEstimator(HorizonEstimator&&) noexcept = default;
HorizonEstimator& HorizonEstimator::operator=(HorizonEstimator&&) noexcept = default;

void HorizonEstimator::on_packet(const events::EventPacket& packet) noexcept { impl_->ingest.on_packet(packet.events); }

Estimate HorizonEstimator::on_tick(std::int64_t t_us, double input_accel_rad_s2) noexcept {
  return impl_->on_tick(t_us, input_accel_rad_s2);
}

void HorizonEstimator::reset() noexcept { impl_->reset_state(); }
const EstimatorConfig& HorizonEstimator::config() const noexcept { return impl_->config; }
std::uint64_t HorizonEstimator::dropped_events() const noexcept {
  return impl_->ingest.dropped_out_of_sensor() + impl_->ingest.dropped_out_of_order();
}
std::uint64_t HorizonEstimator::dropped_out_of_sensor() const noexcept { return impl_->ingest.dropped_out_of_sensor(); }
std::uint64_t HorizonEstimator::dropped_out_of_order() const noexcept { return impl_->ingest.dropped_out_of_order(); }
std::uint64_t HorizonEstimator::side_flips() const noexcept { return impl_->flips; }
std::uint64_t HorizonEstimator::line_switches() const noexcept { return impl_->switches; }

const HoughAccumulator& HorizonEstimator::accumulator() const noexcept { return impl_->ingest.accumulator(); }
HoughGate HorizonEstimator::last_gate() const noexcept { return impl_->last_gate; }
std::array<double, 4> HorizonEstimator::covariance() const noexcept {
  if (!impl_->kf.initialized()) return {};
  const KalmanFilter::Matrix& p = impl_->kf.covariance();
  return {p(0, 0), p(0, 1), p(1, 0), p(1, 1)};
}

}  // namespace horizon::estimate
