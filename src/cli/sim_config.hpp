// src/cli/sim_config.hpp — `horizon sim` settings: TOML config file + flags.
//
// SimSettings gathers the SimLoopConfig, the scenario options and the file
// options. load_sim_toml() applies a TOML file (sections [sim], [estimator],
// [camera], [transport], [plant], [encoder], [flight_controller], [control]; see
// tools/sim-default.toml) and throws InputError naming the file and the
// dotted key for unknown keys, wrong types and out-of-range values.
#pragma once

#include <optional>
#include <string>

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
