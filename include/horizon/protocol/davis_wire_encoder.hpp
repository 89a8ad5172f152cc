// horizon/protocol/davis_wire_encoder.hpp — events and IMU samples → the 16-bit word stream of 0x82.
//
// The encoder half of davis_wire.hpp (which includes this header): DAVIS rows and columns, or
// DVXplorer columns, group addresses and 8-pixel groups (WireFormat), with the common
// timestamps, wraps and IMU words. Byte-exact round trip with DavisWireDecoder.
// Freestanding: std only, no heap, no exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "horizon/protocol/davis_wire.hpp"

namespace horizon::protocol {

struct EncodeResult {
  std::size_t items_consumed = 0;  ///< events (or IMU samples) fully encoded
  std::size_t bytes_written = 0;
  std::size_t skipped = 0;  ///< events outside the 12-bit address range
};

/// Stateful encoder: events (any time order) → the word stream the decoder
/// reads back to identical events. Emits a timestamp reset first (as the
/// device does), wrap words to reach each event's time, a timestamp word when
/// the low 15 bits change, a row word when the row changes, then the column
/// word. A time step backwards is encoded as a reset followed by wraps, so the
/// round trip stays exact even for unordered input.
class DavisWireEncoder {
 public:
  constexpr explicit DavisWireEncoder(WireFormat format = WireFormat::kDavis) noexcept : format_(format) {}

  /// Worst-case bytes for one event whose time jump needs `wrap_words` wraps.
  static constexpr std::size_t kMaxFixedWordsPerEvent = 5;  // reset, ts, Y, X (+1 spare)

  /// Encodes as many events as fit in `out`; stops before an event whose
  /// words would not fit. Events with x/y beyond 4095 or negative are skipped.
  template <class E>
  EncodeResult encode(std::span<const E> events, std::span<std::byte> out) noexcept {
    if (format_ == WireFormat::kDvxplorer) return encode_dvx(events, out);
    EncodeResult r;
    for (const E& e : events) {
      if (e.x < 0 || e.y < 0 || e.x > 0x0FFF || e.y > 0x0FFF) {
        ++r.items_consumed;
        ++r.skipped;
        continue;
      }
      if (!emit_time(static_cast<std::int64_t>(e.t_us), out, r)) return r;
      const std::size_t need = (static_cast<int>(e.y) != last_y_ ? 2u : 0u) + 2u;
      if (r.bytes_written + need > out.size()) return r;
      if (static_cast<int>(e.y) != last_y_) {
        put(wire::word(wire::kCodeY, static_cast<std::uint16_t>(e.y)), out, r);
        last_y_ = e.y;
      }
      put(wire::word(e.polarity ? wire::kCodeXOn : wire::kCodeXOff, static_cast<std::uint16_t>(e.x)), out, r);
      ++r.items_consumed;
    }
    return r;
  }

  /// Encodes IMU samples (all three sensors, with their scale byte) at their time.
  EncodeResult encode_imu(std::span<const WireImuSample> samples, std::span<std::byte> out) noexcept {
    EncodeResult r;
    for (const auto& s : samples) {
      if (!emit_time(s.t_us, out, r)) return r;
      constexpr std::size_t kWords = 1 + 1 + 14 + 1;
      if (r.bytes_written + 2 * kWords > out.size()) return r;
      put(wire::word(wire::kCodeSpecial, wire::kSpecialImuStart), out, r);
      const bool dvx = format_ == WireFormat::kDvxplorer;
      const auto scale = static_cast<std::uint16_t>(dvx ? 0xE0 | ((s.accel_scale & 3) << 3) | (s.gyro_scale & 7)
                                                        : 0xE0 | ((s.accel_scale & 3) << 2) | (s.gyro_scale & 3));
      put(wire::word(wire::kCodeMisc8, static_cast<std::uint16_t>(0x300 | scale)), out, r);
      auto be = [&](std::int16_t v) {
        const auto u = static_cast<std::uint16_t>(v);
        put(wire::word(wire::kCodeMisc8, static_cast<std::uint16_t>(u >> 8)), out, r);
        put(wire::word(wire::kCodeMisc8, static_cast<std::uint16_t>(u & 0xFF)), out, r);
      };
      const std::size_t first = dvx ? 1 : 0, second = dvx ? 0 : 1;  // the DVXplorer sends Y first
      be(s.accel_raw[first]);
      be(s.accel_raw[second]);
      be(s.accel_raw[2]);
      be(s.temperature_raw);
      be(s.gyro_raw[first]);
      be(s.gyro_raw[second]);
      be(s.gyro_raw[2]);
      put(wire::word(wire::kCodeSpecial, wire::kSpecialImuEnd), out, r);
      ++r.items_consumed;
    }
    return r;
  }

  /// Bytes needed to bring the stream to time t_us (wraps, reset, timestamp).
  [[nodiscard]] constexpr std::size_t time_bytes(std::int64_t t_us) const noexcept {
    std::size_t words = 0;
    std::int64_t base = base_us_;
    if (!started_ || t_us < current_us_) {
      ++words;
      base = 0;
    }
    const std::int64_t target = t_us & ~std::int64_t{0x7FFF};
    if (target > base) {
      const std::int64_t units = (target - base) / wire::kWrapAdd;
      words += static_cast<std::size_t>((units + wire::kMaxWrapCount - 1) / wire::kMaxWrapCount);
    }
    return 2 * (words + 1);
  }

  constexpr void reset_state() noexcept {
    started_ = false;
    base_us_ = 0;
    current_us_ = 0;
    last_y_ = -1;
    last_x_ = -1;
    group_ = -1;
  }

 private:
  // DVXplorer: a column word when the column changes, a group-address word (the event's group
  // as the first group, the second at offset 0) when the group changes, then a first-group word;
  // the following events of the same time, column, group and polarity at higher rows join that
  // word (the decoder hands a word's events out by row, so the order stays exact).
  template <class E>
  EncodeResult encode_dvx(std::span<const E> events, std::span<std::byte> out) noexcept {
    EncodeResult r;
    std::size_t i = 0;
    while (i < events.size()) {
      const E& e = events[i];
      if (e.x < 0 || e.y < 0 || e.x > 0x03FF || e.y >= 64 * 8) {
        ++r.items_consumed;
        ++r.skipped;
        ++i;
        continue;
      }
      if (!emit_time(static_cast<std::int64_t>(e.t_us), out, r)) return r;
      const int group = static_cast<int>(e.y) / 8;
      const std::size_t need = (static_cast<int>(e.x) != last_x_ ? 2u : 0u) + (group != group_ ? 2u : 0u) + 2u;
      if (r.bytes_written + need > out.size()) return r;
      if (static_cast<int>(e.x) != last_x_) {
        put(wire::word(wire::kDvxColumn, static_cast<std::uint16_t>(e.x)), out, r);
        last_x_ = e.x;
      }
      if (group != group_) {
        put(wire::word(wire::kDvxGroupAddress, static_cast<std::uint16_t>(group)), out, r);
        group_ = group;
      }
      auto bits = static_cast<std::uint16_t>(1U << (e.y % 8));
      int top = static_cast<int>(e.y) % 8;
      std::size_t j = i + 1;
      for (; j < events.size(); ++j) {
        const E& n = events[j];
        if (n.t_us != e.t_us || n.x != e.x || n.y < 0 || static_cast<int>(n.y) / 8 != group ||
            static_cast<int>(n.y) % 8 <= top || static_cast<bool>(n.polarity) != static_cast<bool>(e.polarity))
          break;
        top = static_cast<int>(n.y) % 8;
        bits = static_cast<std::uint16_t>(bits | (1U << top));
      }
      put(wire::word(wire::kDvxGroup1, static_cast<std::uint16_t>(bits | (e.polarity ? 0 : 0x100))), out, r);
      r.items_consumed += j - i;
      i = j;
    }
    return r;
  }

  static void put(std::uint16_t w, std::span<std::byte> out, EncodeResult& r) noexcept {
    out[r.bytes_written++] = static_cast<std::byte>(w & 0xFF);
    out[r.bytes_written++] = static_cast<std::byte>(w >> 8);
  }

  // Brings the stream time to t_us; false if out has no room (state stays
  // consistent with what was written, so a later call resumes correctly).
  bool emit_time(std::int64_t t_us, std::span<std::byte> out, EncodeResult& r) noexcept {
    if (t_us < 0) t_us = 0;
    if (!started_ || t_us < current_us_) {
      if (r.bytes_written + 2 > out.size()) return false;
      put(wire::word(wire::kCodeSpecial, wire::kSpecialReset), out, r);
      started_ = true;
      base_us_ = 0;
      current_us_ = 0;
    }
    const std::int64_t target = t_us & ~std::int64_t{0x7FFF};
    while (base_us_ < target) {
      if (r.bytes_written + 2 > out.size()) return false;
      std::int64_t units = (target - base_us_) / wire::kWrapAdd;
      if (units > wire::kMaxWrapCount) units = wire::kMaxWrapCount;
      put(wire::word(wire::kCodeWrap, static_cast<std::uint16_t>(units)), out, r);
      base_us_ += units * wire::kWrapAdd;
      current_us_ = base_us_;
    }
    if (t_us != current_us_) {
      if (r.bytes_written + 2 > out.size()) return false;
      put(static_cast<std::uint16_t>(wire::kTimestampFlag | (t_us & 0x7FFF)), out, r);
      current_us_ = t_us;
    }
    return true;
  }

  WireFormat format_ = WireFormat::kDavis;
  bool started_ = false;
  std::int64_t base_us_ = 0;
  std::int64_t current_us_ = 0;
  int last_y_ = -1;
  int last_x_ = -1;  // DVXplorer column and group
  int group_ = -1;
};

}  // namespace horizon::protocol
