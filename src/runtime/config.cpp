// src/runtime/config.cpp — TOML → DaemonConfig with key-naming errors.
#include "horizon/runtime/config.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace horizon::runtime {
namespace {

struct Ctx {
  std::string source;
  std::set<std::string> values;  // dotted keys read
  std::set<std::string> tables;  // dotted tables known
};

[[noreturn]] void fail(const Ctx& c, const std::string& key, const std::string& what, const toml::node* at = nullptr) {
  const std::string src = c.source.empty() ? "<defaults>" : c.source;
  const std::string where = at != nullptr ? fmt::format("{}:{}", src, at->source().begin.line) : src;
  throw ConfigError(key, fmt::format("config {}: key '{}': {}", where, key, what));
}

std::string join(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

class Section {
 public:
  Section(Ctx& c, const toml::table* t, std::string prefix) : c_(c), t_(t), prefix_(std::move(prefix)) {
    c_.tables.insert(prefix_);
  }
  Section sub(std::string_view name) {
    const std::string key = join(prefix_, name);
    const toml::table* child = nullptr;
    if (t_ != nullptr) {
      if (const toml::node* n = t_->get(name)) {
        child = n->as_table();
        if (child == nullptr) fail(c_, key, "expected a table", n);
      }
    }
    return Section(c_, child, key);
  }
  const toml::node* node(std::string_view name) {
    const std::string key = join(prefix_, name);
    c_.values.insert(key);
    return t_ == nullptr ? nullptr : t_->get(name);
  }
  void get(std::string_view name, double& out, double lo, double hi) {
    const toml::node* n = node(name);
    if (n == nullptr) return;
    const std::string key = join(prefix_, name);
    double v = 0;
    if (auto d = n->value_exact<double>()) {
      v = *d;
    } else if (auto i = n->value_exact<std::int64_t>()) {
      v = static_cast<double>(*i);
    } else {
      fail(c_, key, "expected a number", n);
    }
    if (!std::isfinite(v) || v < lo || v > hi)
      fail(c_, key, fmt::format("expected a finite number in [{:g}, {:g}], got {:g}", lo, hi, v), n);
    out = v;
  }
  template <class I>
  void get_int(std::string_view name, I& out, std::int64_t lo, std::int64_t hi) {
    const toml::node* n = node(name);
    if (n == nullptr) return;
    const std::string key = join(prefix_, name);
    auto i = n->value_exact<std::int64_t>();
    if (!i) fail(c_, key, "expected an integer", n);
    if (*i < lo || *i > hi) fail(c_, key, fmt::format("expected a whole number in [{}, {}], got {}", lo, hi, *i), n);
    out = static_cast<I>(*i);
  }
  void get(std::string_view name, bool& out) {
    const toml::node* n = node(name);
    if (n == nullptr) return;
    auto b = n->value_exact<bool>();
    if (!b) fail(c_, join(prefix_, name), "expected true or false", n);
    out = *b;
  }
  void get(std::string_view name, std::string& out) {
    const toml::node* n = node(name);
    if (n == nullptr) return;
    auto s = n->value_exact<std::string>();
    if (!s) fail(c_, join(prefix_, name), "expected a string", n);
    out = *s;
  }
  template <class E, std::size_t N>
  void get_enum(std::string_view name, E& out, const std::array<std::pair<std::string_view, E>, N>& choices) {
    std::string s;
    const toml::node* n = node(name);
    if (n == nullptr) return;
    c_.values.erase(join(prefix_, name));
    get(name, s);
    std::string names;
    for (const auto& [k, v] : choices) {
      if (k == s) {
        out = v;
        return;
      }
      names += names.empty() ? "" : ", ";
      names += k;
    }
    fail(c_, join(prefix_, name), fmt::format("'{}' is not one of: {}", s, names), n);
  }
  void get_quadratic(std::string_view name, control::QuadraticThrust& q) {
    const toml::node* n = node(name);
    if (n == nullptr) return;
    const std::string key = join(prefix_, name);
    const toml::array* a = n->as_array();
    if (a == nullptr || a->size() != 3) fail(c_, key, "expected [a, b, c] (thrust = a·d² + b·d + c [N])", n);
    double v[3];
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (auto d = e.value_exact<double>())
        v[i] = *d;
      else if (auto k = e.value_exact<std::int64_t>())
        v[i] = static_cast<double>(*k);
      else
        fail(c_, key, "expected three finite numbers", n);
    }
    for (double x : v)
      if (!std::isfinite(x)) fail(c_, key, "expected three finite numbers", n);
    q = {v[0], v[1], v[2]};
  }

 private:
  Ctx& c_;
  const toml::table* t_;
  std::string prefix_;
};

void check_unknown(const Ctx& c, const toml::table& t, const std::string& prefix) {
  for (const auto& [k, v] : t) {
    const std::string key = join(prefix, k.str());
    if (const toml::table* sub = v.as_table()) {
      if (c.tables.count(key) == 0) {
        if (c.values.count(key) != 0) fail(c, key, "expected a value, not a table", &v);
        fail(c, key, "unknown section", &v);
      }
      check_unknown(c, *sub, key);
    } else if (c.values.count(key) == 0) {
      fail(c, key, c.tables.count(key) != 0 ? "expected a table" : "unknown key", &v);
    }
  }
}

constexpr std::array<std::pair<std::string_view, Trigger>, 2> kTriggers{
    {{"tick", Trigger::kTick}, {"packet", Trigger::kPacket}}};
constexpr std::array<std::pair<std::string_view, CameraKind>, 3> kCameras{
    {{"sim", CameraKind::kSim}, {"davis", CameraKind::kDavis}, {"replay", CameraKind::kReplay}}};
constexpr std::array<std::pair<std::string_view, SinkKind>, 4> kSinks{
    {{"sim", SinkKind::kSim}, {"uart", SinkKind::kUart}, {"both", SinkKind::kBoth}, {"none", SinkKind::kNone}}};
constexpr std::array<std::pair<std::string_view, EncoderKind>, 3> kEncoders{
    {{"sim", EncoderKind::kSim}, {"amt22", EncoderKind::kAmt22}, {"none", EncoderKind::kNone}}};
constexpr std::array<std::pair<std::string_view, estimate::Mode>, 2> kModes{
    {{"paper", estimate::Mode::kPaper}, {"refined", estimate::Mode::kRefined}}};
constexpr std::array<std::pair<std::string_view, Preset>, 2> kPresets{
    {{"best", Preset::kBest}, {"paper", Preset::kPaper}}};
constexpr std::array<std::pair<std::string_view, estimate::PolarityConvention>, 2> kConventions{
    {{"on_brighter", estimate::PolarityConvention::kOnBrighter},
     {"on_darker", estimate::PolarityConvention::kOnDarker}}};

template <class E, std::size_t N>
std::string_view name_of(E v, const std::array<std::pair<std::string_view, E>, N>& choices) {
  for (const auto& [k, e] : choices)
    if (e == v) return k;
  return "?";
}

/// The preset: the caller's, else the text's top-level `preset` key, else best.
Preset read_preset(Ctx& c, const toml::table& root, std::optional<Preset> preset) {
  Section top(c, &root, "");
  Preset from_file = Preset::kBest;
  top.get_enum("preset", from_file, kPresets);
  return preset.value_or(from_file);
}

void read_all(Ctx& c, const toml::table* root, DaemonConfig& d) {
  Section top(c, root, "");
  {
    Section s = top.sub("daemon");
    s.get("duration_s", d.daemon.duration_s, 0.0, 1e7);
    s.get_enum("trigger", d.daemon.trigger, kTriggers);
    s.get("tick_hz", d.daemon.tick_hz, 10.0, 10000.0);
    s.get("packet_max_rate_hz", d.daemon.packet_max_rate_hz, 10.0, 20000.0);
    s.get("status_period_s", d.daemon.status_period_s, 0.0, 3600.0);
    s.get("arm_delay_s", d.daemon.arm_delay_s, 0.0, 60.0);
    s.get("arm", d.daemon.arm);
  }
  {
    Section s = top.sub("rt");
    s.get("enabled", d.rt.enabled);
    s.get_int("priority", d.rt.priority, 1, 99);
    s.get_int("cpu", d.rt.cpu, -1, 1023);
    s.get("mlockall", d.rt.mlockall);
  }
  {
    Section s = top.sub("trace");
    s.get("enabled", d.trace.enabled);
    s.get("file", d.trace.file);
    s.get_int("capacity", d.trace.capacity, 1024, std::int64_t{1} << 26);
  }
  {
    Section s = top.sub("camera");
    s.get_enum("kind", d.camera, kCameras);
    Section dv = s.sub("davis");
    dv.get_int("transfers", d.davis.transfers, 2, 128);
    dv.get_int("transfer_bytes", d.davis.transfer_bytes, 512, 32768);
    if (d.davis.transfer_bytes % 512 != 0)
      fail(c, "camera.davis.transfer_bytes", "must be a multiple of 512 (bulk wMaxPacketSize)");
    dv.get_int("early_packet_slices", d.davis.early_packet_slices, 1, 8000);
    dv.get("aps", d.davis.aps);
    dv.get("imu", d.davis.imu);
    dv.get("serial", d.davis.serial);
    dv.get("reconnect_period_s", d.davis.reconnect_period_s, 0.05, 60.0);
    Section rp = s.sub("replay");
    rp.get("file", d.replay.file);
    rp.get("speed", d.replay.speed, 0.01, 100.0);
    rp.get("loop", d.replay.loop);
    rp.get("batch_us", d.replay.batch_us, 10.0, 100000.0);
    Section sc = s.sub("sim");
    sc.get_int("seed", d.sim_camera.seed, 0, std::int64_t{1} << 62);
    sc.get("contrast", d.sim_camera.contrast, 0.01, 2.0);
    sc.get("contrast_sigma", d.sim_camera.contrast_sigma, 0.0, 1.0);
    sc.get("blur_sigma_px", d.sim_camera.blur_sigma_px, 0.1, 20.0);
    sc.get("refractory_us", d.sim_camera.refractory_us, 0.0, 100000.0);
    sc.get("noise_rate_hz", d.sim_camera.noise_rate_hz, 0.0, 1000.0);
    sc.get("latency_us", d.sim_camera.latency_us, 0.0, 100000.0);
    sc.get_int("early_packet_slices", d.sim_camera.early_packet_slices, 1, 8000);
    sc.get_int("transfer_bytes", d.sim_camera.transfer_bytes, 64, 1 << 20);
    sc.get("usb_latency_us", d.sim_camera.usb_latency_us, 0.0, 100000.0);
    sc.get("step_us", d.sim_camera.step_us, 20.0, 10000.0);
  }
  {
    Section s = top.sub("scene");
    s.get("profile", d.scene.profile);
    if (d.scene.profile != "static" && d.scene.profile != "step" && d.scene.profile != "spin" &&
        d.scene.profile != "ramp" && d.scene.profile != "sine")
      fail(c, "scene.profile", fmt::format("'{}' is not one of: static, step, spin, ramp, sine", d.scene.profile));
    s.get("offset_deg", d.scene.offset_deg, -3600.0, 3600.0);
    s.get("rate_dps", d.scene.rate_dps, -5000.0, 5000.0);
    s.get("ramp_s", d.scene.ramp_s, 0.001, 1e5);
    s.get("step_deg", d.scene.step_deg, -3600.0, 3600.0);
    s.get("step_time_s", d.scene.step_time_s, 0.0, 1e5);
    s.get("amplitude_deg", d.scene.amplitude_deg, 0.0, 3600.0);
    s.get("freq_hz", d.scene.freq_hz, 0.0, 100.0);
    s.get("initial_body_deg", d.scene.initial_body_deg, -180.0, 180.0);
  }
  {
    Section s = top.sub("plant");
    s.get("inertia_kg_m2", d.plant.inertia_kg_m2, 1e-6, 10.0);
    s.get("motor_tau_s", d.plant.motor_tau_s, 1e-4, 10.0);
    s.get("imbalance_torque_nm", d.plant.imbalance_torque_nm, -10.0, 10.0);
    s.get("viscous_friction_nm_s", d.plant.viscous_friction_nm_s, 0.0, 10.0);
  }
  {
    Section s = top.sub("estimator");
    auto& e = d.estimator;
    s.get_enum("mode", e.mode, kModes);
    s.get_int("window_events", e.window_events, 1, 100000);
    s.get_int("window_us", e.window_us, 1, 10'000'000);
    s.get("rho_bin_px", e.rho_bin_px, 0.1, 100.0);
    s.get("theta_bin_deg", e.theta_bin_deg, 0.1, 90.0);
    s.get_int("min_votes", e.min_votes, 1, 100000);
    s.get("q_angle", e.q_angle, 0.0, 1e9);
    s.get("q_rate", e.q_rate, 0.0, 1e12);
    s.get("r_meas", e.r_meas, 1e-9, 1e9);
    s.get("gate_deg", e.gate_deg, 0.0, 180.0);
    s.get("latency_compensation_us", e.latency_compensation_us, 0.0, 1e6);
    s.get("polarity_disambiguation", e.polarity_disambiguation);
    s.get_enum("polarity_convention", e.polarity_convention, kConventions);
    s.get("hold_line", e.hold_line);
  }
  {
    Section s = top.sub("control");
    auto& k = d.control;
    s.get("gains_from_inertia", k.gains_from_inertia);
    s.get("kp", k.kp, 0.0, 1000.0);
    s.get("kd", k.kd, 0.0, 1000.0);
    s.get("inertia_kg_m2", k.inertia_kg_m2, 1e-6, 10.0);
    s.get("tau_s", k.tau_s, 1e-4, 100.0);
    s.get("zeta", k.zeta, 0.0, 10.0);
    s.get("torque_limit_nm", k.torque_limit_nm, 0.0, 100.0);
    s.get("angle_des_deg", k.angle_des_deg, -180.0, 180.0);
    s.get("feedback", k.feedback);
    if (k.feedback != "vision" && k.feedback != "encoder")
      fail(c, "control.feedback", fmt::format("'{}' is not one of: vision, encoder", k.feedback));
    s.get("encoder_rate_cutoff_hz", k.encoder_rate_cutoff_hz, 1e-3, 1e6);
    s.get("kalman_input", k.kalman_input);
  }
  {
    Section s = top.sub("allocation");
    auto& a = d.allocation;
    s.get("arm_m", a.arm_m, 1e-3, 10.0);
    s.get("base_thrust_n", a.base_thrust_n, 0.0, 1000.0);
    s.get("min_thrust_n", a.min_thrust_n, 0.0, 1000.0);
    s.get("max_thrust_n", a.max_thrust_n, 0.0, 1000.0);
  }
  {
    Section s = top.sub("thrust_map");
    s.get_quadratic("rotor0", d.thrust_map[0]);
    s.get_quadratic("rotor1", d.thrust_map[1]);
  }
  {
    Section s = top.sub("motors");
    s.get_enum("sink", d.motors, kSinks);
  }
  {
    Section s = top.sub("uart");
    s.get("device", d.uart.device);
    s.get_int("baud", d.uart.baud, 9600, 12'000'000);
    s.get_int("queue_frames", d.uart.queue_frames, 1, 1024);
    s.get("reopen_min_s", d.uart.reopen_min_s, 0.001, 60.0);
    s.get("reopen_max_s", d.uart.reopen_max_s, 0.001, 600.0);
  }
  {
    Section s = top.sub("encoder");
    auto& e = d.encoder;
    s.get_enum("kind", e.kind, kEncoders);
    s.get("body_device", e.body_device);
    s.get("disk_device", e.disk_device);
    s.get_int("speed_hz", e.speed_hz, 1000, 2'000'000);
    s.get_int("resolution_bits", e.resolution_bits, 12, 14);
    if (e.resolution_bits != 12 && e.resolution_bits != 14) fail(c, "encoder.resolution_bits", "must be 12 or 14");
    s.get("body_zero_deg", e.body_zero_deg, -360.0, 360.0);
    s.get("disk_zero_deg", e.disk_zero_deg, -360.0, 360.0);
    s.get("helper_thread", e.helper_thread);
    s.get_int("max_missed_reads", e.max_missed_reads, 0, 1'000'000);
    s.get_int("stuck_reads", e.stuck_reads, 0, 100'000'000);
    s.get("reopen_s", e.reopen_s, 0.001, 60.0);
  }
}

}  // namespace

std::string_view to_string(Trigger t) noexcept { return name_of(t, kTriggers); }
std::string_view to_string(CameraKind k) noexcept { return name_of(k, kCameras); }
std::string_view to_string(SinkKind k) noexcept { return name_of(k, kSinks); }
std::string_view to_string(EncoderKind k) noexcept { return name_of(k, kEncoders); }
std::string_view to_string(Preset p) noexcept { return name_of(p, kPresets); }

void apply_preset(DaemonConfig& d, Preset p) {
  d.preset = p;
  const bool paper = p == Preset::kPaper;
  d.estimator.mode = paper ? estimate::Mode::kPaper : estimate::Mode::kRefined;
  d.daemon.trigger = paper ? Trigger::kTick : Trigger::kPacket;
  // The DAVIS driver: libcaer's defaults of the paper's era (8 KiB transfers,
  // 1 ms early-packet timeout) or horizon's low-latency settings (docs/davis-driver.md).
  d.davis.transfer_bytes = paper ? 8192 : 4096;
  d.davis.early_packet_slices = paper ? 8 : 1;
}

std::string describe_preset(const DaemonConfig& d) {
  return fmt::format("preset {}: {} estimator, {} trigger", to_string(d.preset), name_of(d.estimator.mode, kModes),
                     to_string(d.daemon.trigger));
}

DaemonConfig parse_config(std::string_view text, const std::string& source, std::optional<Preset> preset) {
  Ctx c;
  c.source = source;
  toml::table doc;
  try {
    doc = toml::parse(text, std::string_view(source));
  } catch (const toml::parse_error& e) {
    const auto& r = e.source();
    throw ConfigError("", fmt::format("config {}:{}:{}: TOML syntax error: {}", source, r.begin.line, r.begin.column,
                                      e.description()));
  }
  DaemonConfig d;
  apply_preset(d, read_preset(c, doc, preset));
  d.source = source;
  read_all(c, &doc, d);
  check_unknown(c, doc, "");
  validate_config(d);
  return d;
}

std::string read_config_text(const std::filesystem::path& path) {
  const auto fail_file = [&path](const std::string& what) {
    throw ConfigError("", fmt::format("config {}: {}", path.string(), what));
  };
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) fail_file("no such file");
  if (std::filesystem::is_directory(st)) fail_file("is a directory, not a config file");
  if (!std::filesystem::is_regular_file(st)) fail_file("not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_file(fmt::format("cannot open for reading ({})", std::strerror(errno)));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail_file("read error");
  return ss.str();
}

DaemonConfig load_config(const std::filesystem::path& path, std::optional<Preset> preset) {
  return parse_config(read_config_text(path), path.string(), preset);
}

void validate_config(const DaemonConfig& d) {
  Ctx c;
  c.source = d.source;
  if (d.allocation.min_thrust_n > d.allocation.base_thrust_n || d.allocation.base_thrust_n > d.allocation.max_thrust_n)
    fail(c, "allocation.base_thrust_n", "needs min_thrust_n ≤ base_thrust_n ≤ max_thrust_n");
  for (int r = 0; r < 2; ++r) {
    try {
      control::ThrustMap m(d.thrust_map[static_cast<std::size_t>(r)]);
      (void)m;
    } catch (const std::exception& e) {
      fail(c, fmt::format("thrust_map.rotor{}", r), e.what());
    }
  }
  if (d.uart.reopen_min_s > d.uart.reopen_max_s) fail(c, "uart.reopen_min_s", "must be ≤ uart.reopen_max_s");
  if (d.camera == CameraKind::kReplay) {
    if (d.replay.file.empty()) fail(c, "camera.replay.file", "camera.kind = \"replay\" needs a recording file");
    if (!std::filesystem::exists(d.replay.file))
      fail(c, "camera.replay.file", fmt::format("file '{}' does not exist", d.replay.file));
  }
  if ((d.motors == SinkKind::kSim || d.motors == SinkKind::kBoth) && d.camera != CameraKind::kSim)
    fail(c, "motors.sink", "the simulated plant needs camera.kind = \"sim\"");
  if (d.encoder.kind == EncoderKind::kSim && d.camera != CameraKind::kSim)
    fail(c, "encoder.kind", "the simulated encoder needs camera.kind = \"sim\" (use \"amt22\" or \"none\")");
  if (d.control.feedback == "encoder" && d.encoder.kind == EncoderKind::kNone)
    fail(c, "control.feedback", "encoder feedback needs an encoder (encoder.kind)");
  if (d.daemon.packet_max_rate_hz < d.daemon.tick_hz && d.daemon.trigger == Trigger::kPacket)
    fail(c, "daemon.packet_max_rate_hz", "must be ≥ daemon.tick_hz in packet trigger mode");
}

std::string to_toml(const DaemonConfig& d) {
  std::string o;
  const auto b = [](bool v) { return v ? "true" : "false"; };
  const auto q = [](const std::string& s) {  // a TOML basic string: control characters escaped too
    std::string r = "\"";
    for (char ch : s) {
      const auto u = static_cast<unsigned char>(ch);
      if (ch == '"' || ch == '\\') {
        r += '\\';
        r += ch;
      } else if (u < 0x20 || u == 0x7F) {
        r += fmt::format("\\u{:04X}", static_cast<unsigned>(u));
      } else {
        r += ch;
      }
    }
    return r + "\"";
  };
  o += fmt::format("# effective horizon daemon configuration (source: {})\n",
                   d.source.empty() ? "built-in defaults" : d.source);
  o += fmt::format("# {}\n", describe_preset(d));
  o += fmt::format("preset = \"{}\"\n\n", to_string(d.preset));
  o += fmt::format(
      "[daemon]\nduration_s = {}\ntrigger = \"{}\"\ntick_hz = {}\npacket_max_rate_hz = {}\nstatus_period_s = "
      "{}\narm_delay_s = {}\narm = {}\n\n",
      d.daemon.duration_s, to_string(d.daemon.trigger), d.daemon.tick_hz, d.daemon.packet_max_rate_hz,
      d.daemon.status_period_s, d.daemon.arm_delay_s, b(d.daemon.arm));
  o += fmt::format("[rt]\nenabled = {}\npriority = {}\ncpu = {}\nmlockall = {}\n\n", b(d.rt.enabled), d.rt.priority,
                   d.rt.cpu, b(d.rt.mlockall));
  o += fmt::format("[trace]\nenabled = {}\nfile = {}\ncapacity = {}\n\n", b(d.trace.enabled), q(d.trace.file),
                   d.trace.capacity);
  o += fmt::format("[camera]\nkind = \"{}\"\n\n", to_string(d.camera));
  o += fmt::format(
      "[camera.davis]\ntransfers = {}\ntransfer_bytes = {}\nearly_packet_slices = {}\naps = {}\nimu = {}\nserial = "
      "{}\nreconnect_period_s = {}\n\n",
      d.davis.transfers, d.davis.transfer_bytes, d.davis.early_packet_slices, b(d.davis.aps), b(d.davis.imu),
      q(d.davis.serial), d.davis.reconnect_period_s);
  o += fmt::format("[camera.replay]\nfile = {}\nspeed = {}\nloop = {}\nbatch_us = {}\n\n", q(d.replay.file),
                   d.replay.speed, b(d.replay.loop), d.replay.batch_us);
  const auto& s = d.sim_camera;
  o += fmt::format(
      "[camera.sim]\nseed = {}\ncontrast = {}\ncontrast_sigma = {}\nblur_sigma_px = {}\nrefractory_us = "
      "{}\nnoise_rate_hz = {}\nlatency_us = {}\nearly_packet_slices = {}\ntransfer_bytes = {}\nusb_latency_us = "
      "{}\nstep_us = {}\n\n",
      s.seed, s.contrast, s.contrast_sigma, s.blur_sigma_px, s.refractory_us, s.noise_rate_hz, s.latency_us,
      s.early_packet_slices, s.transfer_bytes, s.usb_latency_us, s.step_us);
  const auto& sc = d.scene;
  o += fmt::format(
      "[scene]\nprofile = {}\noffset_deg = {}\nrate_dps = {}\nramp_s = {}\nstep_deg = {}\nstep_time_s = "
      "{}\namplitude_deg = {}\nfreq_hz = {}\ninitial_body_deg = {}\n\n",
      q(sc.profile), sc.offset_deg, sc.rate_dps, sc.ramp_s, sc.step_deg, sc.step_time_s, sc.amplitude_deg, sc.freq_hz,
      sc.initial_body_deg);
  o += fmt::format(
      "[plant]\ninertia_kg_m2 = {}\nmotor_tau_s = {}\nimbalance_torque_nm = {}\nviscous_friction_nm_s = {}\n\n",
      d.plant.inertia_kg_m2, d.plant.motor_tau_s, d.plant.imbalance_torque_nm, d.plant.viscous_friction_nm_s);
  const auto& e = d.estimator;
  o += fmt::format(
      "[estimator]\nmode = \"{}\"\nwindow_events = {}\nwindow_us = {}\nrho_bin_px = {}\ntheta_bin_deg = {}\nmin_votes "
      "= {}\nq_angle = {}\nq_rate = {}\nr_meas = {}\ngate_deg = {}\nlatency_compensation_us = "
      "{}\npolarity_disambiguation = {}\npolarity_convention = \"{}\"\nhold_line = {}\n\n",
      name_of(e.mode, kModes), e.window_events, e.window_us, e.rho_bin_px, e.theta_bin_deg, e.min_votes, e.q_angle,
      e.q_rate, e.r_meas, e.gate_deg, e.latency_compensation_us, b(e.polarity_disambiguation),
      name_of(e.polarity_convention, kConventions), b(e.hold_line));
  const auto& k = d.control;
  o += fmt::format(
      "[control]\ngains_from_inertia = {}\nkp = {}\nkd = {}\ninertia_kg_m2 = {}\ntau_s = {}\nzeta = "
      "{}\ntorque_limit_nm = {}\nangle_des_deg = {}\nfeedback = {}\nencoder_rate_cutoff_hz = {}\nkalman_input = {}\n\n",
      b(k.gains_from_inertia), k.kp, k.kd, k.inertia_kg_m2, k.tau_s, k.zeta, k.torque_limit_nm, k.angle_des_deg,
      q(k.feedback), k.encoder_rate_cutoff_hz, b(k.kalman_input));
  o +=
      fmt::format("[allocation]\narm_m = {}\nbase_thrust_n = {}\nmin_thrust_n = {}\nmax_thrust_n = {}\n\n",
                  d.allocation.arm_m, d.allocation.base_thrust_n, d.allocation.min_thrust_n, d.allocation.max_thrust_n);
  o += fmt::format("[thrust_map]\nrotor0 = [{}, {}, {}]\nrotor1 = [{}, {}, {}]\n\n", d.thrust_map[0].a,
                   d.thrust_map[0].b, d.thrust_map[0].c, d.thrust_map[1].a, d.thrust_map[1].b, d.thrust_map[1].c);
  o += fmt::format("[motors]\nsink = \"{}\"\n\n", to_string(d.motors));
  o += fmt::format("[uart]\ndevice = {}\nbaud = {}\nqueue_frames = {}\nreopen_min_s = {}\nreopen_max_s = {}\n\n",
                   q(d.uart.device), d.uart.baud, d.uart.queue_frames, d.uart.reopen_min_s, d.uart.reopen_max_s);
  const auto& en = d.encoder;
  o += fmt::format(
      "[encoder]\nkind = \"{}\"\nbody_device = {}\ndisk_device = {}\nspeed_hz = {}\nresolution_bits = "
      "{}\nbody_zero_deg = {}\ndisk_zero_deg = {}\nhelper_thread = {}\nmax_missed_reads = {}\nstuck_reads = "
      "{}\nreopen_s = {}\n",
      to_string(en.kind), q(en.body_device), q(en.disk_device), en.speed_hz, en.resolution_bits, en.body_zero_deg,
      en.disk_zero_deg, b(en.helper_thread), en.max_missed_reads, en.stuck_reads, en.reopen_s);
  return o;
}

}  // namespace horizon::runtime
