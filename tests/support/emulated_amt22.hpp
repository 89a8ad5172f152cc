// tests/support/emulated_amt22.hpp — AMT22 absolute encoders as SPI chips, and the rig they sit on.
//
// EmulatedAmt22 answers one chip select the way the part does (docs/encoders.md):
//  * a read is one CS-low session of two bytes; MISO carries the position word,
//    high byte first, with the K1/K0 check bits; 14- or 12-bit position (12-bit:
//    low two bits 0) of the true shaft angle quantised (floor) to counts;
//  * the second MOSI byte is a command: 0x70 sets the zero (single-turn part:
//    the current position becomes 0) and 0x60 resets; either makes the part
//    restart, and for its start-up time it does not drive MISO (reads 0xFFFF);
//  * timing is checked on every message from its transfers: SPI mode 0, MSB
//    first, 8-bit words, SCK ≤ 2 MHz, CS low → first clock ≥ 2.5 µs (a
//    zero-length leading transfer's delay or the controller's own CS set-up),
//    byte gap ≥ 2.5 µs, last clock → CS high ≥ 3 µs, CS high ≥ 40 µs between
//    reads, no cs_change, exactly two bytes. A message that breaks any of them
//    gets pseudo-random bytes back (about a quarter of which pass the check
//    bits, as garbage from the real part would), and is logged with its
//    violations.
//  * injected faults (set_fault): bad check bits, a stuck word, all-ones
//    (MISO floating), all-zeros. EIO and a vanishing node are SpidevNode faults.
// Every message is logged (time, command, word sent, the true word, violations)
// so a test can check the program's timing and compare what it decoded with truth.
//
// EncoderRig is the rest of the simulated rig — disk profile, dualcopter plant,
// DShot flight-controller delay — advanced in real time, fed with the motor
// frames the daemon writes to its UART, and giving the encoders their angles.
// Everything here is thread-safe (the chips run on umockdev's worker thread).
#pragma once

#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "horizon/protocol/motor_command.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/simulated_world.hpp"
#include "horizon/sim/dualcopter_plant.hpp"
#include "horizon/sim/flight_controller_model.hpp"
#include "horizon/sim/motion_profile.hpp"
#include "umockdev_spidev.hpp"

namespace horizon::test {

/// Timing rules an AMT22 read breaks (bit set per rule).
enum Amt22Violation : std::uint32_t {
  kViolationMode = 1U << 0,         ///< not SPI mode 0 (CPOL/CPHA), CS_HIGH, 3-wire
  kViolationLsbFirst = 1U << 1,     ///< LSB first
  kViolationBitsPerWord = 1U << 2,  ///< not 8-bit words
  kViolationSpeed = 1U << 3,        ///< a data transfer above 2 MHz
  kViolationCsSetup = 1U << 4,      ///< CS low → first SCK < 2.5 µs
  kViolationByteGap = 1U << 5,      ///< between the two bytes < 2.5 µs
  kViolationCsHold = 1U << 6,       ///< last SCK → CS high < 3 µs
  kViolationCsHigh = 1U << 7,       ///< < 40 µs since the previous read on this chip select
  kViolationCsChange = 1U << 8,     ///< cs_change set (CS toggled inside the read or left low after it)
  kViolationLength = 1U << 9,       ///< not exactly two data bytes
  kViolationWidth = 1U << 10,       ///< dual/quad transfers
};
/// "speed,byte_gap" for a violation mask.
std::string amt22_violation_names(std::uint32_t mask);

/// Faults a test can switch on (from the next read).
enum class Amt22Fault : std::uint8_t {
  kNone,
  kBadCheckBits,  ///< the true word with K0 flipped
  kStuck,         ///< the word of the last read before the fault, forever (check bits valid)
  kAllOnes,       ///< 0xFFFF: MISO floating high
  kAllZeros,      ///< 0x0000: MISO held low
};

struct Amt22Emulation {
  unsigned resolution_bits = 14;             ///< 12 or 14
  std::uint32_t controller_cs_setup_ns = 0;  ///< CS → SCK the controller adds by itself (DT cs-setup); 0 = none
  bool controller_word_delay = false;        ///< controller honours word_delay_usecs (many ignore it)
  std::uint64_t seed = 1;                    ///< garbage generator
  std::int64_t power_on_ns = 0;              ///< CLOCK_MONOTONIC at power-up (start-up time counts from here)
};

/// One logged message.
struct Amt22Message {
  std::int64_t t_ns = 0;         ///< CLOCK_MONOTONIC when it arrived
  std::uint8_t command = 0;      ///< second MOSI byte
  std::uint16_t sent = 0;        ///< the word put on MISO (first two rx bytes)
  std::uint16_t truth = 0;       ///< the word a healthy part following the rules would have sent
  double angle_rad = 0.0;        ///< true shaft angle at t_ns
  std::uint32_t violations = 0;  ///< Amt22Violation mask (0 = every rule kept)
  Amt22Fault fault = Amt22Fault::kNone;
  bool busy = false;  ///< the part was starting up (MISO not driven)
};

class EmulatedAmt22 final : public SpiChip {
 public:
  /// `angle` gives the true shaft angle [rad, any range] at a CLOCK_MONOTONIC time.
  EmulatedAmt22(std::function<double(std::int64_t)> angle, Amt22Emulation config = {});

  int message(const SpiSettings& settings, std::span<SpiTransfer> transfers, std::int64_t now_ns) override;

  void set_fault(Amt22Fault fault);
  /// Power cycle at `now_ns` (zero setting kept): unavailable for the start-up time.
  void power_on(std::int64_t now_ns);
  [[nodiscard]] std::vector<Amt22Message> log() const;
  [[nodiscard]] std::size_t log_size() const;
  void clear_log();
  /// Counts of the part's position [0, 2^bits) for an angle, before the zero offset.
  [[nodiscard]] std::uint32_t raw_counts(double angle_rad) const noexcept;
  [[nodiscard]] std::uint32_t zero_counts() const;
  [[nodiscard]] const Amt22Emulation& config() const noexcept { return config_; }

 private:
  [[nodiscard]] std::uint32_t check(const SpiSettings& s, std::span<const SpiTransfer> xfers,
                                    std::int64_t now_ns) const noexcept;
  std::uint8_t garbage() noexcept;

  std::function<double(std::int64_t)> angle_;
  Amt22Emulation config_;
  mutable std::mutex mu_;
  Amt22Fault fault_ = Amt22Fault::kNone;
  std::uint16_t last_word_ = 0;
  std::uint16_t stuck_word_ = 0;
  std::uint32_t zero_ = 0;
  std::int64_t ready_ns_ = 0;
  std::int64_t last_end_ns_ = 0;
  bool have_last_ = false;
  std::uint64_t rng_;
  std::vector<Amt22Message> log_;
};

/// Bus time of a message as the controller runs it [ns]: bits / clock + delays.
std::int64_t spi_message_bus_ns(const SpiSettings& settings, std::span<const SpiTransfer> transfers) noexcept;

/// The rig around the encoders: disk profile, plant and the flight controller's
/// DShot delay from a daemon config (the UART delay is the real pty's).
class EncoderRig {
 public:
  explicit EncoderRig(const runtime::DaemonConfig& config);
  /// Rig time 0 = CLOCK_MONOTONIC start_ns; without a start() call, the time of the first query.
  void start(std::int64_t start_ns);
  /// A motor command reached the flight controller at now_ns.
  void command(const protocol::MotorCommand& cmd, std::int64_t now_ns);
  /// Truth at now_ns (the rig is advanced to it; times may not go backwards).
  runtime::WorldTruth truth(std::int64_t now_ns);
  double body_rad(std::int64_t now_ns) { return truth(now_ns).body_rad; }
  double disk_rad(std::int64_t now_ns) { return truth(now_ns).disk_rad; }

 private:
  void advance_locked(std::int64_t now_ns);

  std::mutex mu_;
  sim::MotionProfile disk_;
  sim::DualcopterPlant plant_;
  sim::DelayedFlightController fc_;
  std::int64_t start_ns_ = 0;
  double t_s_ = 0.0;
};

}  // namespace horizon::test
