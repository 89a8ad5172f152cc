// horizon/runtime/amt22_spi.hpp — AMT22 absolute encoders over Linux spidev.
//
// One read = one SPI_IOC_MESSAGE of two one-byte transfers (0x00, 0x00),
// delay_usecs 3 after each (t_b, t_r), mode 0, ≤ 2 MHz, cs_change 0
// (hardware.md §3–4). The K1/K0 check bits are validated with
// protocol::amt22_position; failed ioctls and bad check bits are counted and
// the reading is marked invalid (never used as truth). The ioctl is
// synchronous (≈ 16 µs of bus time at 2 MHz plus driver overhead); see
// docs/daemon.md for the helper-thread plan if it does not fit the tick.
// Reactor thread only.
#pragma once

#include <cstdint>
#include <string>
#include <system_error>

#include "horizon/runtime/config.hpp"
#include "horizon/runtime/devices.hpp"

namespace horizon::runtime {

/// One opened spidev node configured for the AMT22.
class Amt22Device {
 public:
  /// Opens and configures `path`; on failure `error()` says why (naming the path).
  Amt22Device(const std::string& path, unsigned speed_hz);
  ~Amt22Device();
  Amt22Device(const Amt22Device&) = delete;
  Amt22Device& operator=(const Amt22Device&) = delete;
  [[nodiscard]] bool ok() const noexcept { return fd_ >= 0; }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  /// Raw 16-bit response word (first byte high); std::error_code on ioctl failure.
  [[nodiscard]] std::error_code read_word(std::uint16_t& word) noexcept;

 private:
  int fd_ = -1;
  unsigned speed_hz_;
  std::string error_;
};

/// Checked word → angle [rad] with zero removed and wrapped to (−π, π]; false on bad check bits.
bool amt22_decode_angle(std::uint16_t word, int resolution_bits, double zero_deg, double& angle_rad) noexcept;

class Amt22Encoder final : public EncoderSource {
 public:
  /// Throws ConfigError naming encoder.body_device / encoder.disk_device when a node cannot be opened.
  explicit Amt22Encoder(const EncoderSection& config);
  EncoderReading read() noexcept override;
  [[nodiscard]] EncoderCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "amt22"; }

 private:
  EncoderSection config_;
  Amt22Device body_;
  std::unique_ptr<Amt22Device> disk_;
  EncoderCounters counters_;
  EncoderReading last_;
};

}  // namespace horizon::runtime
