// src/io/event_packet.cpp — ROS event message layouts and the event_camera payload codecs.
#include "event_packet.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include "horizon/units.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

constexpr double kG = 9.80665;

// n bytes at pos (pos advanced past them), or an empty span and ok = false if they are not there.
std::span<const std::byte> take(const Bytes& b, std::uint64_t& pos, bool& ok, std::uint32_t n) {
  if (!ok || !b.has(pos, n)) {
    ok = false;
    return {};
  }
  const auto s = b.b.subspan(pos, n);
  pos += n;
  return s;
}

// CDR reader: little-endian, primitives aligned to their size from the byte after the
// 4-byte encapsulation header.
struct Cdr {
  Bytes b;
  std::uint64_t pos = 4;
  bool ok = true;
  void align(std::uint64_t a) { pos = 4 + ((pos - 4 + a - 1) / a) * a; }
  template <class T>
  T get() {
    align(sizeof(T));
    T v{};
    if (!b.get(pos, v)) ok = false;
    pos += sizeof(T);
    return v;
  }
  std::span<const std::byte> bytes() { return take(b, pos, ok, get<std::uint32_t>()); }
  std::string str() {  // CDR strings count their terminating NUL
    const auto raw = bytes();
    std::string s(reinterpret_cast<const char*>(raw.data()), raw.size());
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
  }
};

// ROS 1 reader: little-endian, packed, strings and arrays with a u32 length.
struct Ros1 {
  Bytes b;
  std::uint64_t pos = 0;
  bool ok = true;
  template <class T>
  T get() {
    T v{};
    if (!b.get(pos, v)) ok = false;
    pos += sizeof(T);
    return v;
  }
  std::span<const std::byte> bytes() { return take(b, pos, ok, get<std::uint32_t>()); }
  std::string str() {
    const auto s = bytes();
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
};

struct CdrOut {
  std::vector<std::byte>& o;
  explicit CdrOut(std::vector<std::byte>& out) : o(out) {
    // The CDR encapsulation header: little-endian plain CDR, no options.
    // (assign, not insert of an initializer list: GCC 12 at -O3 reports a
    // false array-bounds overflow for the latter.)
    o.assign(4, std::byte{0});
    o[1] = std::byte{1};
  }
  void align(std::size_t a) {
    while ((o.size() - 4) % a) o.push_back(std::byte{0});
  }
  template <class T>
  void put(T v) {
    align(sizeof(T));
    const auto at = o.size();
    o.resize(at + sizeof(T));
    std::memcpy(o.data() + at, &v, sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    const auto* p = reinterpret_cast<const std::byte*>(s.data());
    o.insert(o.end(), p, p + s.size());
    o.push_back(std::byte{0});
  }
  void bytes(std::span<const std::byte> b) {
    put<std::uint32_t>(static_cast<std::uint32_t>(b.size()));
    o.insert(o.end(), b.begin(), b.end());
  }
  void stamp(std::int64_t t_ns) {
    const std::int64_t sec = t_ns >= 0 ? t_ns / 1'000'000'000 : -((-t_ns + 999'999'999) / 1'000'000'000);
    put<std::int32_t>(static_cast<std::int32_t>(sec));
    put<std::uint32_t>(static_cast<std::uint32_t>(t_ns - sec * 1'000'000'000));
  }
};

std::int64_t floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::int64_t stamp_ns(std::int64_t sec, std::uint32_t nsec) { return sec * 1'000'000'000 + nsec; }

bool imu_tail(const std::byte* d, std::size_t n, std::uint64_t p, ImuSample& s) {
  // orientation (4), orientation_covariance (9), angular_velocity (3), its covariance (9),
  // linear_acceleration (3), its covariance (9): 37 doubles.
  if (p > n || n - p < 8 * 37) return false;
  const std::uint64_t av = p + 8 * (4 + 9), la = av + 8 * (3 + 9);
  for (std::size_t k = 0; k < 3; ++k) {
    s.gyro_dps[k] = static_cast<float>(load_le<double>(d + av + 8 * k) * 180.0 / units::kPi);
    s.accel_g[k] = static_cast<float>(load_le<double>(d + la + 8 * k) / kG);
  }
  s.temperature_c = NAN;
  return true;
}

// event_camera_msgs/EventPacket from header.frame_id on: the same fields in CDR and ROS 1.
template <class In>
bool event_packet_fields(In& in, std::int64_t sec, std::uint32_t nsec, EventPacketMsg& m) {
  m.stamp_ns = stamp_ns(sec, nsec);
  m.frame_id = in.str();
  m.height = in.template get<std::uint32_t>();
  m.width = in.template get<std::uint32_t>();
  m.seq = in.template get<std::uint64_t>();
  m.time_base = in.template get<std::uint64_t>();
  m.encoding = in.str();
  m.is_bigendian = in.template get<std::uint8_t>() != 0;
  m.events = in.bytes();
  return in.ok;
}

}  // namespace

bool parse_event_packet_cdr(std::span<const std::byte> msg, EventPacketMsg& m) {
  if (msg.size() < 4 || msg[0] != std::byte{0} || msg[1] != std::byte{1}) return false;
  Cdr c{{msg}};
  const auto sec = c.get<std::int32_t>();
  const auto nsec = c.get<std::uint32_t>();
  return event_packet_fields(c, sec, nsec, m);
}

bool parse_event_packet_ros1(std::span<const std::byte> msg, EventPacketMsg& m) {
  Ros1 r{{msg}};
  r.get<std::uint32_t>();  // header.seq
  const auto sec = r.get<std::uint32_t>();
  const auto nsec = r.get<std::uint32_t>();
  return event_packet_fields(r, sec, nsec, m);
}

void serialize_event_packet_cdr(const EventPacketMsg& m, std::vector<std::byte>& out) {
  CdrOut c(out);
  c.stamp(m.stamp_ns);
  c.str(m.frame_id);
  c.put<std::uint32_t>(m.height);
  c.put<std::uint32_t>(m.width);
  c.put<std::uint64_t>(m.seq);
  c.put<std::uint64_t>(m.time_base);
  c.str(m.encoding);
  c.put<std::uint8_t>(m.is_bigendian ? 1 : 0);
  c.bytes(m.events);
}

bool parse_imu_cdr(std::span<const std::byte> msg, ImuSample& s) {
  if (msg.size() < 4 || msg[0] != std::byte{0} || msg[1] != std::byte{1}) return false;
  Cdr c{{msg}};
  const auto sec = c.get<std::int32_t>();
  const auto nsec = c.get<std::uint32_t>();
  c.str();
  if (!c.ok) return false;
  c.align(8);
  s.t_us = floor_div(stamp_ns(sec, nsec), 1000);
  return imu_tail(msg.data(), msg.size(), c.pos, s);
}

bool parse_imu_ros1(std::span<const std::byte> msg, ImuSample& s) {
  Ros1 r{{msg}};
  r.get<std::uint32_t>();
  const auto sec = r.get<std::uint32_t>();
  const auto nsec = r.get<std::uint32_t>();
  r.str();
  if (!r.ok) return false;
  s.t_us = floor_div(stamp_ns(sec, nsec), 1000);
  return imu_tail(msg.data(), msg.size(), r.pos, s);
}

void serialize_imu_cdr(const ImuSample& s, const std::string& frame_id, std::vector<std::byte>& out) {
  CdrOut c(out);
  c.stamp(s.t_us * 1000);
  c.str(frame_id);
  for (int i = 0; i < 3; ++i) c.put<double>(0.0);  // orientation unknown: identity quaternion ...
  c.put<double>(1.0);
  c.put<double>(-1.0);  // ... and covariance[0] = -1 (REP 145: "no orientation estimate")
  for (int i = 0; i < 8; ++i) c.put<double>(0.0);
  for (std::size_t k = 0; k < 3; ++k) c.put<double>(static_cast<double>(s.gyro_dps[k]) * units::kPi / 180.0);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
  for (std::size_t k = 0; k < 3; ++k) c.put<double>(static_cast<double>(s.accel_g[k]) * kG);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
}

bool parse_dvs_event_array_cdr(std::span<const std::byte> msg, std::vector<events::Event>& out, std::uint32_t& width,
                               std::uint32_t& height, std::uint64_t& out_of_range) {
  if (msg.size() < 4 || msg[0] != std::byte{0} || msg[1] != std::byte{1}) return false;
  Cdr c{{msg}};
  c.get<std::int32_t>();
  c.get<std::uint32_t>();
  c.str();
  height = c.get<std::uint32_t>();
  width = c.get<std::uint32_t>();
  const auto n = c.get<std::uint32_t>();
  if (!c.ok || n > msg.size() / 13) return false;
  for (std::uint32_t i = 0; i < n && c.ok; ++i) {
    const auto x = c.get<std::uint16_t>();
    const auto y = c.get<std::uint16_t>();
    const auto sec = c.get<std::int32_t>();
    const auto nsec = c.get<std::uint32_t>();
    const auto p = c.get<std::uint8_t>();
    if (!c.ok) break;
    if ((width && x >= width) || (height && y >= height) || x > 32767 || y > 32767) {
      ++out_of_range;
      continue;
    }
    out.push_back({floor_div(stamp_ns(sec, nsec), 1000), static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                   static_cast<std::uint8_t>(p ? 1 : 0)});
  }
  return c.ok;
}

bool is_known_encoding(std::string_view e) noexcept {
  return e == "evt3" || e == "libcaer" || e == "libcaer_cmp" || e == "mono" || e == "trigger";
}

// ------------------------------------------------------------------ decoding

bool EventPacketDecoder::decode(const EventPacketMsg& m, Batch& out) {
  if (m.is_bigendian) count("big_endian_payload");  // every codec's payload is little-endian in practice
  if (m.encoding == "libcaer")
    libcaer(m, out);
  else if (m.encoding == "evt3")
    evt3(m, out);
  else if (m.encoding == "libcaer_cmp")
    libcaer_cmp(m, out);
  else if (m.encoding == "mono")
    mono(m, out, false);
  else if (m.encoding == "trigger")
    mono(m, out, true);
  else
    return false;
  return true;
}

void EventPacketDecoder::emit(std::int64_t t, std::uint32_t x, std::uint32_t y, std::uint32_t p,
                              const EventPacketMsg& m, Batch& out) {
  if ((m.width && x >= m.width) || (m.height && y >= m.height) || x > 32767 || y > 32767) {
    count("address_out_of_range");
    return;
  }
  out.events.push_back({t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), static_cast<std::uint8_t>(p)});
}

// libcaer: 8 bytes per event, u32 data (bit 0 valid, bit 1 polarity, bits 2..16 y, bits 17..31
// x) and i32 timestamp [µs]; t [ns] = time_base + ts·1000, a decreasing ts adds 2^31 µs.
void EventPacketDecoder::libcaer(const EventPacketMsg& m, Batch& out) {
  const auto* p = m.events.data();
  const std::size_t n = m.events.size();
  if (n % 8) count("truncated_event_bytes");
  std::int64_t base = static_cast<std::int64_t>(m.time_base);
  std::int64_t prev = 0;
  for (std::size_t i = 0; i + 8 <= n; i += 8) {
    const auto data = load_le<std::uint32_t>(p + i);
    const std::int64_t ts = load_le<std::int32_t>(p + i + 4);
    if (ts < prev) base += (std::int64_t{1} << 31) * 1000;
    prev = ts;
    if (!(data & 1u)) {
      count("invalid_events");
      continue;
    }
    emit(floor_div(base + ts * 1000, 1000), (data >> 17) & 0x7FFF, (data >> 2) & 0x7FFF, (data >> 1) & 1, m, out);
  }
}

// evt3: 16-bit words, code in bits 12..15 (docs/recordings.md). Time state spans messages;
// words before the first TIME_HIGH + TIME_LOW pair carry no usable time and are dropped.
void EventPacketDecoder::evt3(const EventPacketMsg& m, Batch& out) {
  const auto* p = m.events.data();
  const std::size_t n = m.events.size() / 2;
  if (m.events.size() % 2) count("truncated_event_bytes");
  for (std::size_t i = 0; i < n; ++i) {
    const auto w = load_le<std::uint16_t>(p + 2 * i);
    const std::uint32_t code = w >> 12, v = w & 0xFFF;
    if (code == 8) {  // TIME_HIGH: bits 12..23; a drop by more than 10 units is a 2^24 µs rollover
      const std::uint64_t last = evt3_high_ & 0xFFF;
      if (v < last && last - v > 10) evt3_high_ += 1 << 12;
      evt3_high_ = (evt3_high_ & ~std::uint64_t{0xFFF}) | v;
      evt3_seen_high_ = true;  // a TIME_LOW must follow before events have a time
      continue;
    }
    if (code == 6) {  // TIME_LOW
      evt3_low_ = v;
      if (evt3_seen_high_) evt3_valid_ = true;
      continue;
    }
    if (!evt3_valid_) {
      if (code == 2 || code == 4 || code == 5 || code == 0xA) count("events_before_first_time");
      continue;
    }
    const std::int64_t t = static_cast<std::int64_t>((evt3_high_ << 12) | evt3_low_);
    switch (code) {
      case 0: evt3_y_ = v & 0x7FF; break;                                 // ADDR_Y (bit 11: system type)
      case 2: emit(t, v & 0x7FF, evt3_y_, (v >> 11) & 1, m, out); break;  // ADDR_X
      case 3:                                                             // VECT_BASE_X
        evt3_base_x_ = v & 0x7FF;
        evt3_pol_ = (v >> 11) & 1;
        break;
      case 4:  // VECT_12
        for (std::uint32_t k = 0; k < 12; ++k)
          if (v & (1u << k)) emit(t, evt3_base_x_ + k, evt3_y_, evt3_pol_, m, out);
        evt3_base_x_ += 12;
        break;
      case 5:  // VECT_8
        for (std::uint32_t k = 0; k < 8; ++k)
          if (v & (1u << k)) emit(t, evt3_base_x_ + k, evt3_y_, evt3_pol_, m, out);
        evt3_base_x_ += 8;
        break;
      case 0xA:
        out.triggers.push_back({t, static_cast<std::uint8_t>((v >> 8) & 0xF), static_cast<std::uint8_t>(v & 1)});
        break;
      case 7:
      case 0xE:
      case 0xF: break;  // CONTINUED_4, OTHERS, CONTINUED_12: system information
      default: count("unknown_evt3_words"); break;
    }
  }
}

// libcaer_cmp: 16-bit words, code in bits 12..15: 0 TIME_HIGH (bits 12..23 of the offset),
// 1 TIME_LOW (bits 0..11), 2 ADDR_X (11 bits), 3 ADDR_Y (y, polarity bit 11: one event at the
// last x), 4 VECT_BASE_Y (base y, polarity), 5 VECT_8 (8 bits: events at base y + i; base y
// += 8). t [µs] = time_base [µs] + offset; the offset restarts at 0 in every message.
void EventPacketDecoder::libcaer_cmp(const EventPacketMsg& m, Batch& out) {
  const auto* p = m.events.data();
  const std::size_t n = m.events.size() / 2;
  if (m.events.size() % 2) count("truncated_event_bytes");
  std::uint32_t high = 0, low = 0, base_y = 0, pol = 0;
  const auto base = static_cast<std::int64_t>(m.time_base);
  for (std::size_t i = 0; i < n; ++i) {
    const auto w = load_le<std::uint16_t>(p + 2 * i);
    const std::uint32_t code = w >> 12, v = w & 0xFFF;
    const std::int64_t t = base + static_cast<std::int64_t>((high << 12) | low);
    switch (code) {
      case 0: high = v; break;
      case 1: low = v; break;
      case 2: cmp_x_ = v & 0x7FF; break;
      case 3: emit(t, cmp_x_, v & 0x7FF, (v >> 11) & 1, m, out); break;
      case 4:
        base_y = v & 0x7FF;
        pol = (v >> 11) & 1;
        break;
      case 5:
        for (std::uint32_t k = 0; k < 8; ++k)
          if (v & (1u << k)) emit(t, cmp_x_, base_y + k, pol, m, out);
        base_y += 8;
        break;
      default: count("unknown_libcaer_cmp_words"); break;
    }
  }
}

// mono / trigger: 8 bytes (u64 LE) per item: bits 0..31 dt [ns] after time_base [ns]; mono:
// bits 32..47 x, 48..62 y, bit 63 polarity; trigger: bits 48..62 id, bit 63 edge.
void EventPacketDecoder::mono(const EventPacketMsg& m, Batch& out, bool trigger) {
  const auto* p = m.events.data();
  const std::size_t n = m.events.size();
  if (n % 8) count("truncated_event_bytes");
  const auto base = static_cast<std::int64_t>(m.time_base);
  for (std::size_t i = 0; i + 8 <= n; i += 8) {
    const auto w = load_le<std::uint64_t>(p + i);
    const std::int64_t t = floor_div(base + static_cast<std::int64_t>(w & 0xFFFFFFFFu), 1000);
    const auto hi = static_cast<std::uint32_t>((w >> 48) & 0x7FFF);
    const auto bit63 = static_cast<std::uint32_t>(w >> 63);
    if (trigger)
      out.triggers.push_back(
          {t, static_cast<std::uint8_t>(std::min<std::uint32_t>(hi, 255)), static_cast<std::uint8_t>(bit63)});
    else
      emit(t, static_cast<std::uint32_t>((w >> 32) & 0xFFFF), hi, bit63, m, out);
  }
}

// ------------------------------------------------------------------ encoding

EventPacketEncoder::Used EventPacketEncoder::encode(std::span<const events::Event> ev, std::span<const TriggerEvent> tr,
                                                    EventPacketMsg& m, std::vector<std::byte>& payload) {
  Used u;
  payload.clear();
  m.encoding = encoding_;
  auto put16 = [&](std::uint16_t w) {
    payload.push_back(static_cast<std::byte>(w & 0xFF));
    payload.push_back(static_cast<std::byte>(w >> 8));
  };
  if (encoding_ == "libcaer") {
    if (ev.empty()) return u;
    const std::int64_t t0 = ev.front().t_us;
    m.time_base = static_cast<std::uint64_t>(t0) * 1000;
    std::int64_t prev = t0;
    for (const auto& e : ev) {
      // One message holds non-decreasing times less than 2^31 µs after its first event.
      if (e.t_us < prev || e.t_us - t0 > std::numeric_limits<std::int32_t>::max()) break;
      prev = e.t_us;
      const std::uint32_t data = 1u | (e.polarity ? 2u : 0u) | (static_cast<std::uint32_t>(e.y) << 2) |
                                 (static_cast<std::uint32_t>(e.x) << 17);
      const auto ts = static_cast<std::int32_t>(e.t_us - t0);
      const auto at = payload.size();
      payload.resize(at + 8);
      std::memcpy(payload.data() + at, &data, 4);
      std::memcpy(payload.data() + at + 4, &ts, 4);
      ++u.events;
    }
    return u;
  }
  if (encoding_ == "trigger") {
    if (tr.empty()) return u;
    const std::int64_t t0 = tr.front().t_us;
    m.time_base = static_cast<std::uint64_t>(t0) * 1000;
    for (const auto& t : tr) {
      const std::int64_t dt = (t.t_us - t0) * 1000;
      if (dt < 0 || dt > 0xFFFFFFFFll) break;
      const std::uint64_t w = static_cast<std::uint64_t>(dt) | (static_cast<std::uint64_t>(t.channel & 0x7FFF) << 48) |
                              (static_cast<std::uint64_t>(t.edge ? 1 : 0) << 63);
      const auto at = payload.size();
      payload.resize(at + 8);
      std::memcpy(payload.data() + at, &w, 8);
      ++u.triggers;
    }
    return u;
  }
  // evt3: TIME_HIGH + TIME_LOW (and ADDR_Y) at the start of every message so a reader may
  // start at any message; TIME_HIGH again whenever bits 12.. change, stepping at most 2048
  // units (8.4 s) at a time so that the decoder sees every 2^24 µs rollover.
  std::size_t i = 0, j = 0;
  std::int64_t first = INT64_MAX;
  if (!ev.empty()) first = ev.front().t_us;
  if (!tr.empty()) first = std::min(first, tr.front().t_us);
  if (first == INT64_MAX) return u;
  if (!evt3_started_) {
    evt3_shift_ = first >= 0 ? (first >> 24) << 24 : 0;
    evt3_t_ = first - evt3_shift_;
    evt3_started_ = true;
  }
  m.time_base = first >= 0 ? static_cast<std::uint64_t>(first) * 1000 : 0;
  std::int64_t cur = -1;  // stream time of the last TIME_HIGH/LOW written in this message
  std::int32_t y = -1;
  auto set_time = [&](std::int64_t t) {
    if (cur >= 0 && (t >> 12) == (cur >> 12)) {
      if (t != cur) put16(static_cast<std::uint16_t>(0x6000 | (t & 0xFFF)));
      cur = t;
      return;
    }
    std::int64_t h = cur >= 0 ? (cur >> 12) : (evt3_t_ >> 12);
    const std::int64_t target = t >> 12;
    while (target - h > 2048) {
      h += 2048;
      put16(static_cast<std::uint16_t>(0x8000 | (h & 0xFFF)));
    }
    put16(static_cast<std::uint16_t>(0x8000 | (target & 0xFFF)));
    put16(static_cast<std::uint16_t>(0x6000 | (t & 0xFFF)));
    cur = t;
  };
  while (i < ev.size() || j < tr.size()) {
    const bool take_ev = j >= tr.size() || (i < ev.size() && ev[i].t_us <= tr[j].t_us);
    const std::int64_t t = (take_ev ? ev[i].t_us : tr[j].t_us) - evt3_shift_;
    if (t < 0 || t < evt3_t_ - 10 * 4096) {
      // Earlier than the stream allows (time going back by more than the decoder tolerates).
      ++rejected_;
      if (take_ev)
        ++i, ++u.events;
      else
        ++j, ++u.triggers;
      continue;
    }
    set_time(t);
    evt3_t_ = std::max(evt3_t_, t);
    if (take_ev) {
      const auto& e = ev[i++];
      if (e.y != y) {
        put16(static_cast<std::uint16_t>(e.y & 0x7FF));
        y = e.y;
      }
      put16(static_cast<std::uint16_t>(0x2000 | (e.polarity ? 0x800 : 0) | (e.x & 0x7FF)));
      ++u.events;
    } else {
      const auto& g = tr[j++];
      put16(static_cast<std::uint16_t>(0xA000 | ((g.channel & 0xF) << 8) | (g.edge ? 1 : 0)));
      ++u.triggers;
    }
  }
  return u;
}

}  // namespace horizon::io::detail
