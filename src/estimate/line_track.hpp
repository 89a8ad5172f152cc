// src/estimate/line_track.hpp — private: holding one line among many (refined
// mode, docs/estimator.md "Holding one line").
//
// The tracked line is predicted as the filter's angle through a point it is
// known to pass: the pivot of a turning line, estimated from the recent lines
// (each accepted line n·p = c is one equation for the pivot p, exponentially
// forgotten, regularised towards the image centre: the lines fix the pivot
// across them at once and along them only as they turn, and until then the
// disk's centre is taken to be near the image centre). Its support is the set
// of window events within a band of that prediction; a line elsewhere in the
// image (a static edge, another spoke) is not in the band, and where it crosses
// the band its events are left out (BandExclusion, window_fit.hpp). When the
// track is lost, re-acquisition scores the Hough candidates against the
// prediction, within the same innovation gate as the band's fit.
#pragma once

#include <cstddef>
#include <cstdint>

#include "horizon/estimate/estimator_config.hpp"
#include "horizon/estimate/event_window.hpp"
#include "horizon/estimate/hough_accumulator.hpp"
#include "window_fit.hpp"

namespace horizon::estimate::detail {

class PivotEstimate {
 public:
  /// An accepted line: normal (nu, nv), offset c = n·p on the line.
  void add(double nu, double nv, double c) noexcept;
  void reset() noexcept { *this = PivotEstimate{}; }
  [[nodiscard]] bool known() const noexcept { return known_; }
  /// The offset n·p0 expected for a line of normal (nu, nv) through the pivot.
  [[nodiscard]] double offset(double nu, double nv) const noexcept;

 private:
  double a00_ = 0.0, a01_ = 0.0, a11_ = 0.0, b0_ = 0.0, b1_ = 0.0;
  bool known_ = false;
};

/// What the filter predicts for the tracked line at the tick.
struct TrackPrediction {
  bool known = true;       ///< false: first acquisition, no angle to be consistent with
  double angle_rad = 0.0;  ///< α (line direction β = −α)
  double rate_rad_s = 0.0;
  double var_angle = 0.0;  ///< the filter's angle variance P00 [rad²]
};

/// The innovation gate of a fit of angle variance var_fit against a
/// prediction of variance var_pred: 4σ of the innovation, clamped to
/// [track_gate_deg, gate_deg] [rad].
double innovation_gate(const EstimatorConfig& c, double var_pred, double var_fit) noexcept;

/// One re-acquisition attempt over the Hough candidates.
struct Reacquisition {
  bool found = false;       ///< a candidate was taken
  bool consistent = false;  ///< ... within the gate of the prediction (the same line found again)
  bool ambiguous = false;   ///< two consistent candidates scored alike
  int candidates = 0;       ///< candidates fitted
  WindowFit fit;
  double delta_rad = 0.0;  ///< its angle − the prediction at its mean time, wrapped to ±90°
  double offset_px = 0.0;  ///< its distance from the pivot (the image centre before any line was seen)
};

/// First acquisition: a candidate this close to the image centre passes
/// through it, as the disk's line does.
inline constexpr double kCentralPx = 12.0;

/// Fits the strongest local Hough peaks and takes the candidate most
/// consistent with the prediction in angle (at the candidate's mean event
/// time, so the predicted rate counts) and in offset (through the pivot; the
/// image centre before any line was seen, where the disk's line passes).
/// With no candidate inside the gate, the strongest one is taken only if
/// `allow_switch`. Without a prediction (pred.known false) only the offset
/// counts. The fits leave out the events `exclude` names; `scratch` holds
/// each candidate's events. Allocation-free.
Reacquisition reacquire(const EventWindow& window, HoughAccumulator& acc, const PivotEstimate& pivot,
                        const TrackPrediction& pred, const EstimatorConfig& c, std::int64_t t_us, double offset_px,
                        bool allow_switch, const BandExclusion& exclude, FitEvents& scratch) noexcept;

}  // namespace horizon::estimate::detail
