// tests/fuzz/fuzz_config.cpp — libFuzzer target: the daemon config loader.
//
// parse_config() (src/runtime/config.cpp: TOML syntax, every key's type and
// range, the cross-field validation) on arbitrary text. Checks: it either
// returns or throws ConfigError whose message names the source (any other
// exception escapes and is a finding); every number of an accepted config is
// finite; the accepted config printed by to_toml() (`horizon run
// --print-config`) loads again, and a second print equals the first reloaded
// one (printing is a fixed point after one round).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "horizon/runtime/config.hpp"

namespace {

using horizon::runtime::ConfigError;
using horizon::runtime::DaemonConfig;

constexpr const char* kSource = "fuzz.toml";

bool parse(std::string_view text, DaemonConfig& out) {
  try {
    out = horizon::runtime::parse_config(text, kSource);
    return true;
  } catch (const ConfigError& e) {
    if (std::string_view(e.what()).find(kSource) == std::string_view::npos) __builtin_trap();  // names the file
    return false;
  }
}

void check_finite(const DaemonConfig& d) {
  const double values[] = {d.daemon.duration_s,
                           d.daemon.tick_hz,
                           d.daemon.packet_max_rate_hz,
                           d.daemon.status_period_s,
                           d.daemon.arm_delay_s,
                           d.davis.reconnect_period_s,
                           d.replay.speed,
                           d.replay.batch_us,
                           d.scene.offset_deg,
                           d.scene.rate_dps,
                           d.scene.ramp_s,
                           d.scene.step_deg,
                           d.scene.amplitude_deg,
                           d.scene.freq_hz,
                           d.control.kp,
                           d.control.kd,
                           d.control.torque_limit_nm,
                           d.allocation.arm_m,
                           d.allocation.base_thrust_n,
                           d.allocation.min_thrust_n,
                           d.allocation.max_thrust_n,
                           d.thrust_map[0].a,
                           d.thrust_map[0].b,
                           d.thrust_map[0].c,
                           d.thrust_map[1].a,
                           d.thrust_map[1].b,
                           d.thrust_map[1].c,
                           d.uart.reopen_min_s,
                           d.uart.reopen_max_s};
  for (const double v : values)
    if (!std::isfinite(v)) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  DaemonConfig d;
  if (!parse(text, d)) return 0;
  check_finite(d);
  const std::string printed = horizon::runtime::to_toml(d);
  DaemonConfig again;
  if (!parse(printed, again)) __builtin_trap();  // --print-config output must load
  const std::string reprinted = horizon::runtime::to_toml(again);
  DaemonConfig third;
  if (!parse(reprinted, third)) __builtin_trap();
  if (horizon::runtime::to_toml(third) != reprinted) __builtin_trap();
  return 0;
}
