// horizon/protocol/davis_wire.hpp — DAVIS (FPGA logic v18) USB bulk-stream codec.
//
// Decodes the 16-bit little-endian word stream of endpoint 0x82 into polarity
// events (top-left origin, 64-bit µs time) and IMU samples, and encodes events
// back into a byte-exact stream, so recordings round-trip exactly. The format:
// docs/davis-protocol.md, "The event stream on 0x82".
// Freestanding: std only, no heap, no exceptions; output goes into caller
// buffers. State persists across transfers (row address, time base, odd byte,
// partial IMU sample). One decoder per stream; not thread-safe.
//
// Two formats share the words (WireFormat): the DAVIS family's (a row word, then one column
// word per event) and the DVXplorer's (a column word, a group-address word naming two 8-row
// groups, then group words carrying up to 8 events of one polarity each, bit i = row group·8+i).
// Timestamps, wraps, specials and the IMU bytes are common; the IMU's scale byte differs.
//
// Odd-length rule: a transfer with an odd byte count leaves one byte pending.
// With OddBytePolicy::kCarry (default) that byte becomes the low byte of the
// first word of the next decode() call; with kDrop it is discarded (libcaer's
// behaviour). Either way the odd transfer is counted as kOddLength.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

namespace horizon::protocol {

/// Protocol violations counted by the decoder (never thrown).
enum class WireViolation : std::uint8_t {
  kOddLength = 0,     ///< a transfer ended on an odd byte
  kYOutOfRange,       ///< row address ≥ height (ignored, last Y kept)
  kXOutOfRange,       ///< column address ≥ width (event dropped)
  kXWithoutY,         ///< column word before any valid row word (dropped)
  kRowOnly,           ///< row word followed by another row word (earlier row dropped)
  kNonMonotonicTime,  ///< timestamp word went backwards without a reset
  kReservedSpecial,   ///< special event 0 (reserved)
  kUnknownSpecial,    ///< special event number not defined for logic v18
  kImuMalformed,      ///< IMU end without the expected data bytes, or stray IMU bytes
  kCount
};

/// Short stable name for a violation kind (for logs/JSON).
constexpr const char* to_string(WireViolation v) noexcept {
  switch (v) {
    case WireViolation::kOddLength: return "odd_length";
    case WireViolation::kYOutOfRange: return "y_out_of_range";
    case WireViolation::kXOutOfRange: return "x_out_of_range";
    case WireViolation::kXWithoutY: return "x_without_y";
    case WireViolation::kRowOnly: return "row_only";
    case WireViolation::kNonMonotonicTime: return "non_monotonic_time";
    case WireViolation::kReservedSpecial: return "reserved_special";
    case WireViolation::kUnknownSpecial: return "unknown_special";
    case WireViolation::kImuMalformed: return "imu_malformed";
    case WireViolation::kCount: break;
  }
  return "?";
}

inline constexpr std::size_t kWireViolationKinds = static_cast<std::size_t>(WireViolation::kCount);

struct WireCounters {
  std::array<std::uint64_t, kWireViolationKinds> violations{};
  std::uint64_t words = 0;
  std::uint64_t events = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t timestamp_resets = 0;
  std::uint64_t wrap_words = 0;
  std::uint64_t aps_words = 0;        ///< code 4, skipped
  std::uint64_t misc_words = 0;       ///< codes 5/6 other than IMU bytes, skipped
  std::uint64_t external_events = 0;  ///< specials 2..4, 16, 17

  [[nodiscard]] std::uint64_t operator[](WireViolation v) const noexcept {
    return violations[static_cast<std::size_t>(v)];
  }
  [[nodiscard]] std::uint64_t total_violations() const noexcept {
    std::uint64_t s = 0;
    for (auto v : violations) s += v;
    return s;
  }
};

/// The event format of the stream (docs/davis-protocol.md).
enum class WireFormat : std::uint8_t { kDavis, kDvxplorer };

/// Raw IMU sample as sent by the camera (InvenSense register values on a DAVIS, Bosch on a
/// DVXplorer) + scales.
struct WireImuSample {
  std::int64_t t_us = 0;
  std::array<std::int16_t, 3> accel_raw{};  ///< X, Y, Z
  std::int16_t temperature_raw = 0;
  std::array<std::int16_t, 3> gyro_raw{};  ///< X, Y, Z
  std::uint8_t accel_scale = 1;            ///< 0..3 → ±2/4/8/16 g (libcaer default 1)
  std::uint8_t gyro_scale = 1;             ///< 0..3 → ±250/500/1000/2000 °/s (default 1)
  std::uint8_t sensors = 0x7;              ///< bit 2 accel, bit 1 gyro, bit 0 temperature
  /// A DVXplorer's Bosch IMU: gyro_scale 0..4 → ±2000/1000/500/250/125 °/s, temperature raw/512 + 23 °C.
  bool bosch = false;

  [[nodiscard]] double accel_g(int axis) const noexcept {
    return accel_raw[static_cast<std::size_t>(axis)] / (16384.0 / (1 << accel_scale));
  }
  [[nodiscard]] double gyro_dps(int axis) const noexcept {
    if (bosch) return gyro_raw[static_cast<std::size_t>(axis)] / (16.4 * (1 << gyro_scale));
    return gyro_raw[static_cast<std::size_t>(axis)] / (131.0 / (1 << gyro_scale));
  }
  [[nodiscard]] double temperature_c() const noexcept {
    return bosch ? temperature_raw / 512.0 + 23.0 : temperature_raw / 340.0 + 35.0;
  }
};

enum class OddBytePolicy : std::uint8_t { kCarry, kDrop };

struct DecodeResult {
  std::size_t bytes_consumed = 0;  ///< < input size only if an output span filled up
  std::size_t events = 0;          ///< events written to the output span
  std::size_t imu_samples = 0;     ///< IMU samples written
  [[nodiscard]] bool output_full(std::size_t input_size) const noexcept { return bytes_consumed < input_size; }
};

namespace wire {
inline constexpr std::uint16_t kTimestampFlag = 0x8000;
inline constexpr std::int64_t kWrapAdd = 0x8000;  ///< µs per wrap unit
inline constexpr std::uint16_t kMaxWrapCount = 0x0FFF;
inline constexpr std::uint16_t kCodeSpecial = 0, kCodeY = 1, kCodeXOff = 2, kCodeXOn = 3, kCodeAps = 4, kCodeMisc8 = 5,
                               kCodeMisc10 = 6, kCodeWrap = 7;
inline constexpr std::uint16_t kSpecialReset = 1, kSpecialImuStart = 5, kSpecialImuEnd = 7;
/// DVXplorer codes: column (bits 0-9, bit 11 start of frame), group words (code 3: the first
/// group, code 2: the second; bits 0-7 presence, bit 8 set = OFF), group address (bits 0-5 the
/// first group, bits 6-10 the second's offset from it, bit 11 the offset's sign).
inline constexpr std::uint16_t kDvxColumn = 1, kDvxGroup2 = 2, kDvxGroup1 = 3, kDvxGroupAddress = 4;
constexpr std::uint16_t word(std::uint16_t code, std::uint16_t data) noexcept {
  return static_cast<std::uint16_t>((code << 12) | (data & 0x0FFF));
}
}  // namespace wire

/// Stateful decoder. Event type E needs members t_us, x, y, polarity.
class DavisWireDecoder {
 public:
  constexpr DavisWireDecoder(std::uint16_t width, std::uint16_t height, OddBytePolicy odd = OddBytePolicy::kCarry,
                             WireFormat format = WireFormat::kDavis) noexcept
      : width_(width), height_(height), odd_(odd), format_(format) {}

  /// Decodes one transfer. Writes at most out.size() events and imu_out.size()
  /// IMU samples; if either fills, stops early and reports bytes_consumed so
  /// the caller can call again with the remaining bytes (resume is exact).
  /// IMU samples are dropped (still counted) when imu_out is empty.
  template <class E>
  DecodeResult decode(std::span<const std::byte> in, std::span<E> out, std::span<WireImuSample> imu_out = {}) noexcept {
    DecodeResult r;
    std::size_t i = 0;
    const std::size_t n = in.size();
    if (have_pending_ && n > 0) {
      if (!room(r, out, imu_out)) return r;
      const auto w = static_cast<std::uint16_t>(pending_ | (std::to_integer<std::uint16_t>(in[0]) << 8));
      have_pending_ = false;
      i = 1;
      step(w, out, imu_out, r);
    }
    const std::byte* p = in.data();
    // Hot loop: plain words; the room check is cheap (two compares).
    while (i + 1 < n) {
      if (!room(r, out, imu_out)) {
        r.bytes_consumed = i;
        return r;
      }
      const auto w = static_cast<std::uint16_t>(std::to_integer<std::uint16_t>(p[i]) |
                                                (std::to_integer<std::uint16_t>(p[i + 1]) << 8));
      i += 2;
      step(w, out, imu_out, r);
    }
    if (i < n) {  // odd trailing byte
      ++counters_.violations[static_cast<std::size_t>(WireViolation::kOddLength)];
      if (odd_ == OddBytePolicy::kCarry) {
        pending_ = std::to_integer<std::uint16_t>(p[i]);
        have_pending_ = true;
      }
      i = n;
    }
    r.bytes_consumed = i;
    return r;
  }

  /// Forgets all stream state (not the counters): as after a device restart.
  constexpr void reset_state() noexcept {
    base_us_ = 0;
    current_us_ = 0;
    last_y_ = -1;
    y_used_ = true;
    have_pending_ = false;
    imu_active_ = false;
    last_x_ = -1;
    group1_ = -1;
    group2_ = -1;
  }

  [[nodiscard]] constexpr const WireCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] constexpr std::int64_t current_time_us() const noexcept { return current_us_; }
  [[nodiscard]] constexpr bool has_pending_byte() const noexcept { return have_pending_; }
  [[nodiscard]] constexpr std::uint16_t width() const noexcept { return width_; }
  [[nodiscard]] constexpr std::uint16_t height() const noexcept { return height_; }
  [[nodiscard]] constexpr WireFormat format() const noexcept { return format_; }

 private:
  template <class E>
  constexpr bool room(const DecodeResult& r, std::span<E> out, std::span<WireImuSample> imu_out) const noexcept {
    // An IMU-end word needs one IMU slot only if the caller asked for IMU output; a DVXplorer
    // group word up to 8 event slots.
    const std::size_t need = format_ == WireFormat::kDvxplorer ? 8 : 1;
    return r.events + need <= out.size() && (imu_out.empty() || r.imu_samples < imu_out.size());
  }

  void count(WireViolation v) noexcept { ++counters_.violations[static_cast<std::size_t>(v)]; }

  template <class E>
  void step(std::uint16_t w, std::span<E> out, std::span<WireImuSample> imu_out, DecodeResult& r) noexcept {
    ++counters_.words;
    if (w & wire::kTimestampFlag) {
      const std::int64_t t = base_us_ + (w & 0x7FFF);
      if (t < current_us_) count(WireViolation::kNonMonotonicTime);
      current_us_ = t;
      return;
    }
    const std::uint16_t code = (w >> 12) & 0x7;
    const std::uint16_t data = w & 0x0FFF;
    if (format_ == WireFormat::kDvxplorer && code >= wire::kDvxColumn && code <= wire::kDvxGroupAddress) {
      dvx(code, data, out, r);
      return;
    }
    switch (code) {
      case wire::kCodeY:
        if (data >= height_) {
          count(WireViolation::kYOutOfRange);
          return;
        }
        if (!y_used_) count(WireViolation::kRowOnly);
        last_y_ = data;
        y_used_ = false;
        return;
      case wire::kCodeXOff:
      case wire::kCodeXOn: {
        if (last_y_ < 0) {
          count(WireViolation::kXWithoutY);
          return;
        }
        if (data >= width_) {
          count(WireViolation::kXOutOfRange);
          return;
        }
        E& e = out[r.events++];
        e.t_us = current_us_;
        e.x = static_cast<decltype(e.x)>(data);
        e.y = static_cast<decltype(e.y)>(last_y_);
        e.polarity = static_cast<decltype(e.polarity)>(code & 1);
        y_used_ = true;
        ++counters_.events;
        return;
      }
      case wire::kCodeWrap:
        ++counters_.wrap_words;
        base_us_ += static_cast<std::int64_t>(data) * wire::kWrapAdd;
        current_us_ = base_us_;
        return;
      case wire::kCodeAps: ++counters_.aps_words; return;
      case wire::kCodeMisc8: misc8(data); return;
      case wire::kCodeMisc10: ++counters_.misc_words; return;
      default: special(data, imu_out, r); return;
    }
  }

  // DVXplorer column, group-address and group words. Out-of-range addresses are counted and
  // ignored (the previous column / groups are kept), as libcaer does; a group word before any
  // column or group address is an event without an address (counted as kXWithoutY).
  template <class E>
  void dvx(std::uint16_t code, std::uint16_t data, std::span<E> out, DecodeResult& r) noexcept {
    if (code == wire::kDvxColumn) {
      const std::uint16_t x = data & 0x03FF;
      if (x >= width_) {
        count(WireViolation::kXOutOfRange);
        return;
      }
      last_x_ = x;
      return;
    }
    if (code == wire::kDvxGroupAddress) {
      const int g1 = (data & 0x3F) * 8;
      const int off = ((data >> 6) & 0x1F) * 8;
      const int g2 = (data & 0x0800) != 0 ? g1 - off : g1 + off;
      if (g1 >= height_ || g2 < 0 || g2 >= height_) {
        count(WireViolation::kYOutOfRange);
        return;
      }
      group1_ = g1;
      group2_ = g2;
      return;
    }
    const int base = code == wire::kDvxGroup1 ? group1_ : group2_;
    if (last_x_ < 0 || base < 0) {
      count(WireViolation::kXWithoutY);
      return;
    }
    const bool on = (data & 0x0100) == 0;
    for (int i = 0; i < 8; ++i) {
      if ((data & (1U << i)) == 0) continue;
      if (base + i >= height_) {
        count(WireViolation::kYOutOfRange);
        continue;
      }
      E& e = out[r.events++];
      e.t_us = current_us_;
      e.x = static_cast<decltype(e.x)>(last_x_);
      e.y = static_cast<decltype(e.y)>(base + i);
      e.polarity = static_cast<decltype(e.polarity)>(on ? 1 : 0);
      ++counters_.events;
    }
  }

  void misc8(std::uint16_t data) noexcept {
    const std::uint16_t sub = (data >> 8) & 0xF;
    const auto byte = static_cast<std::uint8_t>(data & 0xFF);
    if (sub == 0) {
      if (!imu_active_ || imu_bytes_ >= imu_.size()) {
        count(WireViolation::kImuMalformed);
        imu_active_ = false;
        return;
      }
      imu_[imu_bytes_++] = byte;
    } else if (sub == 3 && imu_active_) {
      imu_scale_byte_ = byte;
    } else {
      ++counters_.misc_words;
    }
  }

  void special(std::uint16_t n, std::span<WireImuSample> imu_out, DecodeResult& r) noexcept {
    switch (n) {
      case 0: count(WireViolation::kReservedSpecial); return;
      case wire::kSpecialReset:
        ++counters_.timestamp_resets;
        base_us_ = 0;
        current_us_ = 0;
        return;
      case 2:
      case 3:
      case 4:
      case 16:
      case 17: ++counters_.external_events; return;
      case wire::kSpecialImuStart:
        imu_active_ = true;
        imu_bytes_ = 0;
        imu_scale_byte_ = 0xE0 | 0x05;  // all sensors, scale 1/1 unless a scale byte follows
        imu_t_us_ = current_us_;
        return;
      case wire::kSpecialImuEnd: finish_imu(imu_out, r); return;
      default:
        if (n >= 8 && n <= 15) return;  // APS frame/column/exposure markers
        count(WireViolation::kUnknownSpecial);
        return;
    }
  }

  void finish_imu(std::span<WireImuSample> imu_out, DecodeResult& r) noexcept {
    if (!imu_active_) {
      count(WireViolation::kImuMalformed);
      return;
    }
    imu_active_ = false;
    const std::uint8_t mask = (imu_scale_byte_ >> 5) & 0x7;
    const std::size_t want = ((mask & 4) ? 6u : 0u) + ((mask & 1) ? 2u : 0u) + ((mask & 2) ? 6u : 0u);
    if (imu_bytes_ != want) {
      count(WireViolation::kImuMalformed);
      return;
    }
    WireImuSample s;
    s.t_us = imu_t_us_;
    if (format_ == WireFormat::kDvxplorer) {  // bits 0-2 gyro, 3-4 accel (Bosch codes)
      s.gyro_scale = imu_scale_byte_ & 0x7;
      s.accel_scale = (imu_scale_byte_ >> 3) & 0x3;
      s.bosch = true;
    } else {
      s.gyro_scale = imu_scale_byte_ & 0x3;
      s.accel_scale = (imu_scale_byte_ >> 2) & 0x3;
    }
    s.sensors = mask;
    std::size_t k = 0;
    auto be16 = [&]() {
      const auto v = static_cast<std::int16_t>(static_cast<std::uint16_t>((imu_[k] << 8) | imu_[k + 1]));
      k += 2;
      return v;
    };
    if (mask & 4)
      for (auto& a : s.accel_raw) a = be16();
    if (mask & 1) s.temperature_raw = be16();
    if (mask & 2)
      for (auto& g : s.gyro_raw) g = be16();
    if (s.bosch) {  // the DVXplorer's IMU is mounted rotated: its first axis is the camera's Y
      std::swap(s.accel_raw[0], s.accel_raw[1]);
      std::swap(s.gyro_raw[0], s.gyro_raw[1]);
    }
    ++counters_.imu_samples;
    if (!imu_out.empty()) imu_out[r.imu_samples++] = s;
  }

  std::uint16_t width_;
  std::uint16_t height_;
  OddBytePolicy odd_;
  WireFormat format_;
  int last_x_ = -1;  // DVXplorer column
  int group1_ = -1;  // DVXplorer group rows (first row of each 8-row group)
  int group2_ = -1;
  std::int64_t base_us_ = 0;
  std::int64_t current_us_ = 0;
  int last_y_ = -1;
  bool y_used_ = true;
  bool have_pending_ = false;
  std::uint16_t pending_ = 0;
  bool imu_active_ = false;
  std::size_t imu_bytes_ = 0;
  std::uint8_t imu_scale_byte_ = 0;
  std::int64_t imu_t_us_ = 0;
  std::array<std::uint8_t, 14> imu_{};
  WireCounters counters_{};
};

}  // namespace horizon::protocol

#include "horizon/protocol/davis_wire_encoder.hpp"  // IWYU pragma: export
