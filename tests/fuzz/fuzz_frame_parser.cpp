// tests/fuzz/fuzz_frame_parser.cpp — libFuzzer target: the host's UART frame parser.
//
// FrameParser<Codec> (horizon/protocol/frame_parser.hpp) on both frame types:
// telemetry (what the host's UART sink parses) and motor commands. Input:
//   byte 0  bit 0: codec (0 telemetry, 1 motor); bit 7: seal, i.e. rewrite the
//           CRC of every sync-started candidate so the fuzzer reaches the field
//           checks; bits 1..6: feed() chunk length − 1
//   byte 1  drop_partial() after every Nth chunk (0: never), as after a UART overrun
//   rest    the byte stream
// Checks against the offline model in frame_reference.hpp: the same frames in
// the same order, every counter equal, the same bytes left buffered; each
// accepted frame re-encodes to exactly the kSize bytes that ended at it.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "frame_reference.hpp"
#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/protocol/telemetry_frame.hpp"

namespace {

using namespace horizon;

template <class Codec>
void run(std::vector<std::uint8_t>& s, std::size_t chunk, unsigned drop_every, bool seal) {
  constexpr std::size_t kSize = Codec::kSize;
  if (seal) {
    for (std::size_t p = 0; p + kSize <= s.size(); ++p) {
      if (s[p] == protocol::kFrameSync0 && s[p + 1] == Codec::kSync1) {
        protocol::wire::seal(s.data() + p, kSize, Codec::kSync1);
        p += kSize - 1;
      }
    }
  }
  protocol::FrameParser<Codec> parser;
  fuzz::FrameReference<Codec> model;
  std::vector<typename Codec::Frame> got;
  std::size_t segment_start = 0;
  unsigned chunks = 0;
  for (std::size_t at = 0; at < s.size(); at += chunk) {
    const std::size_t n = std::min(chunk, s.size() - at);
    const std::span<const std::uint8_t> part(s.data() + at, n);
    std::size_t seen = 0;
    const std::size_t accepted = parser.feed(part, [&](const typename Codec::Frame& f) {
      got.push_back(f);
      ++seen;
    });
    if (accepted != seen) __builtin_trap();
    if (parser.buffered() >= kSize) __builtin_trap();
    ++chunks;
    if (drop_every != 0 && chunks % drop_every == 0) {
      parser.drop_partial();
      if (parser.buffered() != 0) __builtin_trap();
      model.segment(std::span<const std::uint8_t>(s.data() + segment_start, at + n - segment_start), true);
      segment_start = at + n;
    }
  }
  model.segment(std::span<const std::uint8_t>(s.data() + segment_start, s.size() - segment_start), false);

  if (got.size() != model.frames.size()) __builtin_trap();
  for (std::size_t i = 0; i < got.size(); ++i)
    if (!(got[i] == model.frames[i])) __builtin_trap();
  if (!fuzz::same_counters(parser.counters(), model.counters)) __builtin_trap();
  if (parser.buffered() != model.buffered) __builtin_trap();
  if (parser.counters().frames_ok != got.size()) __builtin_trap();

  // An accepted frame is exactly the kSize bytes that completed it: byte by byte, push()
  // says kFrame at the last byte of a frame whose encoding is that window.
  protocol::FrameParser<Codec> bytewise;
  std::uint8_t enc[kSize];
  std::size_t frames = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (bytewise.push(s[i]) != protocol::ParseResult::kFrame) continue;
    if (i + 1 < kSize) __builtin_trap();
    Codec::encode(bytewise.frame(), enc);
    if (std::memcmp(enc, s.data() + i + 1 - kSize, kSize) != 0) __builtin_trap();
    ++frames;
  }
  if (drop_every == 0 && frames != got.size()) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const bool motor = (data[0] & 0x01) != 0;
  const bool seal = (data[0] & 0x80) != 0;
  const std::size_t chunk = 1 + ((data[0] >> 1) & 0x3F);
  const unsigned drop_every = data[1];
  std::vector<std::uint8_t> s(data + 2, data + size);
  if (motor)
    run<protocol::MotorFrameCodec>(s, chunk, drop_every, seal);
  else
    run<protocol::TelemetryFrameCodec>(s, chunk, drop_every, seal);
  return 0;
}
