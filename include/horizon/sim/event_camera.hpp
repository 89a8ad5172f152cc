// horizon/sim/event_camera.hpp — DAVIS240C event-camera model looking at the disk.
//
// Scene: the black/white disk fills the view (rim outside the image), so the image
// is a half-plane edge through the optical centre at β = −α with the dark side
// −sin β·u + cos β·v < 0 (docs/conventions.md), blurred by a Gaussian PSF (σ px),
// so the irradiance across the edge is an erf profile. Each pixel compares its log
// irradiance with a memorised level and fires ON/OFF events at contrast thresholds
// C_on/C_off (per-pixel mismatch σ_C), then is blind for a refractory period
// after which its level resets. Background activity is a Poisson process per
// pixel; timestamps get a fixed pixel latency plus an exponential arbitration
// jitter and are whole µs. Cost scales with events: adaptive sub-steps keep the
// edge motion ≤ max_step_px at the image corner and only the pixels in the band
// swept by the blurred edge are evaluated; crossing times are interpolated within
// the sub-step by inverting the erf profile. Pure, deterministic per seed,
// single-threaded; allocates at construction (and grows its event buffers if a
// burst exceeds the reserve).
//
// Other scenes (CameraConfig::scene, horizon/sim/scene.hpp: spokes, off-centre
// disk, texture, distractor bars, lens distortion, flicker, hot pixels) take a
// general path: every sub-step each pixel whose scene can have changed is
// re-evaluated from the SceneModel (the others are skipped while the disk has
// not turned far enough to reach their nearest edge), crossings are placed by
// linear interpolation of the log irradiance within the sub-step, and sub-steps
// are kept to ≤ max_step_px of motion anywhere (roll and shaking bars) and to
// small flicker steps. The ideal disk keeps the exact path above, unchanged.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/events/sensor_geometry.hpp"
#include "horizon/sim/rng.hpp"
#include "horizon/sim/scene.hpp"

namespace horizon::sim {

struct CameraConfig {
  events::SensorGeometry geometry = events::kDavis240;
  double contrast_on = 0.25;             ///< nominal ON threshold [log units]
  double contrast_off = 0.25;            ///< nominal OFF threshold [log units]
  double contrast_sigma = 0.03;          ///< per-pixel threshold mismatch σ_C [log units]
  double min_contrast = 0.05;            ///< thresholds are clipped to at least this
  double blur_sigma_px = 1.0;            ///< Gaussian PSF σ [px]
  double white_dark_ratio = 6.0;         ///< irradiance ratio white/black half of the disk
  double refractory_us = 50.0;           ///< pixel blind time after an event [µs]
  double noise_rate_hz = 0.2;            ///< background activity per pixel [Hz]
  double noise_on_fraction = 0.5;        ///< share of noise events that are ON
  double latency_us = 100.0;             ///< pixel latency (photoreceptor + comparator) [µs]
  double jitter_mean_us = 1.0;           ///< mean exponential timestamp jitter (arbitration) [µs]
  double max_step_px = 1.0;              ///< max edge motion at the image corner per sub-step [px]
  double band_sigmas = 3.5;              ///< half-width of the evaluated band [σ]
  bool random_initial_reference = true;  ///< memorised levels start uniformly inside (−C_off, C_on)
  std::uint64_t seed = 1;
  SceneConfig scene{};        ///< what the camera looks at (default: the paper's disk)
  bool on_is_darker = false;  ///< a camera of the other convention: polarity 1 = darker (default 1 = brighter)
};

struct CameraStats {
  std::uint64_t edge_events = 0;
  std::uint64_t noise_events = 0;
  std::uint64_t refractory_suppressed = 0;  ///< crossings that fell in a blind period
  std::uint64_t substeps = 0;
  std::uint64_t pixel_evaluations = 0;
};

class EventCamera {
 public:
  /// Throws std::invalid_argument naming the field on a bad config. The scene
  /// starts at relative roll `initial_roll_rad` at time 0.
  explicit EventCamera(const CameraConfig& config, double initial_roll_rad = 0.0);

  /// Advances the scene to `t1_s` (> current time) with the relative roll following
  /// a cubic Hermite curve from the previous (time, roll, rate) to (t1_s, roll, rate).
  /// Appends to `out`, in time order, every event whose timestamp is < t1 (µs,
  /// floored); later ones (latency, jitter) are held back for the next call.
  void advance(double t1_s, double roll_rad, double roll_rate_rad_s, std::vector<events::Event>& out);

  [[nodiscard]] double time_s() const noexcept { return t_s_; }
  [[nodiscard]] const CameraStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const CameraConfig& config() const noexcept { return config_; }
  /// Log irradiance [log units] at signed distance s [px] from the edge (s > 0 white).
  [[nodiscard]] double log_irradiance(double s_px) const noexcept;

 private:
  struct Pixel {
    double l_ref;    ///< memorised log level
    double t_ready;  ///< end of refractory period [s]
    float c_on;
    float c_off;
    bool pending;  ///< waiting for the refractory reset
  };
  void substep(double ta, double tb, double beta_a, double beta_b);
  /// The general path's sub-step (roll α at ta and tb).
  void substep_scene(double ta, double tb, double alpha_a, double alpha_b);
  /// Crossings of one pixel whose log level goes linearly from l_a (ta) to l_b (tb).
  void cross_linear(Pixel& p, int x, int y, double ta, double tb, double l_a, double l_b);
  /// Crossings of one pixel whose log level reaches l_b at tb, moving as `level` says
  /// (src/sim/event_camera_crossing.hpp).
  template <typename Profile>
  void cross(Pixel& p, int x, int y, double ta, double tb, double l_b, Profile& level);
  void advance_ideal(double t1_s, double roll_rad, double roll_rate_rad_s);
  void advance_scene(double t1_s, double roll_rad, double roll_rate_rad_s);
  void emit_noise(double t1_s);
  /// Hands the held events older than t1 to out, in time order.
  void release(double t1_s, std::vector<events::Event>& out);
  void emit_hot_pixels(double t1_s);
  void init_pixels(double initial_roll_rad);
  void emit(double t_s, int x, int y, bool on);
  [[nodiscard]] double lut(double s_px) const noexcept;
  [[nodiscard]] double s_of_level(double level) const noexcept;

  CameraConfig config_;
  Rng rng_;
  std::vector<Pixel> pixels_;
  std::vector<double> lut_;
  double lut_s0_ = 0.0;
  double lut_inv_step_ = 0.0;
  double band_px_ = 0.0;
  double r_corner_px_ = 0.0;
  double log_dark_ = 0.0;
  double dark_ = 0.0;
  double white_ = 1.0;
  double t_s_ = 0.0;
  double roll_rad_ = 0.0;
  double rate_rad_s_ = 0.0;
  double next_noise_s_ = 0.0;
  std::vector<events::Event> held_;
  CameraStats stats_{};
  // --- the general path (non-ideal scenes)
  struct SceneCache {
    double level;       ///< scene log irradiance at the last evaluation (flicker excluded)
    double alpha_eval;  ///< roll of that evaluation
    float slack_rad;    ///< the scene here holds until the roll moves this far from alpha_eval
    bool every_step;
  };
  std::optional<SceneModel> scene_;
  std::vector<SceneCache> scene_px_;
  std::vector<double> hot_next_s_;
  std::vector<std::uint8_t> hot_on_;
};

}  // namespace horizon::sim
