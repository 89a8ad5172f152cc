// tests/support/umockdev_spidev.hpp — a Linux spidev node emulated under umockdev.
//
// SpidevNode is an IoctlHandler that speaks the spidev ioctl ABI the way the
// kernel's spidev driver does (include/uapi/linux/spi/spidev.h):
// SPI_IOC_{RD,WR}_MODE / _MODE32 / _LSB_FIRST / _BITS_PER_WORD / _MAX_SPEED_HZ
// and SPI_IOC_MESSAGE(n), plus half-duplex read()/write(). Device settings
// persist across opens (they belong to the spi_device, not to the file). Each
// message is handed, with every transfer's effective parameters (speed_hz and
// bits_per_word defaulted from the device like the SPI core does), to the
// SpiChip on that chip select, which decides what comes back on MISO.
//
// Faults a test can inject at this level: ioctl errors (fail_messages, e.g.
// EIO) and the device vanishing (set_present(false): files opened before get
// ESHUTDOWN for every call, as spidev does after its spi_device is removed; a
// new open needs the node back in the testbed). SpiChip and SpiTransfer need no
// libumockdev: chip models are plain, unit-testable classes.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <span>
#include <vector>

#include "umockdev_testbed.hpp"

namespace horizon::test {

/// Device-wide spidev settings (what SPI_IOC_WR_* set).
struct SpiSettings {
  std::uint32_t mode = 0;                   ///< SPI_CPHA | SPI_CPOL | SPI_CS_HIGH | SPI_LSB_FIRST ...
  std::uint8_t bits_per_word = 8;           ///< 0 on the ABI means 8
  std::uint32_t max_speed_hz = 10'000'000;  ///< the device-tree default until a program sets it
};

/// One transfer of a message, as the controller runs it.
struct SpiTransfer {
  std::span<const std::uint8_t> tx;  ///< empty: no tx buffer (zeros are clocked out)
  std::span<std::uint8_t> rx;        ///< empty: no rx buffer (MISO is discarded)
  std::uint32_t len = 0;             ///< bytes (0 = a pure delay, CS held)
  std::uint32_t speed_hz = 0;        ///< effective (the device's max when the transfer gave 0)
  std::uint8_t bits_per_word = 8;    ///< effective (the device's when the transfer gave 0)
  std::uint16_t delay_usecs = 0;     ///< after the last bit, before CS changes / the next transfer
  std::uint8_t word_delay_usecs = 0;
  bool cs_change = false;
  std::uint8_t tx_nbits = 0, rx_nbits = 0;
  std::uint32_t requested_speed_hz = 0;  ///< as the program passed it
  std::uint8_t requested_bits_per_word = 0;
};

/// The part on one chip select.
class SpiChip {
 public:
  virtual ~SpiChip() = default;
  /// One message (CS asserted at its start). Fill rx buffers; return 0 or a
  /// negative errno to fail the ioctl. now_ns = CLOCK_MONOTONIC at arrival.
  virtual int message(const SpiSettings& settings, std::span<SpiTransfer> transfers, std::int64_t now_ns) = 0;
};

class SpidevNode final : public IoctlHandler {
 public:
  explicit SpidevNode(SpiChip& chip, SpiSettings defaults = {});

  bool ioctl(const IoctlCall& call) override;
  bool read(const IoctlCall& call) override;
  bool write(const IoctlCall& call) override;
  void connected(const void* client) override;
  void vanished(const void* client) override;

  /// false: the spi_device is gone (files open now fail with ESHUTDOWN forever);
  /// true: a new spi_device with default settings (new opens work).
  void set_present(bool present);
  /// The next `count` messages (or read/write) fail with `err` (count < 0: until cleared with count 0).
  void fail_messages(int err, int count);

  struct Stats {
    std::uint64_t messages = 0;  ///< SPI_IOC_MESSAGE calls run by the chip
    std::uint64_t failed = 0;    ///< answered with an injected error
    std::uint64_t stale = 0;     ///< calls on a file opened before the device vanished
    std::uint64_t opens = 0, closes = 0;
    std::uint64_t other_ioctls = 0;  ///< settings reads/writes
  };
  [[nodiscard]] Stats stats() const;
  [[nodiscard]] SpiSettings settings() const;

 private:
  bool check_client(const IoctlCall& call);  // completes with ESHUTDOWN when stale
  bool injected_failure(const IoctlCall& call);
  bool run_message(const IoctlCall& call, unsigned count);
  bool run_half_duplex(const IoctlCall& call, bool is_read);

  SpiChip& chip_;
  SpiSettings defaults_;
  mutable std::mutex mu_;
  SpiSettings settings_;
  bool present_ = true;
  std::uint64_t generation_ = 0;
  std::map<const void*, std::uint64_t> clients_;  // open file → generation it was opened in
  int fail_err_ = 0;
  int fail_count_ = 0;
  Stats stats_;
};

}  // namespace horizon::test
