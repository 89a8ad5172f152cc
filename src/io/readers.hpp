// src/io/readers.hpp — internal: per-format reader factories and byte helpers.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "horizon/error.hpp"
#include "horizon/io/event_reader.hpp"

namespace horizon::io::detail {

std::unique_ptr<EventReader> make_aedat2_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_aedat31_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_aedat4_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_ecd_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_rosbag1_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_rosbag2_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_mcap_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_dat_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
/// HDF5 is decoded in a helper process (hdf5_reader.cpp); the in-process reader is what runs there.
std::unique_ptr<EventReader> make_hdf5_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_hdf5_reader_in_process(std::unique_ptr<ByteSource> src, const ReaderOptions& o);
std::unique_ptr<EventReader> make_evt_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o, int version);
std::unique_ptr<EventReader> make_capture_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o);

/// What every reader sets up and checks alike: the options, format and file name of its
/// RecordingInfo, header errors thrown as InputError naming the file and offset, and the
/// per-event checks (an address outside a known geometry dropped as "address_out_of_range",
/// a time before the previous event's counted as "non_monotonic_time").
class ReaderBase : public EventReader {
 protected:
  ReaderBase(const ReaderOptions& o, Format f, std::string file) {
    options_ = o;
    info_.format = f;
    info_.file = std::move(file);
  }

  [[noreturn]] void header_error(std::uint64_t off, const std::string& what) const {
    throw InputError(ReadError{info_.file, off, what}.message());
  }
  /// Counts a time earlier than the last one seen (the event is kept).
  void order(std::int64_t t) {
    if (t < last_t_) count("non_monotonic_time");
    last_t_ = t;
  }
  void emit(Batch& out, std::int64_t t, int x, int y, std::uint8_t p) {
    order(t);
    out.events.push_back({t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), p});
  }
  /// emit(), unless (x, y) lies outside the geometry when it is known, or outside what an Event
  /// holds (0..32767) in any case. True if kept.
  bool emit_inside(Batch& out, std::int64_t t, int x, int y, std::uint8_t p) {
    if (x < 0 || y < 0 || x > 32767 || y > 32767 || (info_.geometry_known && !info_.geometry.contains(x, y))) {
      count("address_out_of_range");
      return false;
    }
    emit(out, t, x, y, p);
    return true;
  }

  /// Takes the size a message declares as the recording's, if none is known yet and it is one an
  /// Event can address (1..32767 each way); the batch's events decoded before are then checked
  /// against it (keep_inside). True if it was taken.
  bool adopt_geometry(Batch& out, std::uint32_t w, std::uint32_t h) {
    if (info_.geometry_known || w == 0 || h == 0 || w > 32767 || h > 32767) return false;
    info_.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
    info_.geometry_known = true;
    keep_inside(out, 0);
    return true;
  }

  /// Drops the events of out.events[from..] outside the recording's size when it is known
  /// (address_out_of_range): a decoder that checked each message against the size the message
  /// declares leaves those of a message declaring another size than the recording's.
  void keep_inside(Batch& out, std::size_t from) {
    if (!info_.geometry_known) return;
    const auto first = out.events.begin() + static_cast<std::ptrdiff_t>(from);
    const auto kept = std::remove_if(first, out.events.end(),
                                     [this](const events::Event& e) { return !info_.geometry.contains(e.x, e.y); });
    if (const auto n = static_cast<std::uint64_t>(out.events.end() - kept); n > 0) {
      count("address_out_of_range", n);
      out.events.erase(kept, out.events.end());
    }
  }

  std::int64_t last_t_ = INT64_MIN;
};

/// A reader of one byte stream: owns the source and a buffered view of it.
class StreamReader : public ReaderBase {
 protected:
  StreamReader(std::unique_ptr<ByteSource> src, const ReaderOptions& o, Format f)
      : ReaderBase(o, f, src->name()), src_(std::move(src)), in_(*src_) {}

  std::unique_ptr<ByteSource> src_;
  BufferedInput in_;
};

/// Reads one line of text: the bytes up to a line feed (consumed, not stored) or the end of
/// the input, at most `max` of them, with a trailing CR removed. True if a line feed ended it.
bool read_line(BufferedInput& in, std::string& line, std::size_t max);

/// Sensor size for a camera model name ("DAVIS240C", "DAVIS346B", "DVS128", ...).
bool geometry_for_camera(std::string_view model, events::SensorGeometry& g);

static_assert(std::endian::native == std::endian::little, "horizon io assumes a little-endian host");

template <class T>
inline T load_le(const std::byte* p) noexcept {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
inline T load_be(const std::byte* p) noexcept {
  static_assert(sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8);
  T v;
  if constexpr (sizeof(T) == 2) {
    std::uint16_t u;
    std::memcpy(&u, p, 2);
    u = __builtin_bswap16(u);
    std::memcpy(&v, &u, 2);
  } else if constexpr (sizeof(T) == 4) {
    std::uint32_t u;
    std::memcpy(&u, p, 4);
    u = __builtin_bswap32(u);
    std::memcpy(&v, &u, 4);
  } else {
    std::uint64_t u;
    std::memcpy(&u, p, 8);
    u = __builtin_bswap64(u);
    std::memcpy(&v, &u, 8);
  }
  return v;
}
template <class T>
inline void store_le(std::byte* p, T v) noexcept {
  std::memcpy(p, &v, sizeof v);
}

/// Bounds-checked little-endian view used by hand-written flatbuffer/CDR parsers.
struct Bytes {
  std::span<const std::byte> b;
  [[nodiscard]] bool has(std::uint64_t off, std::uint64_t n) const noexcept {
    return off <= b.size() && n <= b.size() - off;
  }
  template <class T>
  bool get(std::uint64_t off, T& v) const noexcept {
    if (!has(off, sizeof(T))) return false;
    v = load_le<T>(b.data() + off);
    return true;
  }
};

/// Minimal flatbuffer table accessor over a buffer (no size prefix), bounds-checked.
struct FlatTable {
  Bytes buf;
  std::uint64_t table = 0;
  std::uint64_t vtable = 0;
  std::uint16_t vt_size = 0;
  bool ok = false;

  static FlatTable root(std::span<const std::byte> b) {
    FlatTable t{{b}};
    std::uint32_t r = 0;
    if (!t.buf.get(0, r)) return t;
    return at(b, r);
  }
  static FlatTable at(std::span<const std::byte> b, std::uint64_t pos) {
    FlatTable t{{b}};
    std::int32_t so = 0;
    if (!t.buf.get(pos, so)) return t;
    const std::int64_t vt = static_cast<std::int64_t>(pos) - so;
    if (vt < 0) return t;
    t.table = pos;
    t.vtable = static_cast<std::uint64_t>(vt);
    if (!t.buf.get(t.vtable, t.vt_size) || t.vt_size < 4 || (t.vt_size & 1)) return t;
    if (!t.buf.has(t.vtable, t.vt_size)) return t;
    t.ok = true;
    return t;
  }
  /// Offset of field i inside the table, 0 if absent.
  [[nodiscard]] std::uint16_t field(unsigned i) const noexcept {
    if (!ok) return 0;
    const std::uint64_t e = 4 + 2ull * i;
    if (e + 2 > vt_size) return 0;
    std::uint16_t o = 0;
    buf.get(vtable + e, o);
    return o;
  }
  template <class T>
  [[nodiscard]] T scalar(unsigned i, T def) const noexcept {
    const auto o = field(i);
    T v = def;
    if (o == 0 || !buf.get(table + o, v)) return def;
    return v;
  }
  /// Absolute position of the object a uoffset field refers to (0 if absent/bad).
  [[nodiscard]] std::uint64_t ref(unsigned i) const noexcept {
    const auto o = field(i);
    std::uint32_t u = 0;
    if (o == 0 || !buf.get(table + o, u)) return 0;
    const std::uint64_t p = table + o + u;
    return buf.has(p, 4) ? p : 0;
  }
  /// Vector at field i: element count and position of element 0 (elem_size bytes each).
  [[nodiscard]] bool vector(unsigned i, std::size_t elem_size, std::uint32_t& n, std::uint64_t& first) const noexcept {
    const auto p = ref(i);
    if (p == 0) return false;
    if (!buf.get(p, n)) return false;
    first = p + 4;
    return buf.has(first, static_cast<std::uint64_t>(n) * elem_size);
  }
  bool string(unsigned i, std::string& s) const {
    std::uint32_t n = 0;
    std::uint64_t first = 0;
    if (!vector(i, 1, n, first)) return false;
    s.assign(reinterpret_cast<const char*>(buf.b.data() + first), n);
    return true;
  }
};

}  // namespace horizon::io::detail
