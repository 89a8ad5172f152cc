// Holding one line (refined, hold_line) against a static edge that fires in
// bursts: a horizon turning slowly past a straight edge that does not turn
// (docs/estimator.md, "Holding one line among many").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "horizon/estimate/angles.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/units.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::estimate {
namespace {

/// A static straight edge at line angle beta_deg passing offset_px from the
/// image centre (normal side), shaken across one pixel row at 15 Hz: each
/// shake fires every pixel it covers within 200 µs, so for a tick or two the
/// window holds almost nothing else (as a shaken bar of a real scene does).
std::vector<events::Event> shaken_edge(double beta_deg, double offset_px, std::int64_t t1_us) {
  const events::SensorGeometry g = events::kDavis240;
  const double b = beta_deg * units::kRadPerDeg;
  const double nu = -std::sin(b), nv = std::cos(b);
  std::vector<events::Event> out;
  int k = 0;
  for (std::int64_t t0 = 500; t0 < t1_us; t0 += 33333, ++k) {
    std::vector<events::Event> burst;
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const double d = (x - g.cx()) * nu + (g.cy() - y) * nv - offset_px;
        if (std::abs(d) > 0.5) continue;
        events::Event e;
        e.x = static_cast<std::int16_t>(x);
        e.y = static_cast<std::int16_t>(y);
        e.polarity = static_cast<std::uint8_t>(k % 2);
        burst.push_back(e);
      }
    }
    for (std::size_t i = 0; i < burst.size(); ++i) {
      burst[i].t_us = t0 + static_cast<std::int64_t>(200 * i / burst.size());
      out.push_back(burst[i]);
    }
  }
  return out;
}

struct HoldResult {
  double first_lock_deg = 0.0;  ///< error of the first locked tick, modulo 180°
  double max_abs_deg = 0.0;     ///< after the first 0.3 s, modulo 180°
  std::uint64_t switches = 0;
  int valid = 0;
};

/// The horizon turns at 30 °/s from 25° before the edge's direction to 25°
/// past it (1.7 s), the edge 18 px from the centre.
HoldResult hold_past_static_edge() {
  constexpr double kEdgeDeg = 30.0, kRateDps = 30.0;
  constexpr std::int64_t kEnd = 1'800'000;
  auto beta = [&](double t_s) { return (kEdgeDeg - 25.0 + kRateDps * t_s) * units::kRadPerDeg; };
  testing::SyntheticHorizon s;
  s.noise_rate_hz = 2000.0;
  std::vector<events::Event> evs = testing::generate_horizon(s, beta, 0, kEnd);
  const std::vector<events::Event> edge = shaken_edge(kEdgeDeg, 18.0, kEnd);
  evs.insert(evs.end(), edge.begin(), edge.end());
  std::stable_sort(evs.begin(), evs.end(),
                   [](const events::Event& a, const events::Event& b) { return a.t_us < b.t_us; });
  EstimatorConfig c;
  c.mode = Mode::kRefined;
  HorizonEstimator est(c);
  const std::vector<testing::TickRecord> rec = testing::run_ticks(est, evs, beta, 0, kEnd);
  HoldResult r;
  bool locked = false;
  for (const testing::TickRecord& t : rec) {
    const double e = wrap_centered(t.est.angle_rad - t.true_alpha_rad, units::kPi) * units::kDegPerRad;
    if (t.est.locked && !locked) r.first_lock_deg = e;
    locked = locked || t.est.locked;
    if (t.t_us < 300'000) continue;
    r.max_abs_deg = std::max(r.max_abs_deg, std::abs(e));
    r.valid += t.est.meas_valid ? 1 : 0;
  }
  r.switches = est.line_switches();
  return r;
}

TEST(LineHold, GIVEN_a_slow_horizon_turning_past_a_shaken_static_edge_WHEN_refined_THEN_it_keeps_the_horizon) {
  const HoldResult r = hold_past_static_edge();
  EXPECT_LT(std::abs(r.first_lock_deg), 2.0);  // the edge fills the first windows: not the line to lock on
  EXPECT_EQ(r.switches, 0U);
  EXPECT_LT(r.max_abs_deg, 2.0);  // without the exclusion 7°, with the ±gate_deg re-acquisition 16°
  EXPECT_GT(r.valid, 1000);       // of 1500 scored ticks: the horizon is measured, not only coasted
}

}  // namespace
}  // namespace horizon::estimate
