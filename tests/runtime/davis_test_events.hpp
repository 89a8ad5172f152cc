// tests/runtime/davis_test_events.hpp — random DVS events and their wire bytes, for the DAVIS tests.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/protocol/davis_wire.hpp"

namespace horizon::runtime {

inline std::vector<events::Event> make_events(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<events::Event> ev(n);
  std::int64_t t = 1000;
  for (auto& e : ev) {
    t += static_cast<std::int64_t>(rng() % 40);
    e.t_us = t;
    e.x = static_cast<std::int16_t>(rng() % 240);
    e.y = static_cast<std::int16_t>(rng() % 180);
    e.polarity = static_cast<std::uint8_t>(rng() & 1);
  }
  return ev;
}

inline std::vector<std::byte> encode(const std::vector<events::Event>& ev) {
  protocol::DavisWireEncoder enc;
  std::vector<std::byte> out(ev.size() * 10 + 64);
  const auto r = enc.encode(std::span<const events::Event>(ev), std::span<std::byte>(out));
  EXPECT_EQ(r.items_consumed, ev.size());
  out.resize(r.bytes_written);
  return out;
}

}  // namespace horizon::runtime
