// src/runtime/sim_loop.cpp — the virtual-time closed-loop / estimation-only runner.
#include "horizon/runtime/sim_loop.hpp"

#include "horizon/sim/firmware_flight_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include "horizon/units.hpp"

namespace horizon::runtime {
namespace {
sim::CameraConfig seeded(sim::CameraConfig c, std::uint64_t seed) {
  c.seed = c.seed * 0x9E3779B97F4A7C15ULL + seed;
  return c;
}
sim::EncoderConfig seeded(sim::EncoderConfig c, std::uint64_t seed, std::uint64_t which) {
  c.seed = (c.seed + which) * 0xBF58476D1CE4E5B9ULL + seed;
  return c;
}
sim::TransportConfig with_delay(sim::TransportConfig t, double extra_us) {
  t.extra_delay_us += extra_us;
  return t;
}
sim::PlantConfig plant_for(const SimLoopConfig& c) {
  sim::PlantConfig p = c.plant;
  p.arm_m = c.allocation.arm_m;  // one arm length for plant and allocation
  p.seed = p.seed * 0x94D049BB133111EBULL + c.seed;
  return p;
}
double initial_alpha(const SimLoopConfig& c, const sim::MotionProfile& profile) {
  const double p0 = profile.at(0.0).angle_rad;
  return c.loop == SimLoopKind::kEstimate ? p0 : c.initial_body_rad - p0;
}
const SimLoopConfig& validated(const SimLoopConfig& c) {
  if (!(c.duration_s > 0.0)) throw std::invalid_argument("sim: duration_s must be > 0");
  if (!(c.tick_hz > 0.0)) throw std::invalid_argument("sim: tick_hz must be > 0");
  if (!(c.world_step_s > 0.0) || c.world_step_s > 1.0 / c.tick_hz) {
    throw std::invalid_argument("sim: world_step_s must be in (0, 1/tick_hz]");
  }
  if (!(c.speed_bin_dps > 0.0)) throw std::invalid_argument("sim: speed_bin_dps must be > 0");
  if (!(c.extra_delay_us >= 0.0)) throw std::invalid_argument("sim: extra_delay_us must be >= 0");
  if (!(c.encoder_rate_cutoff_hz > 0.0)) throw std::invalid_argument("sim: encoder_rate_cutoff_hz must be > 0");
  control::validate_allocation(c.allocation);
  return c;
}

}  // namespace

namespace {
std::unique_ptr<sim::FlightControllerModel> make_flight_controller(const SimLoopConfig& c) {
  if (c.firmware_in_loop) {
    sim::FirmwareFlightControllerConfig f;
    f.uart_delay_us = c.flight_controller.uart_delay_us;
    return std::make_unique<sim::FirmwareFlightController>(f);
  }
  return std::make_unique<sim::DelayedFlightController>(c.flight_controller);
}
}  // namespace

control::ControlStepConfig control_step_config(const SimLoopConfig& c) {
  control::ControlStepConfig s;
  s.pd = c.pd;
  s.allocation = c.allocation;
  s.rotor = {c.plant.rotor[0], c.plant.rotor[1]};
  s.feedback = c.feedback == SimFeedback::kEncoder ? control::Feedback::kEncoder : control::Feedback::kVision;
  s.encoder_rate_cutoff_hz = c.encoder_rate_cutoff_hz;
  s.reference_rate_feedforward = c.reference_rate_feedforward;
  s.kalman_input = c.kalman_input;
  s.inertia_kg_m2 = c.plant.inertia_kg_m2;
  return s;
}

SimLoop::SimLoop(SimLoopConfig config, std::unique_ptr<sim::FlightControllerModel> fc)
    : config_(validated(std::move(config))),
      profile_(config_.recorded_profile ? *config_.recorded_profile : sim::MotionProfile(config_.profile)),
      reference_(config_.reference),
      plant_(plant_for(config_)),
      camera_(seeded(config_.camera, config_.seed), initial_alpha(config_, profile_)),
      transport_(with_delay(config_.transport, config_.extra_delay_us)),
      body_encoder_(seeded(config_.encoder, config_.seed, 1)),
      disk_encoder_(seeded(config_.encoder, config_.seed, 2)),
      fc_(fc ? std::move(fc) : make_flight_controller(config_)),
      estimator_(config_.estimator),
      control_(control_step_config(config_)) {}

SimLoop::~SimLoop() = default;

SimSummary SimLoop::run(const TickCallback& on_tick, const ProgressCallback& progress) {
  const SimLoopConfig& c = config_;
  const bool closed = c.loop == SimLoopKind::kClosed;
  const double period_deg = c.estimator.mode == estimate::Mode::kPaper ? 180.0 : 360.0;
  const auto ticks_total = static_cast<std::int64_t>(std::llround(c.duration_s * c.tick_hz));
  const int sub = std::max(1, static_cast<int>(std::lround(1.0 / (c.tick_hz * c.world_step_s))));
  const double tick_s = 1.0 / c.tick_hz;
  const double h = tick_s / sub;

  // World state at t = 0.
  if (closed) {
    plant_.set_kinematic(c.initial_body_rad, 0.0);
    // Start at hover thrust so the run does not begin with a spin-up transient.
    sim::PlantState s = plant_.state();
    s.thrust_n[0] = s.thrust_n[1] = c.allocation.base_thrust_n;
    plant_.set_state(s);
    fc_->command(-1'000'000, control_.hover().command);
  } else {
    const sim::MotionSample m = profile_.at(0.0);
    plant_.set_kinematic(m.angle_rad, m.rate_rad_s);
  }

  std::vector<events::Event> buf;
  buf.reserve(1 << 14);
  SimSummary sum;
  std::vector<double> bin_sq;
  std::vector<std::size_t> bin_n;
  double sq = 0.0, track_sq = 0.0;
  std::size_t valid = 0, locked = 0;
  double last_outside_s = -1.0;
  bool step_ref = c.reference.kind == sim::ProfileKind::kStep;
  // What the controller did and read at its last control step (held in between when
  // control_per_packet is set; the encoder is then read only at control steps, so its
  // rate is the low-passed finite difference between those reads, not between ticks).
  double torque = 0.0;
  double duty[2] = {0.0, 0.0};
  double fb_angle_held = 0.0;
  std::uint64_t delivered = 0;

  for (std::int64_t k = 1; k <= ticks_total; ++k) {
    const double t0 = static_cast<double>(k - 1) * tick_s;
    double rel = 0.0, rel_rate = 0.0;
    // ---- world: plant (and FC output) in sub-steps
    for (int i = 1; i <= sub; ++i) {
      const double ta = t0 + (i - 1) * h;
      const double tb = t0 + i * h;
      double body = 0.0, body_rate = 0.0, disk = 0.0, disk_rate = 0.0;
      if (closed) {
        const protocol::MotorCommand out = fc_->output(static_cast<std::int64_t>(std::llround(ta * 1e6)));
        plant_.step(h, out.duty[0], out.duty[1], out.armed);
        body = plant_.state().angle_rad;
        body_rate = plant_.state().rate_rad_s;
        const sim::MotionSample d = profile_.at(tb);
        disk = d.angle_rad;
        disk_rate = d.rate_rad_s;
      } else {
        const sim::MotionSample m = profile_.at(tb);
        plant_.set_kinematic(m.angle_rad, m.rate_rad_s);
        body = m.angle_rad;
        body_rate = m.rate_rad_s;
      }
      (void)ta;
      rel = body - disk;
      rel_rate = body_rate - disk_rate;
    }
    // One camera call per tick: the camera interpolates the (smooth) relative
    // roll with a cubic Hermite and sub-steps by edge motion itself, so slow
    // motion costs one band scan per tick. The transport commits at exact
    // deadline / fill times, so feeding it per tick changes no arrival time.
    camera_.advance(static_cast<double>(k) * tick_s, rel, rel_rate, buf);
    transport_.push(buf);
    buf.clear();
    transport_.advance(static_cast<events::CameraTimeUs>(std::llround(static_cast<double>(k) * tick_s * 1e6)));
    const double t = static_cast<double>(k) * tick_s;
    const auto t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
    const double body = plant_.state().angle_rad;
    const double body_rate = plant_.state().rate_rad_s;
    const sim::MotionSample disk = closed ? profile_.at(t) : sim::MotionSample{};
    const double alpha = body - disk.angle_rad;
    const double alpha_rate = body_rate - disk.rate_rad_s;

    // ---- encoders (relative roll)
    body_encoder_.update(t, body);
    disk_encoder_.update(t, disk.angle_rad);
    const double enc = body_encoder_.angle_rad() - disk_encoder_.angle_rad();

    // ---- host: packets that have arrived, then the estimator tick
    events::EventPacket pkt;
    bool got_packet = false;
    while (transport_.pop_ready(t_us * 1000, pkt)) {
      if (packet_observer_) packet_observer_(pkt);
      estimator_.on_packet(pkt);
      delivered += pkt.size();
      ++sum.packets;
      got_packet = true;
    }
    const double u = closed ? control_.kalman_input_rad_s2() : 0.0;
    const estimate::Estimate est = estimator_.on_tick(t_us, u);

    // ---- control
    const sim::MotionSample ref = reference_.at(t);
    const bool control_step = !c.control_per_packet || got_packet;
    if (!closed) {  // closed loops set it in their control step
      fb_angle_held = c.feedback == SimFeedback::kEncoder ? enc : est.angle_rad;
    }
    if (closed && control_step) {
      control::ControlInput in;
      in.t_us = t_us;
      in.angle_des_rad = ref.angle_rad;
      in.rate_des_rad_s = ref.rate_rad_s;
      in.vision_angle_rad = est.angle_rad;
      in.vision_rate_rad_s = est.rate_rad_s;
      in.vision_locked = est.locked;
      in.have_encoder = true;  // read now (every tick, or only at this control step)
      in.encoder_rel_rad = enc;
      const control::ControlCommand cmd = control_.step(in);
      fb_angle_held = cmd.feedback_angle_rad;
      torque = cmd.torque_nm;
      duty[0] = cmd.duties.duty[0];
      duty[1] = cmd.duties.duty[1];
      fc_->command(t_us, cmd.command);
      if (control_observer_) control_observer_(in, cmd);
    }

    // ---- record and score
    TickRecord r;
    r.t_us = t_us;
    r.est_angle_deg = est.angle_rad * units::kDegPerRad;
    r.est_rate_dps = est.rate_rad_s * units::kDegPerRad;
    r.meas_valid = est.meas_valid;
    r.locked = est.locked;
    r.votes = est.votes;
    r.window_size = est.window_size;
    r.true_angle_deg = alpha * units::kDegPerRad;
    r.true_rate_dps = alpha_rate * units::kDegPerRad;
    r.error_deg = units::wrap(r.est_angle_deg - r.true_angle_deg, period_deg);
    r.angle_des_deg = ref.angle_rad * units::kDegPerRad;
    r.torque_nm = torque;
    r.duty0 = duty[0];
    r.duty1 = duty[1];
    r.encoder_angle_deg = enc * units::kDegPerRad;
    r.feedback_angle_deg = fb_angle_held * units::kDegPerRad;
    r.events = delivered;
    r.ambiguous = est.ambiguous;
    r.line_switch = est.line_switch;
    r.line_switches = est.line_switches;
    if (on_tick) on_tick(r);

    const double track_err = r.true_angle_deg - r.angle_des_deg;
    if (std::abs(track_err) > c.settle_band_deg) last_outside_s = t;
    if (t >= c.warmup_s) {
      ++sum.ticks;
      valid += r.meas_valid ? 1 : 0;
      locked += r.locked ? 1 : 0;
      sq += r.error_deg * r.error_deg;
      track_sq += track_err * track_err;
      sum.max_abs_error_deg = std::max(sum.max_abs_error_deg, std::abs(r.error_deg));
      const auto bin = static_cast<std::size_t>(std::abs(r.true_rate_dps) / c.speed_bin_dps);
      if (bin >= bin_sq.size()) {
        bin_sq.resize(bin + 1, 0.0);
        bin_n.resize(bin + 1, 0);
      }
      bin_sq[bin] += r.error_deg * r.error_deg;
      ++bin_n[bin];
    }
    sum.final_error_deg = track_err;
    if (progress && k % 100 == 0) progress(t, c.duration_s);
  }

  if (sum.ticks > 0) {
    const auto n = static_cast<double>(sum.ticks);
    sum.valid_fraction = static_cast<double>(valid) / n;
    sum.locked_fraction = static_cast<double>(locked) / n;
    sum.rmse_deg = std::sqrt(sq / n);
    sum.tracking_rmse_deg = std::sqrt(track_sq / n);
  }
  for (std::size_t b = 0; b < bin_n.size(); ++b) {
    if (bin_n[b] == 0) continue;
    sum.rmse_by_speed.push_back(SpeedBinStats{(static_cast<double>(b) + 0.5) * c.speed_bin_dps,
                                              std::sqrt(bin_sq[b] / static_cast<double>(bin_n[b])), bin_n[b]});
  }
  if (step_ref && closed) {
    sum.settling_time_s =
        last_outside_s < c.duration_s - tick_s * 0.5 ? std::max(0.0, last_outside_s - c.reference.step_time_s) : -1.0;
  }
  sum.events = camera_.stats().edge_events + camera_.stats().noise_events;
  sum.line_switches = estimator_.line_switches();
  sum.side_flips = estimator_.side_flips();
  return sum;
}

}  // namespace horizon::runtime
