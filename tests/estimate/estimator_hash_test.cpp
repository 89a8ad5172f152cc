// tests/estimate/estimator_hash_test.cpp — the estimator's outputs, hashed bit for bit.
//
// Runs the public HorizonEstimator API over ~220 configurations (both modes;
// window sizes and ages, ρ/θ bins, min_votes, gates, line memory on and off,
// polarity options, latency compensation, sensor sizes ...) on seeded synthetic
// streams at several speeds, with timestamp jitter, background noise, gaps,
// out-of-order and out-of-sensor events, delivered in one or several packets
// per tick with jittered tick times, and hashes every output field of every
// tick (the bytes of the doubles) plus the drop and flip counters. The paper
// and refined hashes are asserted separately: a refactoring must leave both
// unchanged; an intended change of the refined estimator updates only the
// refined hash, and its commit says why. Paper mode is the paper's estimator
// and its hash never changes.
//
// HORIZON_HASH_DUMP=FILE writes one line per configuration (its hash and
// description), to find which configurations a change moved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/units.hpp"
#include "synthetic_horizon.hpp"

namespace horizon::estimate {
namespace {

using testing::generate_horizon;
using testing::SyntheticHorizon;
using units::kRadPerDeg;

/// FNV-1a, 64 bit, over raw bytes.
class Hash {
 public:
  void bytes(const void* p, std::size_t n) noexcept {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  template <class T>
  void add(const T& v) noexcept {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  void add(bool v) noexcept { add(static_cast<std::uint8_t>(v ? 1 : 0)); }
  [[nodiscard]] std::uint64_t value() const noexcept { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

/// Every output field of a tick, in declaration order (each double by its bytes).
/// The line-holding fields (refined, hold_line) are hashed only when that is on,
/// so configurations without it keep their hashes.
void hash_estimate(Hash& h, const Estimate& e, bool held) {
  h.add(e.t_us);
  h.add(e.angle_rad);
  h.add(e.rate_rad_s);
  h.add(e.meas_angle_rad);
  h.add(e.meas_valid);
  h.add(e.locked);
  h.add(e.votes);
  h.add(static_cast<std::uint64_t>(e.window_size));
  h.add(e.inliers);
  h.add(e.fit_residual_px);
  h.add(e.side_evidence);
  h.add(e.polarity_offset_px);
  h.add(e.gated);
  h.add(e.from_line_memory);
  h.add(e.rate_bounded);
  h.add(e.meas_rate_rad_s);
  h.add(static_cast<std::uint64_t>(e.line_memory_size));
  if (!held) return;
  const auto add_each = [&h](const auto&... v) { (h.add(v), ...); };
  add_each(e.tracked, e.support, e.competitor_votes, e.ambiguous, e.reacquired, e.candidates, e.line_switch,
           e.line_switches);
}

// --- streams ------------------------------------------------------------------

struct Stream {
  const char* name;
  events::SensorGeometry geometry;
  std::int64_t duration_us;
  std::vector<events::Event> events;
};

std::function<double(double)> spin(double beta0_deg, double rate_dps) {
  return [=](double t) { return (beta0_deg + rate_dps * t) * kRadPerDeg; };
}

/// Inserts `n` events outside the sensor and `n` events older than their
/// predecessor at random positions (the estimator must drop and count them).
void corrupt(std::vector<events::Event>& evs, const events::SensorGeometry& g, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (std::size_t k = 0; k < 2 * n && evs.size() > 2; ++k) {
    const std::size_t at = 1 + rng() % (evs.size() - 1);
    events::Event e = evs[at];
    if (k % 2 == 0) {
      switch (rng() % 4) {
        case 0: e.x = static_cast<std::int16_t>(g.width); break;
        case 1: e.y = static_cast<std::int16_t>(g.height); break;
        case 2: e.x = -1; break;
        default: e.y = static_cast<std::int16_t>(-7); break;
      }
    } else {
      e.t_us -= 1 + static_cast<std::int64_t>(rng() % 900);
    }
    evs.insert(evs.begin() + static_cast<std::ptrdiff_t>(at), e);
  }
}

/// Removes the events in [t0, t1) (a stall of the camera or the USB link).
void gap(std::vector<events::Event>& evs, std::int64_t t0, std::int64_t t1) {
  std::erase_if(evs, [=](const events::Event& e) { return e.t_us >= t0 && e.t_us < t1; });
}

Stream make_stream(const char* name, events::SensorGeometry g, double noise_hz, std::uint64_t seed,
                   const std::function<double(double)>& beta, std::int64_t dur_us) {
  SyntheticHorizon scene;
  scene.geometry = g;
  scene.jitter_us = 20.0;
  scene.noise_rate_hz = noise_hz;
  scene.seed = seed;
  return Stream{name, g, dur_us, generate_horizon(scene, beta, 0, dur_us)};
}

const std::vector<Stream>& streams() {
  static const std::vector<Stream> all = [] {
    std::vector<Stream> s;
    const auto d240 = events::kDavis240;
    s.push_back(make_stream("spin360", d240, 5000.0, 1, spin(10.0, 360.0), 250000));
    s.push_back(make_stream("spin1600", d240, 5000.0, 2, spin(-40.0, 1600.0), 150000));
    s.push_back(make_stream("spin-800", d240, 5000.0, 3, spin(95.0, -800.0), 200000));
    s.push_back(make_stream("creep30", d240, 8000.0, 4, spin(33.0, 30.0), 300000));
    // Vibration about a fixed angle: turning points, starved windows (line memory).
    s.push_back(make_stream(
        "vibrate", d240, 8000.0, 5,
        [](double t) { return (62.0 + 2.0 * std::sin(2.0 * units::kPi * 6.0 * t)) * kRadPerDeg; }, 300000));
    // Accelerating, reversing: a ramp up to −1200 °/s, then a swing back.
    s.push_back(make_stream(
        "ramp", d240, 5000.0, 6,
        [](double t) { return (-20.0 - 3000.0 * t * t + 400.0 * std::sin(9.0 * t)) * kRadPerDeg; }, 250000));
    // A slow creep that stops dead (rest at the end).
    s.push_back(make_stream(
        "stop", d240, 8000.0, 7, [](double t) { return (140.0 + 8.0 * std::min(t, 0.15)) * kRadPerDeg; }, 300000));
    Stream bad = make_stream("spin360_dirty", d240, 5000.0, 8, spin(-70.0, 360.0), 250000);
    corrupt(bad.events, d240, 400, 81);
    gap(bad.events, 120000, 190000);
    s.push_back(std::move(bad));
    Stream bad2 = make_stream(
        "ramp_dirty", d240, 20000.0, 9, [](double t) { return (5.0 + 900.0 * t - 1500.0 * t * t) * kRadPerDeg; },
        250000);
    corrupt(bad2.events, d240, 150, 91);
    s.push_back(std::move(bad2));
    // Very slow, little noise: a few events per tick (votes tracked one by one).
    s.push_back(make_stream("creep5", d240, 1000.0, 12, spin(-120.0, 5.0), 300000));
    s.push_back(make_stream("davis346", events::kDavis346, 10000.0, 10, spin(170.0, -500.0), 150000));
    s.push_back(make_stream("dvs128", events::kDvs128, 3000.0, 11, spin(-5.0, 700.0), 200000));
    return s;
  }();
  return all;
}

std::size_t stream_index(const char* name) {
  for (std::size_t i = 0; i < streams().size(); ++i) {
    if (std::strcmp(streams()[i].name, name) == 0) return i;
  }
  return 0;
}

// --- configurations -----------------------------------------------------------

struct Case {
  std::string label;
  EstimatorConfig config;
  std::size_t stream = 0;
  int packets_per_tick = 1;   ///< the tick's events split into this many packets
  bool jitter_ticks = false;  ///< tick times 1 ms ± up to 300 µs, with one 30 ms stall
  bool input = false;         ///< a commanded acceleration u_k on every tick
  bool reset_midway = false;  ///< reset() at the middle of the stream
};

/// The paper or refined configurations: one factor at a time around the
/// defaults, then seeded random combinations of the same factors.
std::vector<Case> cases(Mode mode) {
  std::vector<Case> out;
  const bool refined = mode == Mode::kRefined;
  const std::size_t n_streams = streams().size();
  auto add = [&](std::string label, const std::function<void(EstimatorConfig&)>& edit, std::size_t stream,
                 int packets = 1) {
    Case c;
    c.config.mode = mode;
    edit(c.config);
    c.label = std::move(label);
    c.stream = stream % n_streams;
    c.packets_per_tick = packets;
    out.push_back(std::move(c));
  };
  // The defaults on every stream (the geometry follows the stream).
  for (std::size_t s = 0; s < n_streams; ++s) {
    add(
        std::string("defaults/") + streams()[s].name, [](EstimatorConfig&) {}, s);
  }
  std::size_t rot = 0;  // streams taken in turn by the variations below
  auto next = [&] { return rot++; };
  // One case per value of one field, "field=value", on the streams in turn.
  auto sweep = [&]<class T, class F>(const char* name, F EstimatorConfig::*field, std::initializer_list<T> values) {
    for (T v : values)
      add(
          std::string(name) + "=" + std::to_string(v), [field, v](EstimatorConfig& c) { c.*field = v; }, next());
  };
  sweep("window_events", &EstimatorConfig::window_events, {1U, 8U, 40U, 160U, 300U, 640U, 1100U});
  sweep("window_us", &EstimatorConfig::window_us, {500, 1000, 10000});
  sweep("rho_bin_px", &EstimatorConfig::rho_bin_px, {2.0, 3.5, 8.0});
  sweep("theta_bin_deg", &EstimatorConfig::theta_bin_deg, {1.0, 2.5, 7.5, 12.0, 45.0});
  sweep("min_votes", &EstimatorConfig::min_votes, {1, 10, 25, 60, 90});
  add(
      "q,r", [](EstimatorConfig& c) { c.q_angle = 0.1, c.q_rate = 100.0, c.r_meas = 2.0; }, next());
  add(
      "q_angle=0", [](EstimatorConfig& c) { c.q_angle = 0.0; }, next());
  add(
      "max_dt", [](EstimatorConfig& c) { c.nominal_dt_us = 500, c.max_dt_us = 2000; }, next());
  for (int p : {2, 8}) {
    add(
        "packets=" + std::to_string(p), [](EstimatorConfig&) {}, next(), p);
  }
  // Few events per tick, long windows, low thresholds: ties between bins and
  // the one-by-one (tracked) votes decide the peak.
  const std::size_t creep5 = stream_index("creep5");
  for (int v : {3, 6, 12}) {
    for (std::size_t st : {creep5, stream_index("creep30")}) {
      add(
          "slow/min_votes=" + std::to_string(v) + "/" + streams()[st].name,
          [v](EstimatorConfig& c) { c.min_votes = v, c.window_us = 30000, c.window_events = 60; }, st);
    }
  }
  add(
      "slow/theta_bin_deg=1", [](EstimatorConfig& c) { c.min_votes = 4, c.window_us = 20000, c.theta_bin_deg = 1.0; },
      creep5);
  if (refined) {
    sweep("gate_deg", &EstimatorConfig::gate_deg, {5.0, 10.0, 45.0, 90.0});
    sweep("reacquire_ticks", &EstimatorConfig::reacquire_ticks, {1, 3, 100});
    sweep("latency_compensation_us", &EstimatorConfig::latency_compensation_us, {-500.0, 250.0, 3000.0});
    for (std::size_t s = 0; s < n_streams; ++s) {
      add(
          std::string("no_polarity/") + streams()[s].name,
          [](EstimatorConfig& c) { c.polarity_disambiguation = false; }, s);
      add(
          std::string("no_line_memory/") + streams()[s].name, [](EstimatorConfig& c) { c.line_memory = false; }, s);
      add(
          std::string("no_split_polarity/") + streams()[s].name,
          [](EstimatorConfig& c) { c.refine_split_polarity = false; }, s);
    }
    sweep("refine_inlier_px", &EstimatorConfig::refine_inlier_px, {1.0, 4.0});
    sweep("refine_candidate_fraction", &EstimatorConfig::refine_candidate_fraction, {0.1, 1.0});
    sweep("refine_min_inliers", &EstimatorConfig::refine_min_inliers, {3, 50});
    sweep("refine_offset_gain", &EstimatorConfig::refine_offset_gain, {0.0, 0.5});
    add(
        "polarity_tuning",
        [](EstimatorConfig& c) {
          c.polarity_min_rate_dps = 0.0, c.polarity_flip_threshold = 1.0, c.polarity_decay = 1.0;
        },
        next());
    add(
        "polarity_slow", [](EstimatorConfig& c) { c.polarity_min_rate_dps = 500.0, c.polarity_flip_threshold = 30.0; },
        next());
    add(
        "r_fit", [](EstimatorConfig& c) { c.r_meas_min = 1e-4, c.r_fit_scale = 1.0; }, next());
    add(
        "r_fit_slow", [](EstimatorConfig& c) { c.r_meas_min = 1e-3, c.r_fit_scale = 2.0; }, stream_index("creep30"));
    add(
        "r_fit_big", [](EstimatorConfig& c) { c.r_meas_min = 10.0, c.r_fit_scale = 100.0; }, next());
    sweep("line_band_px", &EstimatorConfig::line_band_px, {1.0, 8.0});
    sweep("line_memory_events", &EstimatorConfig::line_memory_events, {8U, 64U, 2000U});
    sweep("line_memory_us", &EstimatorConfig::line_memory_us, {5000, 200000});
    sweep("line_memory_below_inliers", &EstimatorConfig::line_memory_below_inliers, {40, 80});
    sweep("line_memory_after_misses", &EstimatorConfig::line_memory_after_misses, {1, 20});
    add(
        "no_fit_rate", [](EstimatorConfig& c) { c.line_memory_fit_rate = false; }, next());
    add(
        "rate_bound", [](EstimatorConfig& c) { c.rate_bound_us = 2000, c.rate_floor_dps = 0.1; }, next());
    add(
        "subthreshold", [](EstimatorConfig& c) { c.subthreshold_motion_px = 0.0, c.rate_floor_dps = 20.0; }, next());
  }
  // Seeded random combinations (one RNG per mode, so the lists are independent).
  std::mt19937_64 rng(refined ? 2024 : 2020);
  auto pick = [&](auto... v) {
    const double vals[] = {static_cast<double>(v)...};
    return vals[rng() % sizeof...(v)];
  };
  // At least 20 random combinations, 110 cases in all when the fixed list is shorter.
  const std::size_t target = std::max<std::size_t>(110, out.size() + 20);
  for (int i = 0; out.size() < target; ++i) {
    Case c;
    c.config.mode = mode;
    EstimatorConfig& k = c.config;
    k.window_events = static_cast<std::size_t>(pick(20, 80, 80, 120, 400));
    k.window_us = static_cast<std::int64_t>(pick(2000, 3000, 3000, 6000));
    k.rho_bin_px = pick(3.0, 5.0, 5.0, 6.0);
    k.theta_bin_deg = pick(2.0, 5.0, 5.0, 3.0, 9.0);
    k.min_votes = static_cast<int>(pick(15, 30, 40, 40, 55));
    if (refined) {
      k.gate_deg = pick(8.0, 15.0, 25.0, 40.0);
      k.reacquire_ticks = static_cast<int>(pick(5, 20, 50));
      k.latency_compensation_us = pick(0.0, 0.0, 238.5, 1000.0);
      k.polarity_disambiguation = rng() % 4 != 0;
      k.refine_split_polarity = rng() % 3 != 0;
      k.line_memory = rng() % 3 != 0;
      k.line_memory_fit_rate = rng() % 4 != 0;
      k.line_memory_after_misses = static_cast<int>(pick(1, 5, 10));
      k.refine_inlier_px = pick(1.5, 2.5, 3.5);
      k.refine_min_inliers = static_cast<int>(pick(10, 20, 30));
      k.line_memory_events = static_cast<std::size_t>(pick(64, 256, 512));
      k.r_meas_min = pick(1.0, 1.0, 0.05, 1e-3);
    }
    c.stream = rng() % n_streams;
    c.packets_per_tick = static_cast<int>(pick(1, 1, 3, 8));
    c.jitter_ticks = rng() % 3 == 0;
    c.input = rng() % 3 == 0;
    c.reset_midway = rng() % 6 == 0;
    c.label = "random/" + std::to_string(i);
    out.push_back(std::move(c));
  }
  // A few of the fixed cases also with jittered ticks, inputs and a reset.
  for (std::size_t i = 0; i < out.size(); i += 9) {
    out[i].jitter_ticks = true;
    out[i].input = i % 2 == 0;
    out[i].reset_midway = i % 4 == 0;
  }
  return out;
}

/// What the cases exercised (so the hash is known to cover each path).
struct Coverage {
  std::uint64_t ticks = 0, valid = 0, locked_invalid = 0, gated = 0, memory = 0, bounded = 0, fit_rate = 0;
  std::uint64_t flips = 0, dropped_sensor = 0, dropped_order = 0;
  std::uint64_t tracked = 0, reacquired = 0, ambiguous = 0, switches = 0;
};

/// Runs one case; returns its hash.
std::uint64_t run_case(const Case& c, Coverage& cov) {
  const Stream& s = streams()[c.stream];
  EstimatorConfig cfg = c.config;
  cfg.geometry = s.geometry;
  HorizonEstimator est(cfg);
  Hash h;
  std::mt19937_64 rng(c.stream * 7919 + static_cast<std::uint64_t>(c.packets_per_tick));
  const std::vector<events::Event>& evs = s.events;
  std::size_t i = 0;
  bool was_reset = false;
  std::int64_t t = 0;
  for (int k = 0; t < s.duration_us; ++k) {
    std::int64_t step = 1000;
    if (c.jitter_ticks) {
      step += static_cast<std::int64_t>(rng() % 601) - 300;
      if (k == 97) step = 30000;
    }
    t += step;
    // The events up to the tick time, in packets_per_tick packets (any sizes).
    std::size_t j = i;
    while (j < evs.size() && evs[j].t_us <= t) ++j;
    const std::size_t n = j - i;
    for (int q = 0; q < c.packets_per_tick; ++q) {
      const std::size_t lo = i + n * static_cast<std::size_t>(q) / static_cast<std::size_t>(c.packets_per_tick);
      const std::size_t hi = i + n * static_cast<std::size_t>(q + 1) / static_cast<std::size_t>(c.packets_per_tick);
      if (hi == lo) continue;
      events::EventPacket p;
      p.events = std::span<const events::Event>(evs.data() + lo, hi - lo);
      est.on_packet(p);
    }
    i = j;
    const double u = c.input ? 40.0 * std::sin(0.01 * k) : 0.0;
    const Estimate e = est.on_tick(t, u);
    hash_estimate(h, e, cfg.mode == Mode::kRefined && cfg.hold_line);
    cov.tracked += e.tracked ? 1 : 0;
    cov.reacquired += e.reacquired ? 1 : 0;
    cov.ambiguous += e.ambiguous ? 1 : 0;
    if (cfg.mode == Mode::kPaper) {
      // The paper's estimator has none of the refined outputs.
      EXPECT_FALSE(e.tracked || e.reacquired || e.ambiguous || e.line_switch || e.support != 0 ||
                   e.competitor_votes != 0 || e.candidates != 0 || e.line_switches != 0);
    }
    ++cov.ticks;
    cov.valid += e.meas_valid ? 1 : 0;
    cov.locked_invalid += e.locked && !e.meas_valid ? 1 : 0;
    cov.gated += e.gated ? 1 : 0;
    cov.memory += e.from_line_memory ? 1 : 0;
    cov.bounded += e.rate_bounded ? 1 : 0;
    cov.fit_rate += e.meas_rate_rad_s != 0.0 ? 1 : 0;
    if (c.reset_midway && !was_reset && t >= s.duration_us / 2) {
      h.add(est.side_flips());
      cov.flips += est.side_flips();
      est.reset();
      was_reset = true;
    }
  }
  h.add(est.dropped_out_of_sensor());
  h.add(est.dropped_out_of_order());
  h.add(est.dropped_events());
  h.add(est.side_flips());
  if (cfg.mode == Mode::kRefined && cfg.hold_line) h.add(est.line_switches());
  cov.flips += est.side_flips();
  cov.switches += est.line_switches();
  cov.dropped_sensor += est.dropped_out_of_sensor();
  cov.dropped_order += est.dropped_out_of_order();
  return h.value();
}

/// Hash over all cases of a mode (and each case's hash to HORIZON_HASH_DUMP).
std::uint64_t mode_hash(Mode mode, std::size_t& n_cases, Coverage& cov, bool hold_line = true) {
  std::vector<Case> list = cases(mode);
  for (Case& c : list) c.config.hold_line = hold_line;
  n_cases = list.size();
  Hash all;
  std::FILE* dump = nullptr;
  if (const char* path = std::getenv("HORIZON_HASH_DUMP"); path != nullptr) {
    dump = std::fopen(path, mode == Mode::kPaper ? "w" : "a");
    if (dump != nullptr && !hold_line) std::fputs("# without hold_line\n", dump);
  }
  // The Hough kernels taken in turn over the instruction sets this CPU has
  // (every set gives the same outputs, so the hash does not depend on the CPU).
  std::vector<HoughIsa> isas;
  for (HoughIsa isa : {HoughIsa::kBaseline, HoughIsa::kAvx2, HoughIsa::kAvx512}) {
    if (hough_isa_supported(isa)) isas.push_back(isa);
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    Case c = list[i];
    c.config.hough_isa = isas[i % isas.size()];
    const std::uint64_t v = run_case(c, cov);
    all.add(v);
    if (dump != nullptr) {
      std::fprintf(dump, "%s %016" PRIx64 " ticks=%llu isa=%s %s stream=%s packets=%d jitter=%d input=%d reset=%d\n",
                   mode == Mode::kPaper ? "paper" : "refined", v, static_cast<unsigned long long>(cov.ticks),
                   hough_isa_name(c.config.hough_isa), c.label.c_str(), streams()[c.stream].name, c.packets_per_tick,
                   c.jitter_ticks ? 1 : 0, c.input ? 1 : 0, c.reset_midway ? 1 : 0);
    }
  }
  if (dump != nullptr) std::fclose(dump);
  return all.value();
}

std::string hex(std::uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof b, "0x%016" PRIx64, v);
  return b;
}

// The recorded hashes. Paper mode is the paper's estimator: its hash must never
// change. The refined hash changes only with an intended change of the refined
// estimator, recorded here with the reason.
//
// Refined, hold_line off: the refined estimator before it held one line among
// many (issue 13); its hash was the one recorded when the harness came in until
// the dark side's baseline (the last entry below) changed it too.
// Refined (defaults): changed by the line holding (issue 13): once locked the
// measurement is the fit of the events in a band around the predicted line
// through its pivot instead of the gated Hough peak's fit, a lost line is
// re-acquired from the Hough candidates scored against the prediction, and
// the new outputs (tracked, support, ambiguity, switches) are hashed.
// Refined (defaults), again: a static edge crossing the band (issue 13's open
// acceptance): the events of the strongest other line in the gate are left
// out of the band's fit, the re-acquisition's consistency is the band's 4σ
// innovation gate and 10 px from the pivot (was ±gate_deg and 12 px), the pivot
// forgets 0.999 per line (was 0.995), the first acquisition takes only a line
// through the centre for 100 ticks and leaves a strong off-centre line's events
// out meanwhile, the refits see the events within 9 px of the prediction, the
// pivot is regularised towards the image centre (was the last centroid: a
// spoke's centroid is not where it turns), and competitor_votes / ambiguous
// come from the gated peak when it is not the tracked line (the tracked line:
// within one ρ bin of the prediction at an angle it took during window_us).
// Refined (both), again: the dark side takes a tick's polarity evidence only
// where the predicted rate and the filter's rate over a 20 ms baseline agree in
// sign, both at least polarity_min_rate_dps (at rest the one-tick rate is noise:
// a starved daemon flipped a confirmed side for a moment).
/// Every configuration of one mode run and hashed, and what the runs covered.
struct HashRun {
  std::size_t n = 0;  ///< configurations
  Coverage cov;
  std::uint64_t hash = 0;
};
HashRun hash_run(Mode mode, bool hold_line = true) {
  HashRun r;
  r.hash = mode_hash(mode, r.n, r.cov, hold_line);
  return r;
}

constexpr std::uint64_t kPaperHash = 0x9f6f72d2dc9bc360;
constexpr std::uint64_t kRefinedGatedPeakHash = 0x60101de3bebeeb31;
constexpr std::uint64_t kRefinedHash = 0x8fb877026bc6011b;

TEST(EstimatorHash, GIVEN_over_100_paper_configurations_WHEN_run_THEN_every_output_bit_is_as_recorded) {
  const auto [n, cov, h] = hash_run(Mode::kPaper);
  EXPECT_GE(n, 100U);
  EXPECT_GT(cov.valid, cov.ticks / 4);
  EXPECT_GT(cov.locked_invalid, cov.ticks / 20);
  EXPECT_GT(cov.dropped_sensor, 0U);
  EXPECT_GT(cov.dropped_order, 0U);
  EXPECT_EQ(hex(h), hex(kPaperHash)) << "paper-mode outputs changed over " << n << " configurations";
}

TEST(EstimatorHash, GIVEN_over_100_refined_configurations_WHEN_run_THEN_every_output_bit_is_as_recorded) {
  const auto [n, cov, h] = hash_run(Mode::kRefined);
  EXPECT_GE(n, 100U);
  // Every refined path is taken somewhere: gating, the line memory (with a rate
  // from the event times and with the bound), side flips, drops.
  EXPECT_GT(cov.valid, cov.ticks / 2);
  EXPECT_GT(cov.gated, cov.ticks / 2);
  EXPECT_GT(cov.memory, 500U);
  EXPECT_GT(cov.bounded, 500U);
  EXPECT_GT(cov.fit_rate, 100U);
  EXPECT_GT(cov.flips, 10U);
  EXPECT_GT(cov.dropped_sensor, 0U);
  EXPECT_GT(cov.dropped_order, 0U);
  std::printf(
      "refined: %llu ticks, %llu valid, %llu gated, %llu from the line memory, %llu rate-bounded, %llu fitted rates, "
      "%llu flips\n",
      static_cast<unsigned long long>(cov.ticks), static_cast<unsigned long long>(cov.valid),
      static_cast<unsigned long long>(cov.gated), static_cast<unsigned long long>(cov.memory),
      static_cast<unsigned long long>(cov.bounded), static_cast<unsigned long long>(cov.fit_rate),
      static_cast<unsigned long long>(cov.flips));
  EXPECT_GT(cov.tracked, cov.ticks / 2);
  EXPECT_GT(cov.reacquired, 20U);
  EXPECT_GT(cov.ambiguous, 0U);
  std::printf("refined: %llu tracked, %llu re-acquisitions, %llu ambiguous, %llu switches\n",
              static_cast<unsigned long long>(cov.tracked), static_cast<unsigned long long>(cov.reacquired),
              static_cast<unsigned long long>(cov.ambiguous), static_cast<unsigned long long>(cov.switches));
  EXPECT_EQ(hex(h), hex(kRefinedHash)) << "refined-mode outputs changed over " << n << " configurations";
}

TEST(EstimatorHash, GIVEN_the_refined_configurations_without_hold_line_WHEN_run_THEN_the_gated_peak_outputs_are_kept) {
  const auto [n, cov, h] = hash_run(Mode::kRefined, false);
  EXPECT_EQ(cov.tracked + cov.reacquired + cov.switches, 0U);
  EXPECT_EQ(hex(h), hex(kRefinedGatedPeakHash))
      << "the refined gated-peak path changed over " << n << " configurations";
}

}  // namespace
}  // namespace horizon::estimate
