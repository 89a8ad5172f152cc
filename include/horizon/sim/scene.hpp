// horizon/sim/scene.hpp — what the simulated camera looks at, beyond the ideal disk.
//
// The paper's scene is a black/white disk filling the view, split by one edge
// through the optical centre (SceneConfig{} — EventCamera keeps its exact
// swept-band path for it). A SceneConfig describes harder scenes for the same
// camera model: 2, 4, 8 ... spokes (dark bars, or alternating sectors) through
// the disk centre; the disk off centre or partly out of view with its rim and a
// background (uniform or textured); straight dark bars fixed in the image that
// do not rotate (a stand, a cable, a table edge; shaken by a small vibration so
// that they fire); lens distortion (pinhole + radial-tangential, the 9 numbers
// fx fy cx cy k1 k2 p1 p2 k3 of a calib file); 50/100 Hz flicker of the
// illumination; hot pixels. Background noise and low contrast are CameraConfig
// fields. The relative roll α turns the disk (and a texture in the disk frame)
// by β = −α in the image, as for the ideal disk (docs/conventions.md), about
// the disk centre.
//
// SceneModel evaluates the blurred irradiance of one pixel. Pure,
// deterministic per seed; allocates at construction only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "horizon/events/sensor_geometry.hpp"

namespace horizon::sim {

enum class DiskPattern : std::uint8_t {
  kHalf,     ///< one edge through the centre, dark below at α = 0 (the paper's disk)
  kSpokes,   ///< `spokes` dark bars (half-lines from the centre) on white, 360°/spokes apart
  kSectors,  ///< `spokes` boundaries between alternating white and dark sectors (even count)
};

/// A dark bar fixed in the image (it does not turn with the disk).
struct Distractor {
  double x_px = 160.0;  ///< centre, image coordinates (x right, y down)
  double y_px = 60.0;
  double angle_deg = 30.0;  ///< direction of the bar, counter-clockwise from +u (u right, v up)
  double length_px = 1e4;   ///< along the bar (the default crosses the view)
  double width_px = 10.0;   ///< across the bar (two parallel edges)
  double jitter_px = 1.0;   ///< amplitude of a perpendicular sinusoidal shake (a static edge fires nothing)
  double jitter_hz = 15.0;  ///< its frequency
  double dark_ratio = 0.0;  ///< irradiance ratio outside/inside the bar; 0 = the disk's white/dark ratio
};

/// Pinhole + radial-tangential distortion (OpenCV order: fx fy cx cy k1 k2 p1 p2 k3).
struct LensDistortion {
  bool enabled = false;
  double fx = 1.0, fy = 1.0, cx = 0.0, cy = 0.0;
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
};

/// Parses "fx fy cx cy k1 k2 p1 p2 k3" (whitespace separated, one calibration;
/// '#' comments allowed). Throws std::invalid_argument naming `source` on bad text.
[[nodiscard]] LensDistortion parse_calibration(std::string_view text, std::string_view source = "calibration");

struct SceneConfig {
  DiskPattern pattern = DiskPattern::kHalf;
  int spokes = 2;                    ///< kSpokes: bars; kSectors: boundaries (even, ≥ 2)
  double spoke_width_px = 4.0;       ///< kSpokes: bar width
  double disk_dx_px = 0.0;           ///< disk centre − image centre, x right
  double disk_dy_px = 0.0;           ///< ... y down
  double disk_radius_px = 0.0;       ///< 0: the disk fills the view (no rim)
  double background_level = 0.5;     ///< irradiance outside the disk, white = 1
  bool textured_background = false;  ///< a smooth random texture outside the disk
  double texture_scale_px = 10.0;    ///< feature size of the texture
  double texture_contrast = 0.8;     ///< log-irradiance amplitude of the texture
  bool texture_turns = true;         ///< the texture turns with the disk (the room seen by a rolling camera)
  std::vector<Distractor> distractors;
  double flicker_hz = 0.0;     ///< illumination × (1 + depth·sin 2πft); 0 = off
  double flicker_depth = 0.3;  ///< in (0, 1)
  int hot_pixels = 0;          ///< pixels that fire regardless of the scene
  double hot_pixel_rate_hz = 300.0;
  LensDistortion lens;
  std::uint64_t seed = 7;  ///< texture and hot-pixel placement

  /// The paper's scene (nothing above set): the camera's exact fast path applies.
  [[nodiscard]] bool ideal() const noexcept;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// "half" | "spokes" | "sectors".
[[nodiscard]] DiskPattern parse_disk_pattern(std::string_view name);
[[nodiscard]] std::string_view disk_pattern_name(DiskPattern p) noexcept;

/// The irradiance of each pixel of a scene (white = 1), blurred by a Gaussian of
/// σ = blur px (each edge as an erf profile).
class SceneModel {
 public:
  SceneModel(const SceneConfig& scene, const events::SensorGeometry& geometry, double blur_sigma_px,
             double white_dark_ratio);

  /// The disk's roll α (image angle β = −α) and the time t, prepared for sample().
  struct Pose {
    double ca = 1.0, sa = 0.0;  ///< cos α, sin α
    double t_s = 0.0;
    double shake_px[8] = {};  ///< each distractor's perpendicular offset at t
  };
  [[nodiscard]] Pose pose(double alpha_rad, double t_s) const noexcept;

  /// What one pixel sees in a pose (flicker not included: flicker_log(t) adds it).
  struct Sample {
    double log_irradiance = 0.0;
    /// The scene at this pixel does not change until the disk has turned by more
    /// than this [rad] from α (no disk-frame edge or texture within reach).
    double slack_rad = 0.0;
    bool every_step = false;  ///< something moves here regardless of α (a shaking bar)
  };
  [[nodiscard]] Sample sample(std::size_t pixel, const Pose& pose) const noexcept;
  /// The flicker's log-irradiance term at t (0 without flicker).
  [[nodiscard]] double flicker_log(double t_s) const noexcept;
  /// Largest distance of a pixel's ideal position from the disk centre [px].
  [[nodiscard]] double max_radius_px() const noexcept { return max_radius_px_; }
  /// Fastest image motion not caused by the roll: shaking bars [px/s]; flicker [log units/s].
  [[nodiscard]] double max_jitter_speed_px_s() const noexcept { return max_jitter_speed_; }
  [[nodiscard]] double max_flicker_slope() const noexcept;
  [[nodiscard]] const SceneConfig& config() const noexcept { return config_; }
  [[nodiscard]] const std::vector<std::uint32_t>& hot_pixels() const noexcept { return hot_; }

 private:
  struct PixelGeometry {
    float u, v;  ///< ideal position relative to the disk centre [px] (u right, v up)
    float r;     ///< |(u, v)|
    float x, y;  ///< ideal position, image coordinates
  };
  [[nodiscard]] double pattern_distance(double qu, double qv, double r) const noexcept;
  [[nodiscard]] double texture(double x, double y) const noexcept;
  [[nodiscard]] double distractors_factor(double x, double y, const Pose& pose, bool& near) const noexcept;

  /// Φ(s/σ) by table (s in px), clamped to 0 / 1 beyond ±5σ.
  [[nodiscard]] double edge_cdf(double s_px) const noexcept;

  SceneConfig config_;
  double sigma_;
  std::vector<double> cdf_lut_;  ///< Φ(s/σ) on a 1/64 px grid over ±5σ
  double cdf_s0_ = 0.0;
  double cdf_inv_step_ = 0.0;
  double white_ = 1.0;
  double dark_ = 1.0;
  double band_px_ = 0.0;
  double max_radius_px_ = 0.0;
  double max_jitter_speed_ = 0.0;
  std::vector<PixelGeometry> px_;
  std::vector<double> spoke_cos_, spoke_sin_;
  std::vector<double> bar_cos_, bar_sin_;  ///< distractor directions
  std::vector<float> texture_grid_;
  std::size_t texture_n_ = 0;
  std::vector<std::uint32_t> hot_;
};

}  // namespace horizon::sim
