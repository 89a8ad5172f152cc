// src/io/aedat4_writer.cpp — hand-built flatbuffers for IOHeader, EVTS and FTAB.
//
// Flatbuffer rules followed: little-endian; uoffsets point forward; a table
// starts with an soffset to its vtable (vtable = table − soffset); scalars are
// aligned to their size relative to the buffer start (the size prefix); every
// field is written explicitly so dataTablePosition can be patched in place.
#include "horizon/io/aedat4_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "aedat4_format.hpp"
#include "compression.hpp"
#include "horizon/error.hpp"
#include "readers.hpp"

namespace horizon::io {
namespace {

using detail::store_le;

struct FbBuilder {
  std::vector<std::byte>& b;
  std::size_t pos() const { return b.size(); }
  void pad_to(std::size_t align) {
    while (b.size() % align) b.push_back(std::byte{0});
  }
  template <class T>
  std::size_t put(T v) {
    const std::size_t at = b.size();
    b.resize(at + sizeof(T));
    store_le<T>(b.data() + at, v);
    return at;
  }
  template <class T>
  void set(std::size_t at, T v) {
    store_le<T>(b.data() + at, v);
  }
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::byte*>(p);
    b.insert(b.end(), c, c + n);
  }
};

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

std::string stream_node(int id, const char* comp, const char* output, const char* description, const char* type,
                        const Aedat4WriterOptions& o) {
  const std::string n = std::to_string(id);
  std::string x;
  x += "        <node name=\"" + n + "\" path=\"/mainloop/Recorder/outInfo/" + n + "/\">\n";
  x += std::string("            <attr key=\"compression\" type=\"string\">") + comp + "</attr>\n";
  x += "            <attr key=\"originalModuleName\" type=\"string\">horizon</attr>\n";
  x += std::string("            <attr key=\"originalOutputName\" type=\"string\">") + output + "</attr>\n";
  x += std::string("            <attr key=\"typeDescription\" type=\"string\">") + description + "</attr>\n";
  x += std::string("            <attr key=\"typeIdentifier\" type=\"string\">") + type + "</attr>\n";
  x += "            <node name=\"info\" path=\"/mainloop/Recorder/outInfo/" + n + "/info/\">\n";
  if (id == 0) {
    x += "                <attr key=\"sizeX\" type=\"int\">" + std::to_string(o.geometry.width) + "</attr>\n";
    x += "                <attr key=\"sizeY\" type=\"int\">" + std::to_string(o.geometry.height) + "</attr>\n";
  }
  x += "                <attr key=\"source\" type=\"string\">" + xml_escape(o.source) + "</attr>\n";
  x += "                <attr key=\"tsOffset\" type=\"long\">" + std::to_string(o.ts_offset_us) + "</attr>\n";
  x += "            </node>\n        </node>\n";
  return x;
}

std::string info_node(const Aedat4WriterOptions& o) {
  const char* comp = o.codec == Aedat4Codec::kLz4 ? "LZ4" : (o.codec == Aedat4Codec::kZstd ? "ZSTD" : "NONE");
  std::string x;
  x += "<dv version=\"2.0\">\n";
  x += "    <node name=\"outInfo\" path=\"/mainloop/Recorder/outInfo/\">\n";
  x += stream_node(0, comp, "events", "Array of events (polarity ON/OFF).", "EVTS", o);
  x += stream_node(1, comp, "imu", "Inertial Measurement Unit data samples.", "IMUS", o);
  x += stream_node(2, comp, "triggers", "External triggers and special signals.", "TRIG", o);
  x += "    </node>\n</dv>\n";
  return x;
}

// A packet's payload as the codec stores it: `raw` itself, or its LZ4 frame / zstd frame in `packed`.
std::span<const std::byte> compressed(Aedat4Codec codec, const std::vector<std::byte>& raw,
                                      std::vector<std::byte>& packed) {
  if (codec == Aedat4Codec::kLz4) {
    detail::lz4_frame_compress(raw, packed);
    return packed;
  }
  if (codec == Aedat4Codec::kZstd) {
    detail::zstd_compress(raw, packed, 3);
    return packed;
  }
  return raw;
}

}  // namespace

Aedat4Writer::Aedat4Writer(const std::filesystem::path& path, Aedat4WriterOptions options)
    : f_(path.string()), options_(std::move(options)) {
  if (options_.packet_events == 0) options_.packet_events = 8192;
  put(detail::kAedat4Version, detail::kAedat4VersionLen);
  // IOHeader: [size][root][IOHE][vtable 10 B + pad][table: soff, compression, pad?, dataTablePosition,
  // infoNode][string]
  std::vector<std::byte> buf;
  FbBuilder fb{buf};
  fb.put<std::uint32_t>(0);  // size prefix (patched)
  const auto root = fb.put<std::uint32_t>(0);
  fb.bytes("IOHE", 4);
  const auto vt = fb.pos();   // 12
  fb.put<std::uint16_t>(10);  // vtable size
  fb.put<std::uint16_t>(20);  // table size
  fb.put<std::uint16_t>(4);   // compression
  fb.put<std::uint16_t>(8);   // dataTablePosition
  fb.put<std::uint16_t>(16);  // infoNode
  fb.pad_to(8);               // table at 24: int64 at 32 is 8-aligned
  const auto table = fb.pos();
  fb.put<std::int32_t>(static_cast<std::int32_t>(table - vt));
  fb.put<std::int32_t>(static_cast<std::int32_t>(options_.codec));
  const auto dtp = fb.put<std::int64_t>(-1);
  const auto str_ref = fb.put<std::uint32_t>(0);
  const std::string xml = info_node(options_);
  const auto str = fb.put<std::uint32_t>(static_cast<std::uint32_t>(xml.size()));
  fb.bytes(xml.data(), xml.size());
  fb.put<std::uint8_t>(0);
  fb.pad_to(4);
  fb.set<std::uint32_t>(root, static_cast<std::uint32_t>(table - 4));
  fb.set<std::uint32_t>(str_ref, static_cast<std::uint32_t>(str - str_ref));
  fb.set<std::uint32_t>(0, static_cast<std::uint32_t>(buf.size() - 4));
  patch_at_ = f_.offset() + dtp;
  put(buf.data(), buf.size());
}

Aedat4Writer::~Aedat4Writer() {
  if (!f_.is_open()) return;
  try {
    close();
  } catch (...) {
    // Destructors must not throw; call close() to see errors.
  }
}

void Aedat4Writer::put(const void* p, std::size_t n) { f_.write(p, n); }

void Aedat4Writer::write(std::span<const events::Event> evs) {
  if (!f_.is_open()) throw RuntimeFailure(f_.path() + ": write after close");
  for (const auto& e : evs) {
    pending_.push_back(e);
    if (pending_.size() >= options_.packet_events) write_packet();
  }
}

void Aedat4Writer::write_imu(std::span<const ImuSample> imu) {
  if (!f_.is_open()) throw RuntimeFailure(f_.path() + ": write after close");
  pending_imu_.insert(pending_imu_.end(), imu.begin(), imu.end());
  if (pending_imu_.size() >= options_.packet_events) write_side_packets();
}

void Aedat4Writer::write_triggers(std::span<const TriggerEvent> triggers) {
  if (!f_.is_open()) throw RuntimeFailure(f_.path() + ": write after close");
  pending_trig_.insert(pending_trig_.end(), triggers.begin(), triggers.end());
  if (pending_trig_.size() >= options_.packet_events) write_side_packets();
}

// Compresses fb_ (a size-prefixed flatbuffer) and writes it as one packet of `stream`.
void Aedat4Writer::emit(std::int32_t stream, std::size_t elements, std::int64_t t0, std::int64_t t1) {
  const std::span<const std::byte> payload = compressed(options_.codec, fb_, packed_);
  const std::int32_t hdr[2] = {stream, static_cast<std::int32_t>(payload.size())};
  put(hdr, 8);
  table_.push_back(
      {static_cast<std::int64_t>(f_.offset()), stream, hdr[1], static_cast<std::int64_t>(elements), t0, t1});
  put(payload.data(), payload.size());
}

void Aedat4Writer::write_packet() {
  if (!pending_.empty()) {
    // EVTS: [size][root=16][EVTS][vtable 6 B][pad 2][table@20: soff=8, uoff=4][vec@28: n][events@32]
    fb_.clear();
    FbBuilder fb{fb_};
    fb.put<std::uint32_t>(static_cast<std::uint32_t>(28 + 16 * pending_.size()));
    fb.put<std::uint32_t>(16);
    fb.bytes("EVTS", 4);
    fb.put<std::uint16_t>(6);
    fb.put<std::uint16_t>(8);
    fb.put<std::uint16_t>(4);
    fb.put<std::uint16_t>(0);
    fb.put<std::int32_t>(8);
    fb.put<std::uint32_t>(4);
    fb.put<std::uint32_t>(static_cast<std::uint32_t>(pending_.size()));
    for (const auto& e : pending_) {
      std::byte rec[16] = {};
      store_le<std::int64_t>(rec, e.t_us);
      store_le<std::int16_t>(rec + 8, e.x);
      store_le<std::int16_t>(rec + 10, e.y);
      rec[12] = std::byte{static_cast<unsigned char>(e.polarity ? 1 : 0)};
      fb.bytes(rec, 16);
    }
    emit(0, pending_.size(), pending_.front().t_us, pending_.back().t_us);
    events_ += pending_.size();
    pending_.clear();
  }
  write_side_packets();
}

// IMUS / TRIG packets: [size][root uoff][ID][root vtable: 6, 8, 4][pad][root table: soff,
// uoff -> vector][vector: n, n uoffs][per element: vtable, 8-aligned table].
void Aedat4Writer::write_side_packets() {
  auto packet = [&](const char* id, std::size_t n, auto&& element) {
    fb_.clear();
    FbBuilder fb{fb_};
    fb.put<std::uint32_t>(0);  // size prefix, patched
    const auto root_ref = fb.put<std::uint32_t>(0);
    fb.bytes(id, 4);
    const auto vt = fb.put<std::uint16_t>(6);
    fb.put<std::uint16_t>(8);
    fb.put<std::uint16_t>(4);
    fb.pad_to(4);
    const auto root = fb.put<std::int32_t>(0);
    fb.set<std::int32_t>(root, static_cast<std::int32_t>(root - vt));
    fb.set<std::uint32_t>(root_ref, static_cast<std::uint32_t>(root - 4));
    const auto vec_ref = fb.put<std::uint32_t>(0);
    const auto vec = fb.put<std::uint32_t>(static_cast<std::uint32_t>(n));
    fb.set<std::uint32_t>(vec_ref, static_cast<std::uint32_t>(vec - vec_ref));
    const auto offs = fb.pos();
    for (std::size_t i = 0; i < n; ++i) fb.put<std::uint32_t>(0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto table = element(fb, i);
      fb.set<std::uint32_t>(offs + 4 * i, static_cast<std::uint32_t>(table - (offs + 4 * i)));
    }
    fb.pad_to(8);
    fb.set<std::uint32_t>(0, static_cast<std::uint32_t>(fb_.size() - 4));
  };
  if (!pending_imu_.empty()) {
    // IMU table: timestamp (field 0, int64), temperature (1), accelerometer X/Y/Z (2-4), gyroscope X/Y/Z (5-7).
    packet("IMUS", pending_imu_.size(), [&](FbBuilder& fb, std::size_t i) {
      const auto& s = pending_imu_[i];
      while ((fb.pos() + 20) % 8) fb.put<std::uint8_t>(0);
      const auto v = fb.put<std::uint16_t>(20);
      fb.put<std::uint16_t>(40);
      const std::uint16_t offs[8] = {8, 4, 16, 20, 24, 28, 32, 36};
      for (auto o : offs) fb.put<std::uint16_t>(o);
      const auto t = fb.put<std::int32_t>(0);
      fb.set<std::int32_t>(t, static_cast<std::int32_t>(t - v));
      fb.put<float>(s.temperature_c);
      fb.put<std::int64_t>(s.t_us);
      for (float a : s.accel_g) fb.put<float>(a);
      for (float g : s.gyro_dps) fb.put<float>(g);
      return t;
    });
    emit(1, pending_imu_.size(), pending_imu_.front().t_us, pending_imu_.back().t_us);
    pending_imu_.clear();
  }
  if (!pending_trig_.empty()) {
    // Trigger table: timestamp (field 0, int64), type (1, int8).
    packet("TRIG", pending_trig_.size(), [&](FbBuilder& fb, std::size_t i) {
      const auto& s = pending_trig_[i];
      while ((fb.pos() + 8) % 8) fb.put<std::uint8_t>(0);
      const auto v = fb.put<std::uint16_t>(8);
      fb.put<std::uint16_t>(16);
      fb.put<std::uint16_t>(8);
      fb.put<std::uint16_t>(4);
      const auto t = fb.put<std::int32_t>(0);
      fb.set<std::int32_t>(t, static_cast<std::int32_t>(t - v));
      fb.put<std::int8_t>(static_cast<std::int8_t>(s.edge ? 1 : 2));
      fb.put<std::uint8_t>(0);
      fb.put<std::uint16_t>(0);
      fb.put<std::int64_t>(s.t_us);
      return t;
    });
    emit(2, pending_trig_.size(), pending_trig_.front().t_us, pending_trig_.back().t_us);
    pending_trig_.clear();
  }
}

void Aedat4Writer::close() {
  if (!f_.is_open()) return;
  write_packet();
  const std::uint64_t table_at = f_.offset();
  // FTAB: [size][root][FTAB][vt root 6 B][vt def 14 B][root table@32: soff, uoff][vec@40: n, offsets][defs, 8-aligned]
  fb_.clear();
  FbBuilder fb{fb_};
  fb.put<std::uint32_t>(0);
  fb.put<std::uint32_t>(28);
  fb.bytes("FTAB", 4);
  const auto vt_root = fb.put<std::uint16_t>(6);
  fb.put<std::uint16_t>(8);
  fb.put<std::uint16_t>(4);
  const auto vt_def = fb.put<std::uint16_t>(14);
  fb.put<std::uint16_t>(48);
  for (int o = 8; o <= 40; o += 8) fb.put<std::uint16_t>(static_cast<std::uint16_t>(o));
  const auto root = fb.pos();  // 32
  fb.put<std::int32_t>(static_cast<std::int32_t>(root - vt_root));
  fb.put<std::uint32_t>(4);  // vector right after
  fb.put<std::uint32_t>(static_cast<std::uint32_t>(table_.size()));
  const auto offs = fb.pos();
  for (std::size_t i = 0; i < table_.size(); ++i) fb.put<std::uint32_t>(0);
  for (std::size_t i = 0; i < table_.size(); ++i) {
    fb.pad_to(8);
    const auto t = fb.pos();
    fb.set<std::uint32_t>(offs + 4 * i, static_cast<std::uint32_t>(t - (offs + 4 * i)));
    fb.put<std::int32_t>(static_cast<std::int32_t>(t - vt_def));
    fb.put<std::int32_t>(0);
    fb.put<std::int64_t>(table_[i].byte_offset);
    fb.put<std::int32_t>(table_[i].stream_id);
    fb.put<std::int32_t>(table_[i].size);
    fb.put<std::int64_t>(table_[i].elements);
    fb.put<std::int64_t>(table_[i].t_start);
    fb.put<std::int64_t>(table_[i].t_end);
  }
  fb.set<std::uint32_t>(0, static_cast<std::uint32_t>(fb_.size() - 4));
  const std::span<const std::byte> payload = compressed(options_.codec, fb_, packed_);
  put(payload.data(), payload.size());
  // Patch IOHeader.dataTablePosition.
  std::byte pos[8];
  store_le<std::int64_t>(pos, static_cast<std::int64_t>(table_at));
  const bool patched = f_.patch(patch_at_, pos, sizeof pos);
  if (!f_.close() || !patched) throw RuntimeFailure(f_.path() + ": cannot finalise the AEDAT 4.0 file");
}

}  // namespace horizon::io
