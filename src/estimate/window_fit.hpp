// src/estimate/window_fit.hpp — private: the refined estimator's line fit over
// the main window, around a Hough peak (docs/estimator.md, "Sub-bin refinement").
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "horizon/estimate/event_window.hpp"
#include "horizon/estimate/hough_accumulator.hpp"

namespace horizon::estimate::detail {

/// The fitted line and what the fusion needs from it.
struct WindowFit {
  bool ok = false;
  double alpha_raw = 0.0;  ///< −β of the fitted line [rad], modulo π
  double beta = 0.0;
  double var_angle = 0.0;  ///< rad²
  double residual_px = 0.0;
  double t_mean_rel_us = 0.0;  ///< mean inlier time relative to the tick
  double polarity_sum = 0.0;   ///< Σ sign(r)·(ON ? +1 : −1) along direction β
  int polarity_n = 0;
  bool offset_valid = false;        ///< both polarities well represented
  double offset_residual_px = 0.0;  ///< remaining (ON − OFF)/2 normal offset, n_ref frame
  int inliers = 0;
  double mu_u = 0.0;  ///< inlier centroid [px]
  double mu_v = 0.0;
  double var_along = 0.0;  ///< px²
};

/// Window events a fit leaves out: those voting, in θ column `column`, for a
/// bin of ≥ min_votes at least two bins from `keep_bin` (where the tracked
/// line passes its pivot in that column) — another line crossing the tracked
/// one's band. Read right after the search that found that line. column < 0:
/// none.
struct BandExclusion {
  const HoughAccumulator* acc = nullptr;
  int column = -1;
  int min_votes = 0;
  int keep_bin = -10;
  [[nodiscard]] bool operator()(std::size_t slot) const noexcept {
    if (column < 0) return false;
    const int b = acc->slot_rho_index(slot, column);
    return std::abs(b - keep_bin) >= 2 && acc->searched_count(column, b) >= min_votes;
  }
};

/// The events one fit works on, gathered from the window once: ON/OFF-shifted
/// positions, raw positions, times relative to the tick, polarities. The
/// refits and the polarity sums read these instead of the window's ring.
/// Storage for the window's capacity is allocated at construction.
class FitEvents {
 public:
  struct Item {
    double u, v;   ///< shifted position [px]
    double t;      ///< time relative to the tick [µs]
    float ru, rv;  ///< raw position [px]
    int polarity;  ///< 0 OFF, 1 ON
  };
  explicit FitEvents(std::size_t capacity) : items_(capacity) {}
  void clear() noexcept { n_ = 0; }
  void push(double u, double v, double t, const WindowEvent& e) noexcept {
    items_[n_++] = Item{u, v, t, e.u_px, e.v_px, e.polarity};
  }
  [[nodiscard]] const Item* begin() const noexcept { return items_.data(); }
  [[nodiscard]] const Item* end() const noexcept { return items_.data() + n_; }

 private:
  std::vector<Item> items_;
  std::size_t n_ = 0;
};

/// Inlier line fit around the peak: pass 1 takes the window events whose ρ-bin
/// in the peak column is within ±1 of the peak, then two refits within tol_px
/// of the previous line (keeping the last with ≥ min_inliers). Events are
/// ON/OFF offset-corrected by offset_px along the normal of the predicted line
/// (roll pred_angle). Also sums the polarity evidence along the fitted line.
/// Every pass leaves out the events `exclude` names. `scratch` (the window's
/// capacity) holds the window's events meanwhile.
WindowFit fit_window_line(const EventWindow& window, const HoughAccumulator& acc, const HoughPeak& peak,
                          std::int64_t t_us, double pred_angle, double offset_px, double tol_px, int min_inliers,
                          const BandExclusion& exclude, FitEvents& scratch) noexcept;

/// The same fit around the tracked line as predicted (nu·u + nv·v = c): pass 1
/// takes the events within band_px of it, and the refits only see the events
/// within reach_px of it; every pass leaves out the events `exclude` names.
/// `support` receives how many events the band holds.
WindowFit fit_band_line(const EventWindow& window, double nu, double nv, double c, double band_px, double reach_px,
                        std::int64_t t_us, double pred_angle, double offset_px, double tol_px, int min_inliers,
                        const BandExclusion& exclude, FitEvents& scratch, int& support) noexcept;

}  // namespace horizon::estimate::detail
