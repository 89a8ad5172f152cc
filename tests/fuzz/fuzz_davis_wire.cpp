// tests/fuzz/fuzz_davis_wire.cpp — libFuzzer target: the DAVIS USB word decoder.
//
// The first byte picks the transfer split and output sizes; the rest is the
// stream. Checks: no crash/UB, addresses in range, consumed ≤ input, resuming
// after a full output span gives the same events as one big span.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/protocol/davis_wire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using horizon::events::Event;
  using namespace horizon::protocol;
  if (size < 1) return 0;
  const std::size_t split = 1 + data[0] % 61;
  const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(data + 1), size - 1);

  DavisWireDecoder a(240, 180, (data[0] & 0x80) ? OddBytePolicy::kDrop : OddBytePolicy::kCarry);
  std::vector<Event> big(in.size() / 2 + 2);
  std::array<WireImuSample, 64> imu{};
  std::vector<Event> ea;
  for (std::size_t at = 0; at < in.size(); at += split) {
    auto part = in.subspan(at, std::min(split, in.size() - at));
    const auto r = a.decode(part, std::span<Event>(big), std::span<WireImuSample>(imu));
    if (r.bytes_consumed > part.size()) __builtin_trap();
    if (r.bytes_consumed != part.size() && r.imu_samples < imu.size()) __builtin_trap();
    for (std::size_t i = 0; i < r.events; ++i) {
      if (big[i].x < 0 || big[i].x >= 240 || big[i].y < 0 || big[i].y >= 180) __builtin_trap();
      ea.push_back(big[i]);
    }
    // (IMU slots may fill on hostile input; the remaining bytes are then dropped here.)
  }
  // Same stream, tiny output span, no IMU output: events must match whenever no IMU limit hit.
  DavisWireDecoder b(240, 180, (data[0] & 0x80) ? OddBytePolicy::kDrop : OddBytePolicy::kCarry);
  std::array<Event, 3> small{};
  std::vector<Event> eb;
  for (std::size_t at = 0; at < in.size(); at += split) {
    auto part = in.subspan(at, std::min(split, in.size() - at));
    while (!part.empty()) {
      const auto r = b.decode(part, std::span<Event>(small));
      eb.insert(eb.end(), small.begin(), small.begin() + static_cast<std::ptrdiff_t>(r.events));
      part = part.subspan(r.bytes_consumed);
    }
  }
  if (a.counters().imu_samples < imu.size() && ea != eb) __builtin_trap();
  // Encoder round trip of whatever was decoded.
  DavisWireEncoder enc;
  std::vector<std::byte> stream(eb.size() * 16 + 64);
  std::size_t written = 0;
  std::span<const Event> rest(eb);
  while (!rest.empty()) {
    const auto r = enc.encode(rest, std::span<std::byte>(stream).subspan(written));
    written += r.bytes_written;
    rest = rest.subspan(r.items_consumed);
    if (r.items_consumed == 0) stream.resize(stream.size() * 2);
  }
  DavisWireDecoder c(240, 180);
  std::vector<Event> ec(written / 2 + 2);
  const auto r = c.decode(std::span<const std::byte>(stream.data(), written), std::span<Event>(ec));
  ec.resize(r.events);
  if (ec != eb) __builtin_trap();
  return 0;
}
