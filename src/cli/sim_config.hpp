// src/cli/sim_config.hpp — `horizon sim` settings: TOML config file + flags.
//
// SimSettings gathers the SimLoopConfig, the scenario options and the file
// options. load_sim_toml() applies a TOML file (sections [sim], [estimator],
// [camera], [transport], [plant], [encoder], [flight_controller], [control]; see
// tools/sim-default.toml) and throws InputError naming the file and the
// dotted key for unknown keys, wrong types and out-of-range values.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "flag_values.hpp"
#include "horizon/error.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"

namespace horizon::cli {

struct SimSettings {
  /// The preset applied last (apply_sim_preset); the struct's own defaults are the paper's
  /// estimator with horizon's driver, which the experiments start from and set explicitly.
  std::optional<runtime::Preset> preset;
  bool preset_from_flag = false;  ///< --preset given: a config file's sim.preset is ignored
  runtime::SimLoopConfig loop{};
  runtime::ScenarioOptions scenario{};
  std::string profile_csv;                        ///< recorded profile file ("" = none)
  std::optional<double> latency_compensation_us;  ///< refined mode; default = nominal pipeline delay
  runtime::SceneOptions scene{};                  ///< what the camera looks at
  std::string lens_calib;  ///< calibration file for the lens (fx fy cx cy k1 k2 p1 p2 k3; "" = none)
  bool control_from_inertia = false;
  double inertia_kg_m2 = 0.00788, tau_s = 0.149, zeta = 0.7;
};

/// Upper bounds of the simulated motion, and why (docs/simulator.md, "Limits").
constexpr double kMaxRateDps = kSimRate.hi;
constexpr const char* kMaxRateWhy = kSimRate.why_hi;
constexpr double kMaxFreqHz = 100.0;
constexpr const char* kMaxFreqWhy = "a sine period must span at least 10 ticks of the 1 kHz control loop";
constexpr double kMaxDurationS = kSimSeconds.hi;
constexpr const char* kMaxDurationWhy = kSimSeconds.why_hi;

/// The options of `horizon sim` that shape the simulation; an unset one keeps the value of
/// the preset, the config file or the scenario. horizon.simulate() fills the same struct.
struct SimOptions {
  std::optional<std::string> scenario;  ///< default step (or the config file's sim.scenario)
  std::optional<std::string> preset, mode, loop, feedback, transport, fc;
  std::optional<double> max_rate_dps, amplitude_deg, freq_hz, duration_s, extra_delay_us, speed_bin_dps;
  std::optional<std::uint64_t> seed;
  std::string config_path;  ///< "" = none
  std::optional<std::string> scene, lens_calib, polarity_convention;
  bool distractor = false, camera_on_darker = false, no_hold_line = false;
};

/// Defaults → preset (the option's, else best; a config file's sim.preset replaces best) →
/// config TOML → options, finalised and checked against the motion limits above. Throws
/// UsageError (an option) or InputError (a file).
SimSettings sim_settings(const SimOptions& options);

/// The summary of a run as `horizon sim --json` writes it (and horizon.simulate() returns it).
nlohmann::json sim_summary_json(const runtime::SimSummary& summary, const SimSettings& settings);

/// Sets what a preset controls in the simulation: best = refined estimator,
/// low-latency driver (transport) and horizon's UART/FC chain; paper = the
/// paper's estimator, the paper-era driver (libcaer defaults) and UART chain.
/// The control step runs on the 1 kHz tick in both (virtual time has no packet trigger).
void apply_sim_preset(SimSettings& settings, runtime::Preset preset);

/// The settings as TOML that load_sim_toml() reads back (`horizon sim --print-config`).
std::string sim_settings_toml(const SimSettings& settings);

/// Applies the TOML file at `path` on top of `settings` (its sim.preset first, unless
/// settings.preset_from_flag). Throws InputError
/// "<path>: <key>: <problem>" on any problem (unreadable, parse error with line, unknown key, type, range).
void load_sim_toml(const std::string& path, SimSettings& settings);

/// Finishes the configuration after flags: scenario, recorded profile (read from
/// disk), gains from inertia, refined-mode latency compensation. Throws UsageError for an
/// impossible scenario, InputError for an unreadable or malformed profile CSV.
void finalize_sim_settings(SimSettings& settings);

}  // namespace horizon::cli
