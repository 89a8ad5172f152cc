// horizon/runtime/sim_scenario.hpp — named simulator scenarios (hold, step, spin, ramp, sine).
//
// Turns the `horizon sim` scenario vocabulary into a SimLoopConfig so the CLI and
// the experiments (issue 6) build identical runs. Defaults per scenario: hold,
// step and sine run closed loop, spin and ramp estimation-only (the paper's
// RMSE-vs-speed setting). Start-up only: allocates, throws std::invalid_argument
// on unknown names or out-of-range values.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "horizon/runtime/sim_loop.hpp"

namespace horizon::runtime {

enum class Scenario { kHold, kStep, kSpin, kRamp, kSine };

/// Parses "hold" | "step" | "spin" | "ramp" | "sine"; throws naming the value otherwise.
[[nodiscard]] Scenario parse_scenario(std::string_view name);
[[nodiscard]] std::string_view scenario_name(Scenario s) noexcept;

struct ScenarioOptions {
  Scenario scenario = Scenario::kStep;
  std::optional<SimLoopKind> loop;  ///< default per scenario (see banner)
  double max_rate_dps = -1.0;       ///< spin rate / ramp final rate; < 0 = scenario default (spin 360, ramp 1600)
  double amplitude_deg = -1.0;      ///< step height / sine amplitude; < 0 = default (step 90, sine 30)
  double freq_hz = 1.0;             ///< sine frequency
  double duration_s = -1.0;         ///< < 0 = default (hold 2, step 2.5, spin 3, ramp 5, sine 5)
  double step_time_s = 1.0;         ///< step: when the reference (or profile) steps (after the vision loop has locked)
};

/// Applies the scenario to `config` (profile, reference, loop, duration). Throws
/// std::invalid_argument on negative rates, amplitudes or frequencies.
void apply_scenario(const ScenarioOptions& options, SimLoopConfig& config);

/// What the camera looks at (horizon/sim/scene.hpp): a named scene, optionally
/// with a distractor bar, a lens calibration, the other polarity convention.
/// Scenes: disk (the paper's, default), spokes2, spokes4, spokes8 (dark bars
/// through the centre), sectors4, sectors8 (alternating sectors), offcentre
/// (the disk 40 px off centre with its rim), partial (the disk partly out of
/// view), texture (a textured background around a smaller disk), distractor
/// (the disk and a static bar of equal contrast), lens (barrel distortion),
/// flicker50, flicker100, hot (hot pixels), noisy (25× the background
/// activity), lowcontrast (white/dark 1.6 instead of 6).
struct SceneOptions {
  std::string scene = "disk";
  bool distractor = false;  ///< add the static bar (x 160, y 45, 30°, 10 px wide, shaking 1 px at 15 Hz)
  std::optional<sim::LensDistortion> lens;  ///< from a calibration file (the lens scene's default otherwise)
  bool camera_on_darker = false;            ///< the camera's polarity 1 = darker
};

/// The scene names above, in order.
[[nodiscard]] const std::vector<std::string>& scene_names();
/// Sets config.camera's scene, contrast and noise for `options`. Throws
/// std::invalid_argument naming an unknown scene.
void apply_scene(const SceneOptions& options, SimLoopConfig& config);

/// Mean camera→estimator delay the simulated pipeline introduces [µs]: pixel
/// latency + mean jitter + half the early-packet delay + USB latency + extra delay.
/// The refined estimator's latency compensation defaults to this.
[[nodiscard]] double nominal_pipeline_delay_us(const SimLoopConfig& config) noexcept;

}  // namespace horizon::runtime
