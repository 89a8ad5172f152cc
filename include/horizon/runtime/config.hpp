// horizon/runtime/config.hpp — every daemon parameter, loaded from TOML.
//
// DaemonConfig holds devices, estimator, control, thrust maps, limits, trigger,
// trace and real-time settings. load_config() reads a TOML file (toml++) and
// fails fast with a ConfigError naming the file and the dotted key for unknown
// keys, wrong types and out-of-range values. Defaults are the simulated closed
// loop (tools/horizon-sim.toml) on the `best` preset; a preset (Preset, below)
// sets the estimator mode, the trigger and the DAVIS driver before the file's
// keys apply. to_toml() prints the effective config (`horizon run
// --print-config`). Start-up only: allocates, throws.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "horizon/control/attitude_pd.hpp"
#include "horizon/control/thrust_allocation.hpp"
#include "horizon/control/thrust_map.hpp"
#include "horizon/error.hpp"
#include "horizon/estimate/horizon_estimator.hpp"

namespace horizon::runtime {

/// A configuration problem; what() names the file and key. An InputError
/// (exit code 2): the config is a file horizon reads (docs/conventions.md, "Errors").
class ConfigError : public InputError {
 public:
  ConfigError(std::string key, const std::string& message) : InputError(message), key_(std::move(key)) {}
  [[nodiscard]] const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

enum class Trigger { kTick, kPacket };

/// A named starting point for the settings that differ between horizon's best
/// setup and the paper's (docs/cli.md, "Presets"). The preset is applied first;
/// a config file's keys and the flags refine it.
enum class Preset {
  kBest,   ///< horizon's best: refined estimator, packet trigger, low-latency DAVIS driver (the default)
  kPaper,  ///< the paper's setup: paper estimator, 1 kHz tick trigger, paper-era DAVIS driver (libcaer defaults)
};
enum class CameraKind { kSim, kDavis, kReplay };
enum class SinkKind { kSim, kUart, kBoth, kNone };
enum class EncoderKind { kSim, kAmt22, kNone };

struct DaemonSection {
  double duration_s = 0.0;             ///< 0 = until SIGINT/SIGTERM
  Trigger trigger = Trigger::kPacket;  ///< preset best: packet; paper: tick
  double tick_hz = 1000.0;             ///< control tick (tick trigger) / fallback tick (packet trigger)
  double packet_max_rate_hz = 4000.0;  ///< packet trigger: max command rate (≤ what the UART carries)
  double status_period_s = 1.0;        ///< status line period (0 = off)
  double arm_delay_s = 0.1;            ///< disarmed zero frames sent before arming
  bool arm = true;                     ///< arm the motors once the estimate is locked
};

struct RtSection {
  bool enabled = false;  ///< try SCHED_FIFO / affinity / mlockall; warn when not permitted (robot config, --rt)
  int priority = 80;     ///< SCHED_FIFO priority 1..99
  int cpu = -1;          ///< CPU to pin the reactor to (-1 = no pinning)
  bool mlockall = true;  ///< lock memory (only when enabled)
};

struct TraceSection {
  bool enabled = true;
  std::string file;                ///< Chrome trace written at exit / SIGUSR1 ("" = none)
  std::size_t capacity = 1 << 18;  ///< spans in the ring
};

struct DavisSection {
  int transfers = 8;            ///< async bulk transfers in flight (2..128)
  int transfer_bytes = 4096;    ///< bytes per transfer (512..32768, multiple of 512); preset paper: 8192
  int early_packet_slices = 1;  ///< FPGA flush timeout in 125 µs slices (1..8000); preset paper: 8 (1 ms)
  bool aps = false;
  bool imu = false;
  std::string serial;               ///< "" = first DAVIS found
  double reconnect_period_s = 1.0;  ///< rescan period when hotplug is unavailable
};

struct ReplaySection {
  std::string file;    ///< any recording io::open_reader() reads
  double speed = 1.0;  ///< playback speed factor (>0)
  bool loop = false;
  double batch_us = 250.0;  ///< packets of this much camera time when the file has no arrival times
};

struct SimCameraSection {
  std::uint64_t seed = 1;
  double contrast = 0.25;
  double contrast_sigma = 0.03;
  double blur_sigma_px = 1.0;
  double refractory_us = 50.0;
  double noise_rate_hz = 0.2;
  double latency_us = 100.0;
  int early_packet_slices = 1;
  int transfer_bytes = 4096;
  double usb_latency_us = 50.0;
  double step_us = 97.0;  ///< real-time world step (not a divisor of 1 ms, so its phase walks against the tick)
};

struct SceneSection {            ///< disk motion (simulated camera only)
  std::string profile = "spin";  ///< static | step | spin | ramp | sine
  double offset_deg = 0.0;
  double rate_dps = 90.0;  ///< spin rate / ramp final rate
  double ramp_s = 1.0;
  double step_deg = 45.0;
  double step_time_s = 1.0;
  double amplitude_deg = 30.0;
  double freq_hz = 0.5;
  double initial_body_deg = 0.0;  ///< plant start angle
};

struct PlantSection {
  double inertia_kg_m2 = 0.00788;
  double motor_tau_s = 0.030;
  double imbalance_torque_nm = 0.0;
  double viscous_friction_nm_s = 0.0;
};

struct ControlSection {
  bool gains_from_inertia = false;  ///< derive kp, kd from inertia/tau/zeta
  double kp = 0.353;
  double kd = 0.071;
  double inertia_kg_m2 = 0.00788;
  double tau_s = 0.149;
  double zeta = 0.7;
  double torque_limit_nm = 1.0;
  double angle_des_deg = 0.0;
  std::string feedback = "vision";       ///< vision | encoder
  double encoder_rate_cutoff_hz = 50.0;  ///< low-pass on the encoder's finite-difference rate (encoder feedback)
  bool kalman_input = true;              ///< feed the commanded T/J to the Kalman filter as its input u_k
};

struct UartSection {
  std::string device = "/dev/ttyACM0";
  unsigned baud = 921600;
  int queue_frames = 4;  ///< output queue; full → drop the older frame
  double reopen_min_s = 0.05;
  double reopen_max_s = 2.0;
};

struct EncoderSection {
  EncoderKind kind = EncoderKind::kSim;
  std::string body_device = "/dev/spidev0.0";
  std::string disk_device;        ///< "" = disk angle unknown (treated as 0)
  unsigned speed_hz = 1'000'000;  ///< ≤ 2 MHz
  int resolution_bits = 14;       ///< 12 or 14
  double body_zero_deg = 0.0;
  double disk_zero_deg = 0.0;
  bool helper_thread = false;  ///< read on a pinned helper thread (SPSC handoff)
  int max_missed_reads = 5;    ///< encoder feedback: disarm after more invalid reads than this in a row
  int stuck_reads = 200;       ///< body word identical for more reads than this while armed = frozen (0 = off)
  double reopen_s = 0.1;       ///< a vanished node is retried this often
};

/// The estimator of the `best` preset: the refined mode, other fields at their defaults.
inline estimate::EstimatorConfig refined_estimator() {
  estimate::EstimatorConfig e;
  e.mode = estimate::Mode::kRefined;
  return e;
}

struct DaemonConfig {
  std::string source;  ///< file it was loaded from ("" = defaults)
  Preset preset = Preset::kBest;
  DaemonSection daemon;
  RtSection rt;
  TraceSection trace;
  CameraKind camera = CameraKind::kSim;
  DavisSection davis;
  ReplaySection replay;
  SimCameraSection sim_camera;
  SceneSection scene;
  PlantSection plant;
  estimate::EstimatorConfig estimator = refined_estimator();  ///< preset paper: Mode::kPaper
  ControlSection control;
  control::AllocationConfig allocation;
  std::array<control::QuadraticThrust, 2> thrust_map{};
  SinkKind motors = SinkKind::kSim;
  UartSection uart;
  EncoderSection encoder;
};

/// Sets the fields `preset` controls (estimator.mode, daemon.trigger,
/// camera.davis.transfer_bytes and early_packet_slices) and config.preset.
void apply_preset(DaemonConfig& config, Preset preset);
/// "best" / "paper" (the top-level config key `preset` and `--preset`).
std::string_view to_string(Preset p) noexcept;
/// One line naming the preset and what it sets: "best (refined estimator, packet trigger)".
std::string describe_preset(const DaemonConfig& config);

/// Parses TOML text; `source` names it in errors. The defaults are those of
/// `preset` when given, else of the text's top-level `preset` key, else `best`.
/// Throws ConfigError.
DaemonConfig parse_config(std::string_view toml_text, const std::string& source,
                          std::optional<Preset> preset = std::nullopt);
/// Reads and parses a file. Throws ConfigError naming the file (missing,
/// a directory, unreadable: key ""; syntax errors and duplicate keys with their line).
DaemonConfig load_config(const std::filesystem::path& path, std::optional<Preset> preset = std::nullopt);
/// The whole text of a config file (a regular file, read completely). Throws
/// ConfigError "config PATH: ..." when it is missing, a directory or unreadable.
std::string read_config_text(const std::filesystem::path& path);
/// Cross-field checks (gains ≥ 0, allocation consistent, files exist for replay...).
void validate_config(const DaemonConfig& config);
/// The effective configuration as TOML (every key).
std::string to_toml(const DaemonConfig& config);

std::string_view to_string(Trigger t) noexcept;
std::string_view to_string(CameraKind k) noexcept;
std::string_view to_string(SinkKind k) noexcept;
std::string_view to_string(EncoderKind k) noexcept;

}  // namespace horizon::runtime
