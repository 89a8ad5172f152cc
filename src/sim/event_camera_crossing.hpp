// src/sim/event_camera_crossing.hpp — the threshold crossings of one pixel within a sub-step,
// shared by EventCamera's swept-band path (the ideal disk) and its general path (any scene).
//
// Between ta and tb a pixel's log level moves from its value at ta to l_b. Each time it is
// c_on above (ON) or c_off below (OFF) the memorised level, the pixel fires at the time the
// level reaches that threshold, then memorises it — at once, or when its refractory period
// ends (the level at that time). How the level moves within the sub-step is the Profile's:
//   double wake(double t, bool later)  the level at t when the refractory period ends (later:
//                                      t moved past the last crossing; otherwise the level of
//                                      that crossing may be kept)
//   double crossing(double level)      the sub-step fraction at which `level` is reached
//   void crossed(double level)         the pixel fired at `level`
#pragma once

#include <algorithm>

#include "horizon/sim/event_camera.hpp"

namespace horizon::sim {

template <typename Profile>
void EventCamera::cross(Pixel& p, int x, int y, double ta, double tb, double l_b, Profile& level) {
  const double dt = tb - ta;
  const double refr_s = config_.refractory_us * 1e-6;
  double t = ta;
  for (int guard = 0; guard < 64; ++guard) {
    if (p.pending) {
      if (p.t_ready >= tb) break;
      const bool later = p.t_ready > t;
      if (later) t = p.t_ready;
      p.l_ref = level.wake(t, later);
      p.pending = false;
    }
    const double diff = l_b - p.l_ref;
    double reached = 0.0;
    bool on = false;
    if (diff >= p.c_on) {
      reached = p.l_ref + p.c_on;
      on = true;
    } else if (diff <= -p.c_off) {
      reached = p.l_ref - p.c_off;
    } else {
      break;
    }
    const double f = std::clamp(level.crossing(reached), (t - ta) / dt, 1.0);
    const double tc = ta + f * dt;
    emit(tc, x, y, on);
    ++stats_.edge_events;
    t = tc;
    level.crossed(reached);
    if (refr_s > 0.0) {
      p.pending = true;
      p.t_ready = tc + refr_s;
    } else {
      p.l_ref = reached;
    }
  }
}

}  // namespace horizon::sim
