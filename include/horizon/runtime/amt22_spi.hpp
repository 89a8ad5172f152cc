// horizon/runtime/amt22_spi.hpp — AMT22 absolute encoders over Linux spidev.
//
// One read = one SPI_IOC_MESSAGE of three transfers, mode 0, 8-bit words,
// speed_hz ≤ 2 MHz, cs_change 0 everywhere (docs/encoders.md):
//   [0] no data, delay_usecs 3  — CS low → first clock (t_clk ≥ 2.5 µs)
//   [1] tx 0x00, delay_usecs 3  — between the bytes (t_b ≥ 2.5 µs)
//   [2] tx 0x00, delay_usecs 3  — last clock → CS high (t_r ≥ 3 µs)
// Every word is classified (protocol::amt22_classify: all-ones, all-zeros, bad
// check bits, 12-bit low bits), then checked for a jump faster than the part's
// rated speed and, for the body encoder while the motors are armed, for a word
// frozen longer than encoder.stuck_reads. A rejected word is counted by kind,
// logged (at once, then at most once per second per kind), and the reading is
// invalid: never used as truth. An ioctl error is counted and logged; ENODEV /
// ESHUTDOWN / ENXIO / EBADF (the node vanished), or many errors in a row, close
// the node, which is then reopened and reconfigured every encoder.reopen_s
// until it is back. Angles are unwrapped across turns (shortest step between
// accepted words). read() is synchronous (the bus time is tens of µs; see
// docs/daemon.md), allocation-free and exception-free. Reactor thread only.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <system_error>

#include "horizon/runtime/config.hpp"
#include "horizon/runtime/devices.hpp"

namespace spdlog {
class logger;
}

namespace horizon::runtime {

/// One spidev node configured for the AMT22.
class Amt22Device {
 public:
  /// Opens and configures `path`; on failure `error()` says why (naming the path).
  Amt22Device(const std::string& path, unsigned speed_hz);
  ~Amt22Device();
  Amt22Device(const Amt22Device&) = delete;
  Amt22Device& operator=(const Amt22Device&) = delete;
  [[nodiscard]] bool ok() const noexcept { return fd_ >= 0; }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// Raw 16-bit response word (first byte high); std::error_code on ioctl failure.
  [[nodiscard]] std::error_code read_word(std::uint16_t& word) noexcept;
  /// Opens and configures the node again (after close()); 0 or the errno. Allocation-free.
  int reopen() noexcept;
  void close() noexcept;

 private:
  int open_and_configure(const char** step) noexcept;  // 0 or errno; *step names what failed
  std::string path_;
  int fd_ = -1;
  unsigned speed_hz_;
  std::string error_;
};

/// Checked word → angle [rad] with zero removed and wrapped to (−π, π]; false on a rejected word.
bool amt22_decode_angle(std::uint16_t word, int resolution_bits, double zero_deg, double& angle_rad) noexcept;

/// Why one encoder's word was not used (index into Amt22Encoder's per-kind logs).
enum class Amt22Reject : std::uint8_t {
  kIoError,       ///< the ioctl failed
  kUnavailable,   ///< the node is closed (vanished) and not back yet
  kBadCheckBits,  ///< K1/K0 do not match (or a 12-bit word with its low bits set)
  kAllOnes,       ///< 0xFFFF: MISO floating (part absent, unpowered or starting up)
  kAllZeros,      ///< 0x0000: MISO held low
  kImplausible,   ///< valid check bits, but a jump faster than the part can turn
  kStuck,         ///< the same word for more than encoder.stuck_reads reads while armed
  kCount
};

class Amt22Encoder final : public EncoderSource {
 public:
  /// Throws ConfigError naming encoder.body_device / encoder.disk_device when a node cannot be opened.
  explicit Amt22Encoder(const EncoderSection& config);
  ~Amt22Encoder() override;
  EncoderReading read() noexcept override;
  [[nodiscard]] EncoderCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "amt22"; }
  void set_motors_armed(bool armed) noexcept override { armed_ = armed; }

  /// One encoder on its chip select (public for the tests' view of the state).
  struct Channel {
    Channel(const char* role, const std::string& path, unsigned speed_hz, double zero_deg);
    const char* role;
    Amt22Device dev;
    double zero_rad;
    bool stuck_check = false;  ///< body only
    // unwrapping
    bool have = false;
    std::uint32_t last_counts = 0;  ///< last accepted position [counts]
    std::int64_t acc_counts = 0;    ///< unwrapped position [counts]
    std::int64_t last_ns = 0;       ///< when it was read
    // stuck detection
    std::uint16_t last_word = 0;
    std::uint32_t same_run = 0;  ///< reads in a row with last_word
    bool stuck = false;
    // ioctl failures and reopening
    std::uint32_t errors_in_row = 0;
    std::int64_t next_reopen_ns = 0;
    std::int64_t lost_ns = 0;
    std::int64_t state_logged_ns = std::numeric_limits<std::int64_t>::min() / 2;
    std::uint32_t cycles = 0;  ///< closes not logged yet (a storm of errors)
    int last_errno = 0;
    // rate-limited logs, per fault kind
    std::array<std::uint64_t, static_cast<std::size_t>(Amt22Reject::kCount)> pending{};
    std::array<std::int64_t, static_cast<std::size_t>(Amt22Reject::kCount)> logged_ns{};
    std::array<std::uint64_t, static_cast<std::size_t>(Amt22Reject::kCount)> total{};
    std::array<std::uint16_t, static_cast<std::size_t>(Amt22Reject::kCount)> last_word_of{};
  };

 private:
  bool read_channel(Channel& c, std::int64_t now_ns, double& angle_rad) noexcept;
  void fault(Channel& c, Amt22Reject kind, std::int64_t now_ns, std::uint16_t word = 0) noexcept;
  void flush_logs(Channel& c, std::int64_t now_ns) noexcept;
  void emit(Channel& c, Amt22Reject kind, std::int64_t now_ns) noexcept;
  void lose(Channel& c, std::int64_t now_ns, int err) noexcept;

  EncoderSection config_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<Channel> body_;
  std::unique_ptr<Channel> disk_;
  EncoderCounters counters_;
  bool armed_ = false;
};

}  // namespace horizon::runtime
