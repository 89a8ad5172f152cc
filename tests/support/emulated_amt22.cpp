// tests/support/emulated_amt22.cpp — the AMT22 on the wire, its timing rules, and the rig.
#include "emulated_amt22.hpp"

#include <linux/spi/spidev.h>

#include <algorithm>
#include <cmath>

#include "horizon/protocol/amt22.hpp"
#include "horizon/units.hpp"

namespace horizon::test {
namespace hp = horizon::protocol;

std::string amt22_violation_names(std::uint32_t mask) {
  static constexpr std::pair<std::uint32_t, const char*> kNames[] = {
      {kViolationMode, "mode"},      {kViolationLsbFirst, "lsb_first"}, {kViolationBitsPerWord, "bits_per_word"},
      {kViolationSpeed, "speed"},    {kViolationCsSetup, "cs_setup"},   {kViolationByteGap, "byte_gap"},
      {kViolationCsHold, "cs_hold"}, {kViolationCsHigh, "cs_high"},     {kViolationCsChange, "cs_change"},
      {kViolationLength, "length"},  {kViolationWidth, "width"}};
  std::string s;
  for (const auto& [bit, name] : kNames) {
    if ((mask & bit) == 0) continue;
    if (!s.empty()) s += ",";
    s += name;
  }
  return s.empty() ? "none" : s;
}

std::int64_t spi_message_bus_ns(const SpiSettings& settings, std::span<const SpiTransfer> transfers) noexcept {
  (void)settings;
  std::int64_t ns = 0;
  for (const SpiTransfer& x : transfers) {
    if (x.len > 0 && x.speed_hz > 0) {
      ns += (static_cast<std::int64_t>(x.len) * 8 * 1'000'000'000 + x.speed_hz - 1) / x.speed_hz;
    }
    ns += static_cast<std::int64_t>(x.delay_usecs) * 1000;
  }
  return ns;
}

EmulatedAmt22::EmulatedAmt22(std::function<double(std::int64_t)> angle, Amt22Emulation config)
    : angle_(std::move(angle)), config_(config), rng_(config.seed * 0x9E3779B97F4A7C15ULL + 1) {
  ready_ns_ = config_.power_on_ns + hp::kAmt22StartupNs;
  log_.reserve(1 << 15);
}

std::uint8_t EmulatedAmt22::garbage() noexcept {
  rng_ ^= rng_ >> 12;
  rng_ ^= rng_ << 25;
  rng_ ^= rng_ >> 27;
  return static_cast<std::uint8_t>((rng_ * 0x2545F4914F6CDD1DULL) >> 56);
}

std::uint32_t EmulatedAmt22::raw_counts(double angle_rad) const noexcept {
  const std::int64_t n = std::int64_t{1} << config_.resolution_bits;
  const auto c = static_cast<std::int64_t>(std::floor(angle_rad / (2.0 * units::kPi) * static_cast<double>(n)));
  return static_cast<std::uint32_t>(((c % n) + n) % n);
}

std::uint32_t EmulatedAmt22::zero_counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return zero_;
}

void EmulatedAmt22::set_fault(Amt22Fault fault) {
  std::lock_guard<std::mutex> lock(mu_);
  if (fault == Amt22Fault::kStuck && fault_ != Amt22Fault::kStuck) stuck_word_ = last_word_;
  fault_ = fault;
}

void EmulatedAmt22::power_on(std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  ready_ns_ = now_ns + hp::kAmt22StartupNs;
  have_last_ = false;
}

std::vector<Amt22Message> EmulatedAmt22::log() const {
  std::lock_guard<std::mutex> lock(mu_);
  return log_;
}

std::size_t EmulatedAmt22::log_size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return log_.size();
}

void EmulatedAmt22::clear_log() {
  std::lock_guard<std::mutex> lock(mu_);
  log_.clear();
}

std::uint32_t EmulatedAmt22::check(const SpiSettings& s, std::span<const SpiTransfer> xfers,
                                   std::int64_t now_ns) const noexcept {
  std::uint32_t v = 0;
  if ((s.mode & (SPI_CPOL | SPI_CPHA | SPI_CS_HIGH | SPI_3WIRE)) != 0) v |= kViolationMode;
  if ((s.mode & SPI_LSB_FIRST) != 0) v |= kViolationLsbFirst;
  // Locate the data bytes: (transfer index, byte index within it) of byte 0 and 1.
  int first = -1, second = -1, last = -1;
  std::uint32_t bytes = 0;
  for (std::size_t i = 0; i < xfers.size(); ++i) {
    const SpiTransfer& x = xfers[i];
    if (x.cs_change) v |= kViolationCsChange;
    if (x.len == 0) continue;
    if (x.bits_per_word != 8) v |= kViolationBitsPerWord;
    if (x.speed_hz > hp::kAmt22MaxClockHz) v |= kViolationSpeed;
    if (x.tx_nbits > 1 || x.rx_nbits > 1) v |= kViolationWidth;
    if (first < 0) first = static_cast<int>(i);
    if (bytes < 2 && bytes + x.len >= 2) second = static_cast<int>(i);
    bytes += x.len;
    last = static_cast<int>(i);
  }
  if (bytes != 2) v |= kViolationLength;
  if (first < 0) return v | kViolationLength;
  const auto delay_ns = [&](std::size_t i) { return static_cast<std::int64_t>(xfers[i].delay_usecs) * 1000; };
  // t_clk: the controller's own set-up plus the delays of zero-length transfers before the first byte.
  std::int64_t lead = config_.controller_cs_setup_ns;
  for (int i = 0; i < first; ++i) lead += delay_ns(static_cast<std::size_t>(i));
  if (lead < hp::kAmt22CsToClockNs) v |= kViolationCsSetup;
  // t_b: inside one transfer only a word delay the controller honours separates the bytes.
  if (second >= 0) {
    std::int64_t gap = 0;
    if (second == first) {
      gap = config_.controller_word_delay ? static_cast<std::int64_t>(xfers[first].word_delay_usecs) * 1000 : 0;
    } else {
      for (int i = first; i < second; ++i) gap += delay_ns(static_cast<std::size_t>(i));
    }
    if (gap < hp::kAmt22ByteGapNs) v |= kViolationByteGap;
  }
  // t_r: after the last data byte, its transfer's delay and any zero-length transfers after it.
  std::int64_t hold = 0;
  for (std::size_t i = static_cast<std::size_t>(last); i < xfers.size(); ++i) hold += delay_ns(i);
  if (hold < hp::kAmt22ClockToCsNs) v |= kViolationCsHold;
  // t_cs: CS high long enough since the previous read ended.
  if (have_last_ && now_ns - last_end_ns_ < hp::kAmt22CsHighNs) v |= kViolationCsHigh;
  return v;
}

int EmulatedAmt22::message(const SpiSettings& settings, std::span<SpiTransfer> transfers, std::int64_t now_ns) {
  const double angle = angle_ ? angle_(now_ns) : 0.0;
  std::lock_guard<std::mutex> lock(mu_);
  Amt22Message m;
  m.t_ns = now_ns;
  m.angle_rad = angle;
  m.violations = check(settings, transfers, now_ns);
  m.fault = fault_;
  m.busy = now_ns < ready_ns_;
  const std::uint32_t n = 1U << config_.resolution_bits;
  const std::uint32_t counts = (raw_counts(angle) + n - zero_) % n;
  m.truth = hp::amt22_position_word(counts, config_.resolution_bits);
  std::uint16_t word = m.truth;
  switch (fault_) {
    case Amt22Fault::kNone: break;
    case Amt22Fault::kBadCheckBits: word = static_cast<std::uint16_t>(word ^ 0x4000U); break;
    case Amt22Fault::kStuck: word = stuck_word_; break;
    case Amt22Fault::kAllOnes: word = 0xFFFF; break;
    case Amt22Fault::kAllZeros: word = 0x0000; break;
  }
  if (m.busy) word = 0xFFFF;  // the part does not drive MISO while it starts up
  // MISO byte by byte; MOSI's second byte is the command.
  std::uint32_t k = 0;
  std::uint8_t mosi[2] = {0, 0}, miso[2] = {0, 0};
  for (SpiTransfer& x : transfers) {
    for (std::uint32_t b = 0; b < x.len; ++b, ++k) {
      std::uint8_t out = 0xFF;
      if (m.violations != 0 && !m.busy) {
        out = garbage();
      } else if (k == 0) {
        out = static_cast<std::uint8_t>(word >> 8U);
      } else if (k == 1) {
        out = static_cast<std::uint8_t>(word & 0xFFU);
      }
      if (!x.rx.empty()) x.rx[b] = out;
      if (k < 2) {
        mosi[k] = x.tx.empty() ? 0 : x.tx[b];
        miso[k] = out;
      }
    }
  }
  m.command = mosi[1];
  m.sent = hp::amt22_word(miso[0], miso[1]);
  // Commands take effect only from a well-formed read of a part that is up.
  if (m.violations == 0 && !m.busy) {
    if (m.command == hp::kAmt22SetZero) {
      zero_ = raw_counts(angle);
      ready_ns_ = now_ns + hp::kAmt22StartupNs;
    } else if (m.command == hp::kAmt22Reset) {
      ready_ns_ = now_ns + hp::kAmt22StartupNs;
    }
    last_word_ = word;
  }
  have_last_ = true;
  last_end_ns_ = now_ns + spi_message_bus_ns(settings, transfers);
  log_.push_back(m);
  return 0;
}

// ---- the rig ----

EncoderRig::EncoderRig(const runtime::DaemonConfig& config)
    : disk_(runtime::disk_profile_spec(config.scene)), plant_(runtime::plant_config(config)), fc_([] {
        sim::FlightControllerConfig f;
        f.uart_delay_us = 0.0;  // the frames cross a real pty
        return f;
      }()) {
  plant_.set_kinematic(config.scene.initial_body_deg * units::kRadPerDeg, 0.0);
}

void EncoderRig::start(std::int64_t start_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  start_ns_ = start_ns;
  t_s_ = 0.0;
}

void EncoderRig::advance_locked(std::int64_t now_ns) {
  if (start_ns_ == 0) start_ns_ = now_ns;  // not started: rig time 0 is the first query
  const double t1 = static_cast<double>(now_ns - start_ns_) * 1e-9;
  if (t1 <= t_s_) return;
  sim::step_plant(plant_, fc_, t_s_, t1);  // ≤ 100 µs sub-steps, the controller's output held
  t_s_ = t1;
}

void EncoderRig::command(const protocol::MotorCommand& cmd, std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  advance_locked(now_ns);
  fc_.command(static_cast<std::int64_t>(std::llround(t_s_ * 1e6)), cmd);
}

runtime::WorldTruth EncoderRig::truth(std::int64_t now_ns) {
  std::lock_guard<std::mutex> lock(mu_);
  advance_locked(now_ns);
  const sim::MotionSample d = disk_.at(t_s_);
  return {plant_.state().angle_rad, plant_.state().rate_rad_s, d.angle_rad, d.rate_rad_s};
}

}  // namespace horizon::test
