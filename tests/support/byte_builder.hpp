// tests/support/byte_builder.hpp — files built byte by byte for tests and fuzz seeds: a
// little/big-endian byte builder and the records of a ROS 1 bag (v2.0).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horizon/events/event.hpp"

namespace horizon::test {

/// Appends values to a byte vector.
struct ByteBuilder {
  std::vector<std::byte> b;
  // Byte by byte: GCC 12 at -O3 misreads a resize + memcpy (or a range insert) into a
  // vector that grows in the same expression as an overflow.
  template <class T>
  ByteBuilder& le(T v) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    for (const unsigned char c : bytes) b.push_back(std::byte{c});
    return *this;
  }
  template <class T>
  ByteBuilder& be(T v) {
    for (int i = static_cast<int>(sizeof(T)) - 1; i >= 0; --i)
      b.push_back(static_cast<std::byte>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
    return *this;
  }
  ByteBuilder& str(std::string_view s) {
    for (char c : s) b.push_back(static_cast<std::byte>(c));
    return *this;
  }
  ByteBuilder& raw(const std::vector<std::byte>& o) {
    for (const std::byte c : o) b.push_back(c);
    return *this;
  }
};

/// ROS 1 bag records: a header of `name=value` fields (each with a u32 length) and a data
/// block, both with a u32 length; values little-endian.
namespace ros1 {

inline std::vector<std::byte> u8(std::uint8_t v) { return {std::byte{v}}; }
inline std::vector<std::byte> u32(std::uint32_t v) { return ByteBuilder{}.le(v).b; }
inline std::vector<std::byte> u64(std::uint64_t v) { return ByteBuilder{}.le(v).b; }
inline std::vector<std::byte> s(std::string_view v) { return ByteBuilder{}.str(v).b; }

inline ByteBuilder fields(std::initializer_list<std::pair<std::string, std::vector<std::byte>>> kv) {
  ByteBuilder h;
  for (const auto& [k, v] : kv)
    h.le<std::uint32_t>(static_cast<std::uint32_t>(k.size() + 1 + v.size())).str(k).str("=").raw(v);
  return h;
}

inline void record(ByteBuilder& out, const ByteBuilder& header, const std::vector<std::byte>& data) {
  out.le<std::uint32_t>(static_cast<std::uint32_t>(header.b.size())).raw(header.b);
  out.le<std::uint32_t>(static_cast<std::uint32_t>(data.size())).raw(data);
}

/// A dvs_msgs/EventArray message: header (seq, stamp sec and nsec 0, frame_id), height,
/// width, then per event x, y (u16), ts (sec, nsec) and polarity (u8).
inline std::vector<std::byte> event_array(std::span<const events::Event> ev, std::uint32_t seq, std::uint32_t sec,
                                          std::string_view frame_id = {}, std::uint32_t width = 240,
                                          std::uint32_t height = 180) {
  ByteBuilder m;
  m.le<std::uint32_t>(seq).le<std::uint32_t>(sec).le<std::uint32_t>(0);
  m.le<std::uint32_t>(static_cast<std::uint32_t>(frame_id.size())).str(frame_id);
  m.le<std::uint32_t>(height).le<std::uint32_t>(width).le<std::uint32_t>(static_cast<std::uint32_t>(ev.size()));
  for (const auto& e : ev)
    m.le<std::uint16_t>(static_cast<std::uint16_t>(e.x))
        .le<std::uint16_t>(static_cast<std::uint16_t>(e.y))
        .le<std::uint32_t>(static_cast<std::uint32_t>(e.t_us / 1000000))
        .le<std::uint32_t>(static_cast<std::uint32_t>(e.t_us % 1000000 * 1000))
        .le<std::uint8_t>(e.polarity);
  return m.b;
}

}  // namespace ros1
}  // namespace horizon::test
