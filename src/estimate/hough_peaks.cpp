// src/estimate/hough_peaks.cpp — HoughAccumulator's searches for more than one
// line (refined mode holding one line among many, docs/estimator.md): the
// strongest line in a gate other than the tracked one, the local maxima of the
// whole accumulator (re-acquisition candidates), and a point's ρ bin.
#include <algorithm>
#include <cmath>

#include "horizon/estimate/hough_accumulator.hpp"

namespace horizon::estimate {

HoughPeak HoughAccumulator::peak_near_excluding(int center_column, int half_width, const RhoRange* exclude) noexcept {
  const int nt = static_cast<int>(n_theta_);
  half_width = std::min(half_width, (nt - 1) / 2);
  flush();
  ensure_counts();
  int best = -1;
  std::size_t best_flat = 0;
  for (int dk = -half_width; dk <= half_width; ++dk) {
    const RhoRange& ex = exclude[dk + half_width];
    int k = (center_column + dk) % nt;
    if (k < 0) k += nt;
    const std::uint16_t* col = counts_.data() + static_cast<std::size_t>(k) * n_rho_;
    for (int j = 0; j < static_cast<int>(n_rho_); ++j) {
      if (j >= ex.lo && j <= ex.hi) {
        j = ex.hi;
        continue;
      }
      if (col[j] > best) {
        best = col[j];
        best_flat = static_cast<std::size_t>(k) * n_rho_ + static_cast<std::size_t>(j);
      }
    }
  }
  return make_peak(best_flat, std::max(best, 0));
}

std::size_t HoughAccumulator::local_peaks(HoughPeak* out, std::size_t max_peaks, int min_votes) noexcept {
  flush();
  ensure_counts();
  std::size_t n = 0;
  const int nt = static_cast<int>(n_theta_);
  const int nr = static_cast<int>(n_rho_);
  auto at = [&](int k, int j) -> int {
    if (k < 0 || k >= nt || j < 0 || j >= nr) return -1;
    return counts_[static_cast<std::size_t>(k) * n_rho_ + static_cast<std::size_t>(j)];
  };
  for (int k = 0; k < nt; ++k) {
    for (int j = 0; j < nr; ++j) {
      const int c = at(k, j);
      if (c < min_votes) continue;
      bool peak = true;
      for (int dk = -1; dk <= 1 && peak; ++dk) {
        for (int dj = -1; dj <= 1; ++dj) {
          if ((dk != 0 || dj != 0) && at(k + dk, j + dj) > c) {
            peak = false;
            break;
          }
        }
      }
      if (!peak) continue;
      // Insert by votes (strongest first); keep max_peaks.
      std::size_t pos = n;
      while (pos > 0 && out[pos - 1].votes < c) --pos;
      if (pos >= max_peaks) continue;
      const std::size_t last = std::min(n, max_peaks - 1);
      for (std::size_t q = last; q > pos; --q) out[q] = out[q - 1];
      out[pos] = make_peak(static_cast<std::size_t>(k) * n_rho_ + static_cast<std::size_t>(j), c);
      n = std::min(n + 1, max_peaks);
    }
  }
  return n;
}

int HoughAccumulator::rho_index_of(int theta_index, double u_px, double v_px) const noexcept {
  const double th = theta_rad(theta_index);
  const double rho = u_px * std::cos(th) + v_px * std::sin(th);
  const int j = static_cast<int>(std::floor(rho / config_.rho_bin_px + rho_offset_ + 0.5));
  return std::clamp(j, 0, static_cast<int>(n_rho_) - 1);
}

}  // namespace horizon::estimate
