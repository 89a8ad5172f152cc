// src/runtime/simulated_world.cpp — the sim layer stepped by the host clock.
#include "horizon/runtime/simulated_world.hpp"

#include <cmath>
#include <numbers>

#include "horizon/runtime/clock.hpp"
#include "horizon/units.hpp"

namespace horizon::runtime {

sim::ProfileSpec disk_profile_spec(const SceneSection& s) {
  sim::ProfileSpec p;
  p.offset_rad = s.offset_deg * units::kRadPerDeg;
  p.rate_rad_s = s.rate_dps * units::kRadPerDeg;
  p.ramp_s = s.ramp_s;
  p.step_rad = s.step_deg * units::kRadPerDeg;
  p.step_time_s = s.step_time_s;
  p.step_blend_s = 0.02;
  p.amplitude_rad = s.amplitude_deg * units::kRadPerDeg;
  p.freq_hz = s.freq_hz;
  if (s.profile == "static")
    p.kind = sim::ProfileKind::kStatic;
  else if (s.profile == "step")
    p.kind = sim::ProfileKind::kStep;
  else if (s.profile == "spin")
    p.kind = sim::ProfileKind::kSpin;
  else if (s.profile == "ramp")
    p.kind = sim::ProfileKind::kRamp;
  else
    p.kind = sim::ProfileKind::kSine;
  return p;
}

sim::PlantConfig plant_config(const DaemonConfig& c) {
  sim::PlantConfig p;
  p.inertia_kg_m2 = c.plant.inertia_kg_m2;
  p.arm_m = c.allocation.arm_m;
  p.motor_tau_s = c.plant.motor_tau_s;
  p.imbalance_torque_nm = c.plant.imbalance_torque_nm;
  p.viscous_friction_nm_s = c.plant.viscous_friction_nm_s;
  p.rotor[0] = c.thrust_map[0];
  p.rotor[1] = c.thrust_map[1];
  return p;
}

namespace {
sim::CameraConfig camera_config(const DaemonConfig& c) {
  sim::CameraConfig k;
  k.contrast_on = k.contrast_off = c.sim_camera.contrast;
  k.contrast_sigma = c.sim_camera.contrast_sigma;
  k.blur_sigma_px = c.sim_camera.blur_sigma_px;
  k.refractory_us = c.sim_camera.refractory_us;
  k.noise_rate_hz = c.sim_camera.noise_rate_hz;
  k.latency_us = c.sim_camera.latency_us;
  k.seed = c.sim_camera.seed;
  return k;
}

sim::TransportConfig transport_config(const DaemonConfig& c) {
  sim::TransportConfig t;
  t.early_packet_slices = c.sim_camera.early_packet_slices;
  t.transfer_bytes = static_cast<std::size_t>(c.sim_camera.transfer_bytes);
  t.usb_latency_us = c.sim_camera.usb_latency_us;
  return t;
}

sim::EncoderConfig encoder_config(std::uint64_t seed) {
  sim::EncoderConfig e;
  e.seed = seed;
  return e;
}
}  // namespace

SimulatedWorld::SimulatedWorld(const DaemonConfig& config)
    : disk_(disk_profile_spec(config.scene)),
      plant_(plant_config(config)),
      camera_(camera_config(config), config.scene.initial_body_deg * units::kRadPerDeg - disk_.at(0.0).angle_rad),
      transport_(transport_config(config)),
      body_encoder_(encoder_config(config.sim_camera.seed + 7)),
      disk_encoder_(encoder_config(config.sim_camera.seed + 11)) {
  buf_.reserve(1 << 15);
  plant_.set_kinematic(config.scene.initial_body_deg * units::kRadPerDeg, 0.0);
}

void SimulatedWorld::start(std::int64_t start_ns) {
  start_ns_ = start_ns;
  now_ns_ = start_ns;
  t_s_ = 0.0;
  body_encoder_.update(0.0, plant_.state().angle_rad);
  disk_encoder_.update(0.0, disk_.at(0.0).angle_rad);
}

void SimulatedWorld::advance(std::int64_t now_ns) {
  const double t1 = static_cast<double>(now_ns - start_ns_) * 1e-9;
  if (t1 <= t_s_ + 1e-6) return;  // the camera needs strictly increasing time
  now_ns_ = now_ns;
  // In pieces of at most 4 ms: a late wake (a starved host) simulates the time it missed
  // without the camera's events outgrowing buf_'s reservation (an allocation on the tick).
  constexpr double kMaxPieceS = 4e-3;
  while (t_s_ < t1) {
    const double tb = t1 - t_s_ > kMaxPieceS + 1e-6 ? t_s_ + kMaxPieceS : t1;  // no piece under 1 µs
    sim::step_plant(plant_, fc_, t_s_, tb);  // ≤ 100 µs sub-steps, the controller's output held
    t_s_ = tb;
    const sim::MotionSample d = disk_.at(tb);
    const sim::PlantState& s = plant_.state();
    buf_.clear();
    camera_.advance(tb, s.angle_rad - d.angle_rad, s.rate_rad_s - d.rate_rad_s, buf_);
    transport_.push(buf_);
    transport_.advance(static_cast<events::CameraTimeUs>(std::llround(tb * 1e6)));
    body_encoder_.update(tb, s.angle_rad);
    disk_encoder_.update(tb, d.angle_rad);
  }
}

bool SimulatedWorld::pop_ready(events::EventPacket& out) { return transport_.pop_ready(now_ns_ - start_ns_, out); }

void SimulatedWorld::command(const protocol::MotorCommand& cmd, std::int64_t now_ns) {
  fc_.command((now_ns - start_ns_) / 1000, cmd);
}

WorldTruth SimulatedWorld::truth() const noexcept {
  const sim::MotionSample d = disk_.at(t_s_);
  return {plant_.state().angle_rad, plant_.state().rate_rad_s, d.angle_rad, d.rate_rad_s};
}

EncoderReading SimulatedWorld::encoders() const noexcept {
  return {true, body_encoder_.angle_rad(), disk_encoder_.angle_rad()};
}

SimCamera::SimCamera(boost::asio::io_context& io, SimulatedWorld& world, const DaemonConfig& config, TraceRing& trace)
    : world_(world),
      trace_(trace),
      timer_(io, static_cast<std::int64_t>(std::llround(config.sim_camera.step_us * 1000.0))),
      decoder_(240, 180) {
  wire_.resize(1 << 18);
  decoded_.resize(1 << 16);
}

void SimCamera::start(PacketHandler on_packet, StateHandler on_state) {
  on_packet_ = std::move(on_packet);
  running_ = true;
  if (on_state) on_state(true, "simulated DAVIS240C (camera model + USB transport model)");
  timer_.start([this](std::int64_t, std::int64_t wake_ns, std::uint64_t) { on_step(wake_ns); });
}

void SimCamera::stop() {
  running_ = false;
  timer_.stop();
}

void SimCamera::on_step(std::int64_t wake_ns) {
  world_.advance(wake_ns);
  events::EventPacket p;
  while (world_.pop_ready(p)) {
    if (p.empty()) continue;
    // Device side (not traced): the events as DAVIS wire words.
    const std::size_t need = p.size() * 8 + 64;
    if (wire_.size() < need) wire_.resize(need);
    if (decoded_.size() < p.size() + 16) decoded_.resize(p.size() + 16);
    const auto enc = encoder_.encode(p.events, std::span<std::byte>(wire_.data(), wire_.size()));
    const std::span<const std::byte> bytes(wire_.data(), enc.bytes_written);
    // Host side: the transfer "lands" now.
    const std::int64_t arrival = monotonic_ns();
    const std::uint64_t id = next_id_++;
    if (tap_) tap_(arrival, bytes);
    std::size_t n = 0;
    {
      ScopedSpan span(trace_, Stage::kDecode, id);
      const auto r = decoder_.decode(bytes, std::span<events::Event>(decoded_.data(), decoded_.size()));
      n = r.events;
      span.set_payload(static_cast<std::int64_t>(n));
    }
    counters_.packets += 1;
    counters_.events += n;
    counters_.bytes += bytes.size();
    counters_.decode_violations = decoder_.counters().total_violations();
    if (n == 0) continue;
    events::EventPacket out{std::span<const events::Event>(decoded_.data(), n), arrival, id};
    if (on_packet_) on_packet_(out);
  }
}

void SimMotorSink::send(const protocol::MotorCommand& cmd, std::uint64_t) noexcept {
  ++counters_.commands;
  ++counters_.writes_completed;
  world_.command(cmd, monotonic_ns());
}

}  // namespace horizon::runtime
