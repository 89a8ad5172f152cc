// horizon/runtime/sim_loop.hpp — virtual-time runner: simulated world + estimator + control step.
//
// Ties the sim layer (profiles, plant, event camera, transport, encoders, flight
// controller) to estimate::HorizonEstimator and control::ControlStep — the same
// control step the daemon runs (ControlPipeline) — at a 1 kHz tick.
// Two ways to run: estimation-only (the body follows the prescribed profile, the
// disk is still; no control) and closed loop (the disk follows the profile, the
// PD drives the relative roll α = body − disk to α_des(t) using vision or encoder
// feedback). Virtual time: camera µs = host ns / 1000, tick k at k ms. One thread;
// deterministic per seed. Start-up allocates; run() streams TickRecords to a callback.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "horizon/control/attitude_pd.hpp"
#include "horizon/control/control_step.hpp"
#include "horizon/control/thrust_allocation.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/sim/dualcopter_plant.hpp"
#include "horizon/sim/encoder_model.hpp"
#include "horizon/sim/event_camera.hpp"
#include "horizon/sim/flight_controller_model.hpp"
#include "horizon/sim/motion_profile.hpp"
#include "horizon/sim/transport_model.hpp"

namespace horizon::runtime {

enum class SimLoopKind { kEstimate, kClosed };
enum class SimFeedback { kVision, kEncoder };

struct SimLoopConfig {
  SimLoopKind loop = SimLoopKind::kEstimate;
  SimFeedback feedback = SimFeedback::kVision;
  double duration_s = 5.0;
  double tick_hz = 1000.0;
  double world_step_s = 1e-4;  ///< plant/camera/transport step inside a tick
  std::uint64_t seed = 1;      ///< reseeds camera and encoders (camera.seed, encoder.seed are offsets)
  /// Estimation-only: body roll α(t) (disk still). Closed loop: disk roll.
  sim::ProfileSpec profile{};
  std::optional<sim::MotionProfile> recorded_profile;  ///< overrides `profile` when set
  sim::ProfileSpec reference{};                        ///< closed loop: α_des(t)
  double initial_body_rad = 0.0;                       ///< closed loop: body roll at t = 0
  estimate::EstimatorConfig estimator{};
  sim::CameraConfig camera{};
  sim::TransportConfig transport{};
  sim::PlantConfig plant{};
  sim::EncoderConfig encoder{};
  sim::FlightControllerConfig flight_controller{};
  /// Run firmware/core's FlightController (UART frames, arming, failsafe, rate
  /// limit) as the flight-controller model instead of the fixed-delay model.
  bool firmware_in_loop = false;
  control::AttitudePdConfig pd{};
  /// Closed loop: feed the reference rate α̇_des forward into the PD (horizon).
  /// false: α̇_des = 0, T* = kp(α_des − α) − kd·α̇, closing to kp/(J s² + kd s + kp)
  /// on a pure inertia — the loop the paper's Bode/inertia identification assumes.
  bool reference_rate_feedforward = true;
  control::AllocationConfig allocation{};
  bool kalman_input = true;              ///< feed the commanded acceleration T*/J as the Kalman input u_k
  double encoder_rate_cutoff_hz = 50.0;  ///< low-pass on the encoder finite-difference rate (ControlStepConfig)
  double extra_delay_us = 0.0;           ///< injected extra camera→host delay (added to transport)
  /// Closed loop: the host runs its control step (encoder read, PD, command) only
  /// on ticks where packets arrived — a loop that wakes once per libcaer packet
  /// container — and holds the command in between. The estimator still ticks at
  /// tick_hz on whatever has arrived. false: a control step every tick.
  bool control_per_packet = false;
  // --- summary
  double speed_bin_dps = 100.0;  ///< width of the rmse_by_speed bins
  double warmup_s = 0.1;         ///< ticks before this are not scored
  double settle_band_deg = 2.0;  ///< closed loop: band for settling_time_s
};

struct TickRecord {
  std::int64_t t_us = 0;
  double est_angle_deg = 0.0;
  double est_rate_dps = 0.0;
  bool meas_valid = false;
  bool locked = false;
  int votes = 0;
  std::size_t window_size = 0;
  double true_angle_deg = 0.0;  ///< α = body − disk
  double true_rate_dps = 0.0;
  double error_deg = 0.0;      ///< est − true, wrapped to ±90° (paper) / ±180° (refined)
  double angle_des_deg = 0.0;  ///< closed loop reference
  double torque_nm = 0.0;      ///< commanded torque (closed loop)
  double duty0 = 0.0;
  double duty1 = 0.0;
  double encoder_angle_deg = 0.0;  ///< encoder relative roll (body − disk)
  /// The angle the controller used at this tick (vision estimate or encoder
  /// reading; held between control steps when control_per_packet is set).
  double feedback_angle_deg = 0.0;
  std::uint64_t events = 0;  ///< events delivered to the estimator so far
  // Holding one line (refined estimator): see estimate::Estimate.
  bool ambiguous = false;
  bool line_switch = false;
  std::uint64_t line_switches = 0;
};

struct SpeedBinStats {
  double speed_dps = 0.0;  ///< bin centre
  double rmse_deg = 0.0;
  std::size_t ticks = 0;
};

struct SimSummary {
  std::size_t ticks = 0;         ///< scored ticks (after warm-up)
  double valid_fraction = 0.0;   ///< ticks with an accepted line
  double locked_fraction = 0.0;  ///< ticks with the filter initialised
  double rmse_deg = 0.0;
  double max_abs_error_deg = 0.0;
  std::vector<SpeedBinStats> rmse_by_speed;
  std::uint64_t events = 0;         ///< events generated by the camera
  std::uint64_t packets = 0;        ///< packets delivered to the estimator
  double wall_s = 0.0;              ///< filled by the caller
  std::uint64_t line_switches = 0;  ///< estimator line switches (refined)
  std::uint64_t side_flips = 0;     ///< estimator dark-side flips (refined)
  // closed loop
  double tracking_rmse_deg = 0.0;  ///< RMS(α_true − α_des) after warm-up
  double final_error_deg = 0.0;    ///< α_true − α_des at the end
  double settling_time_s = -1.0;   ///< after the reference's step time, last exit from the band (−1: never settled)
};

/// The control step's parameters of a closed loop: pd, allocation, the plant's rotor maps,
/// feedback, encoder_rate_cutoff_hz, reference_rate_feedforward, kalman_input with the
/// plant's inertia.
[[nodiscard]] control::ControlStepConfig control_step_config(const SimLoopConfig& config);

class SimLoop {
 public:
  using TickCallback = std::function<void(const TickRecord&)>;
  /// Sees every packet the host side hands to the estimator, before the tick that uses it.
  using PacketObserver = std::function<void(const events::EventPacket&)>;
  /// Sees every control step of a closed loop: what it read and what it commanded.
  using ControlObserver = std::function<void(const control::ControlInput&, const control::ControlCommand&)>;
  /// Progress: (simulated seconds done, total seconds).
  using ProgressCallback = std::function<void(double, double)>;

  /// Builds the world. Throws std::invalid_argument naming the bad field. A custom
  /// flight-controller model may be given (default DelayedFlightController).
  explicit SimLoop(SimLoopConfig config, std::unique_ptr<sim::FlightControllerModel> fc = nullptr);
  ~SimLoop();

  /// Runs the whole duration; `on_tick` sees every tick (also warm-up ticks).
  SimSummary run(const TickCallback& on_tick = {}, const ProgressCallback& progress = {});

  void set_packet_observer(PacketObserver observer) { packet_observer_ = std::move(observer); }
  void set_control_observer(ControlObserver observer) { control_observer_ = std::move(observer); }

  [[nodiscard]] const SimLoopConfig& config() const noexcept { return config_; }
  [[nodiscard]] const sim::CameraStats& camera_stats() const noexcept { return camera_.stats(); }
  [[nodiscard]] const sim::TransportStats& transport_stats() const noexcept { return transport_.stats(); }

 private:
  SimLoopConfig config_;
  sim::MotionProfile profile_;
  sim::MotionProfile reference_;
  sim::DualcopterPlant plant_;
  sim::EventCamera camera_;
  sim::TransportModel transport_;
  sim::EncoderModel body_encoder_;
  sim::EncoderModel disk_encoder_;
  std::unique_ptr<sim::FlightControllerModel> fc_;
  estimate::HorizonEstimator estimator_;
  control::ControlStep control_;
  PacketObserver packet_observer_;
  ControlObserver control_observer_;
};

}  // namespace horizon::runtime
