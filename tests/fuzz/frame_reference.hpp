// tests/fuzz/frame_reference.hpp — an offline model of FrameParser for differential fuzzing.
//
// FrameParser<Codec> works byte by byte with a kSize buffer and replays the
// bytes after a false sync. This model sees the whole segment at once and says
// what the parser must have done: at each position p, a frame starts when
// bytes p, p+1 are the sync and the CRC over p..p+kSize matches (then p jumps
// by kSize, whether its fields are accepted or refused); any other position is
// one garbage byte. A segment ends either at a drop_partial() (its unfinished
// tail becomes garbage) or at the end of the input (the tail from the first
// sync on stays buffered). The fuzz targets compare frames and every counter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "horizon/protocol/frame_parser.hpp"

namespace horizon::fuzz {

template <class Codec>
struct FrameReference {
  using Frame = typename Codec::Frame;
  static constexpr std::size_t kSize = Codec::kSize;

  std::vector<Frame> frames;
  protocol::ParserCounters counters{};
  std::size_t buffered = 0;  ///< bytes of an unfinished frame after the last segment
  bool hunting = false;

  /// Processes one segment; `dropped`: a drop_partial() follows it.
  void segment(std::span<const std::uint8_t> s, bool dropped) {
    std::size_t p = 0;
    buffered = 0;
    while (p < s.size()) {
      const bool sync0 = s[p] == protocol::kFrameSync0;
      const bool sync1 = p + 1 < s.size() && s[p + 1] == Codec::kSync1;
      if (sync0 && p + kSize <= s.size() && sync1) {
        if (!protocol::wire::crc_ok(s.data() + p, kSize)) {
          ++counters.bad_crc;
          ++counters.resyncs;
          hunting = true;
          ++counters.garbage_bytes;
          ++p;
          continue;
        }
        Frame f{};
        switch (Codec::decode(s.data() + p, f)) {
          case protocol::FrameError::kNone:
            frames.push_back(f);
            ++counters.frames_ok;
            break;
          case protocol::FrameError::kBadVersion: ++counters.bad_version; break;
          case protocol::FrameError::kBadFlags: ++counters.bad_flags; break;
          case protocol::FrameError::kOutOfRange: ++counters.out_of_range; break;
        }
        hunting = false;
        p += kSize;
        continue;
      }
      // Too short for a whole frame: from a sync start (0xA5 last, or 0xA5 + sync1) it is buffered.
      if (sync0 && p + kSize > s.size() && (p + 1 == s.size() || sync1)) {
        buffered = s.size() - p;
        break;
      }
      garbage(1);
      ++p;
    }
    if (dropped && buffered != 0) {
      garbage(buffered);
      buffered = 0;
    }
  }

 private:
  void garbage(std::size_t n) {
    counters.garbage_bytes += static_cast<std::uint32_t>(n);
    if (!hunting) {
      hunting = true;
      ++counters.resyncs;
    }
  }
};

/// True when every counter of `a` equals `b`.
inline bool same_counters(const protocol::ParserCounters& a, const protocol::ParserCounters& b) {
  return a.frames_ok == b.frames_ok && a.bad_crc == b.bad_crc && a.bad_version == b.bad_version &&
         a.bad_flags == b.bad_flags && a.out_of_range == b.out_of_range && a.garbage_bytes == b.garbage_bytes &&
         a.resyncs == b.resyncs;
}

}  // namespace horizon::fuzz
