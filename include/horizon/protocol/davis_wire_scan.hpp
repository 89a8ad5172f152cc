// horizon/protocol/davis_wire_scan.hpp — the decoder state a run of DAVIS wire words leaves behind.
//
// A shed transfer (the daemon fell behind: docs/daemon.md, "Overload") is not decoded, but the
// stream after it must decode exactly as if it had been. scan_wire_state() finds, in one cheap
// pass without producing events, what the run changes in a DavisWireDecoder: a timestamp reset,
// the wraps after the last reset, the last timestamp after those, the last valid row and whether
// a column followed it (or used the decoder's previous row). state_words() writes the few words
// that make a decoder take exactly those changes. newest_time_us() is the run's newest
// timestamp given the decoder's current time. Word layout: docs/davis-protocol.md, "The event
// stream on 0x82". Freestanding: std only, no heap, no exceptions.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "horizon/protocol/davis_wire.hpp"

namespace horizon::protocol {

/// What a run of whole wire words changes in the decoder's stream state.
struct WireSkip {
  bool reset = false;
  std::uint64_t wraps = 0;  ///< wrap units after the last reset
  bool have_ts = false;     ///< a timestamp word after the last reset / wrap
  std::uint16_t ts = 0;     ///< its low 15 bits
  bool have_y = false;
  std::uint16_t y = 0;
  bool x_after_y = false;   ///< a column word after the last row word (or any column, without a row)
  bool x_before_y = false;  ///< a column word before the first row word (it used the previous row)
};

namespace wire_scan_detail {
constexpr std::uint16_t word_at(std::span<const std::byte> bytes, std::size_t i) noexcept {
  return static_cast<std::uint16_t>(std::to_integer<std::uint16_t>(bytes[2 * i]) |
                                    (std::to_integer<std::uint16_t>(bytes[2 * i + 1]) << 8));
}
constexpr bool is_column(std::uint16_t w, std::uint16_t width) noexcept {
  const std::uint16_t code = (w >> 12) & 0x7;
  return (code == wire::kCodeXOff || code == wire::kCodeXOn) && (w & 0x0FFF) < width;
}
constexpr bool is_row(std::uint16_t w, std::uint16_t height) noexcept {
  return ((w >> 12) & 0x7) == wire::kCodeY && (w & 0x0FFF) < height;
}

// Forward: resets and wraps (rare; one compare per word). Returns the first word after the
// last one that set the time base.
constexpr std::size_t scan_time_base(std::span<const std::byte> bytes, std::size_t words, WireSkip& k) noexcept {
  std::size_t from = 0;
  for (std::size_t i = 0; i < words; ++i) {
    const std::uint16_t w = word_at(bytes, i);
    if ((w & 0xF000) == (wire::kCodeWrap << 12)) {
      k.wraps += w & 0x0FFF;
      from = i + 1;
    } else if (w == wire::word(wire::kCodeSpecial, wire::kSpecialReset)) {
      k.reset = true;
      k.wraps = 0;
      from = i + 1;
    }
  }
  return from;
}

// Backward: the last timestamp at or after `from`, the last valid row and whether a column followed it.
constexpr void scan_last_words(std::span<const std::byte> bytes, std::size_t words, std::size_t from,
                               std::uint16_t width, std::uint16_t height, WireSkip& k) noexcept {
  bool seen_x = false;
  bool need_ts = true, need_y = true;
  for (std::size_t i = words; i-- > 0 && (need_ts || need_y);) {
    const std::uint16_t w = word_at(bytes, i);
    if (w & wire::kTimestampFlag) {
      if (need_ts && i >= from) {
        k.have_ts = true;
        k.ts = static_cast<std::uint16_t>(w & 0x7FFF);
      }
      need_ts = false;  // an earlier timestamp is overridden by this one or by the base word
      continue;
    }
    if (i < from) need_ts = false;
    if (!need_y) continue;
    if (is_column(w, width)) {
      seen_x = true;
    } else if (is_row(w, height)) {
      k.have_y = true;
      k.y = w & 0x0FFF;
      k.x_after_y = seen_x;
      need_y = false;
    }
  }
  if (!k.have_y) k.x_after_y = seen_x;
}

// Does a column use the row the decoder already has, before any new row word?
constexpr bool column_before_first_row(std::span<const std::byte> bytes, std::size_t words, std::uint16_t width,
                                       std::uint16_t height) noexcept {
  for (std::size_t i = 0; i < words; ++i) {
    const std::uint16_t w = word_at(bytes, i);
    if (w & wire::kTimestampFlag) continue;
    if (is_column(w, width)) return true;
    if (is_row(w, height)) return false;
  }
  return false;
}
}  // namespace wire_scan_detail

/// The WireSkip of `bytes` (whole 16-bit words: a trailing odd byte is ignored) for a
/// width × height array. Pure.
constexpr WireSkip scan_wire_state(std::span<const std::byte> bytes, std::uint16_t width,
                                   std::uint16_t height) noexcept {
  namespace d = wire_scan_detail;
  WireSkip k;
  const std::size_t words = bytes.size() / 2;
  const std::size_t from = d::scan_time_base(bytes, words, k);
  d::scan_last_words(bytes, words, from, width, height, k);
  if (k.have_y) k.x_before_y = d::column_before_first_row(bytes, words, width, height);
  return k;
}

/// Room for state_words(): at most ten reset and wrap words, then timestamp, column, row, column.
inline constexpr std::size_t kMaxStateBytes = 2 * 16;

/// Writes the words that give a decoder the changes of `k`: reset, wraps (4095 units per word;
/// reset and wraps together at most ten words: more than ~9 × 4095 units, ~20 min of camera
/// time, in one run is no stream), the timestamp, a column on the old row (when one used it), the row, a column on it
/// (when one followed). Columns are OFF events at x = 0 (the decoder counts them as events). Returns the bytes written.
constexpr std::size_t state_words(const WireSkip& k, std::span<std::byte, kMaxStateBytes> out) noexcept {
  std::array<std::uint16_t, kMaxStateBytes / 2> w{};
  std::size_t n = 0;
  if (k.reset) w[n++] = wire::word(wire::kCodeSpecial, wire::kSpecialReset);
  std::uint64_t wraps = k.wraps;
  while (wraps > 0 && n < 10) {
    const auto units = static_cast<std::uint16_t>(std::min<std::uint64_t>(wraps, wire::kMaxWrapCount));
    w[n++] = wire::word(wire::kCodeWrap, units);
    wraps -= units;
  }
  if (k.have_ts) w[n++] = static_cast<std::uint16_t>(wire::kTimestampFlag | k.ts);
  if (k.x_before_y) w[n++] = wire::word(wire::kCodeXOff, 0);
  if (k.have_y) w[n++] = wire::word(wire::kCodeY, k.y);
  if (k.x_after_y) w[n++] = wire::word(wire::kCodeXOff, 0);
  for (std::size_t i = 0; i < n; ++i) {
    out[2 * i] = static_cast<std::byte>(w[i] & 0xFF);
    out[2 * i + 1] = static_cast<std::byte>(w[i] >> 8);
  }
  return 2 * n;
}

/// The run's newest time [µs] for a decoder now at `current_us`, when the run has a timestamp
/// and neither a reset nor a wrap (else nullopt: the time base moved in it).
constexpr std::optional<std::int64_t> newest_time_us(const WireSkip& k, std::int64_t current_us) noexcept {
  if (!k.have_ts || k.reset || k.wraps != 0) return std::nullopt;
  return std::max(current_us, (current_us & ~std::int64_t{0x7FFF}) + k.ts);
}

}  // namespace horizon::protocol
