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
#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"

namespace horizon::cli {

struct SimSettings {
  runtime::SimLoopConfig loop{};
  runtime::ScenarioOptions scenario{};
  std::string profile_csv;                        ///< recorded profile file ("" = none)
  std::optional<double> latency_compensation_us;  ///< refined mode; default = nominal pipeline delay
  bool control_from_inertia = false;
  double inertia_kg_m2 = 0.00788, tau_s = 0.149, zeta = 0.7;
};

/// Applies the TOML file at `path` on top of `settings`. Throws InputError
/// "<path>: <key>: <problem>" on any problem (unreadable, parse error with line, unknown key, type, range).
void load_sim_toml(const std::string& path, SimSettings& settings);

/// Finishes the configuration after flags: scenario, recorded profile (read from
/// disk), gains from inertia, refined-mode latency compensation. Throws UsageError for an
/// impossible scenario, InputError for an unreadable or malformed profile CSV.
void finalize_sim_settings(SimSettings& settings);

}  // namespace horizon::cli
