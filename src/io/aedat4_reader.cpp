// src/io/aedat4_reader.cpp — DV AEDAT 4.0: IOHeader flatbuffer, LZ4/zstd packets, EVTS + IMUS.
//
// Packets are read one at a time (memory bounded by the largest packet); EVTS
// events are delivered in slices of batch_events. IMUS samples and TRIG
// external-input edges are exposed; FRME and unknown streams are skipped by size. The FileDataTable is
// parsed when present (attributes "data_table_*"), never required; but when the IOHeader names one
// (dataTablePosition ≥ 0) that is missing or cut, the file was cut short: a fault after the last packet.
#include <algorithm>
#include <cstring>

#include "aedat4_format.hpp"
#include "compression.hpp"
#include "horizon/error.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

class Aedat4Reader final : public StreamReader {
 public:
  Aedat4Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : StreamReader(std::move(src), o, Format::kAedat4) {
    parse_header();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    for (;;) {
      if (slice_pos_ < slice_count_) {
        deliver_slice(out);
        return ReadStatus::kOk;
      }
      if (failed_) return ReadStatus::kError;
      if (done_) return ReadStatus::kEnd;
      read_packet(out);
      if (!out.imu.empty() || !out.triggers.empty()) return ReadStatus::kOk;
    }
  }

 private:
  void parse_header() {
    char ver[kAedat4VersionLen];
    if (!in_.read(ver, sizeof ver) || std::memcmp(ver, kAedat4Version, sizeof ver) != 0)
      header_error(0, "the AEDAT 4.0 version line \"#!AER-DAT4.0\\r\\n\"");
    std::uint32_t n = 0;
    if (!in_.read(&n, 4)) header_error(14, "the u32 IOHeader size");
    if (n > in_.remaining() || n < 8)
      header_error(14, "an IOHeader size within the file (got " + std::to_string(n) + ")");
    std::vector<std::byte> hdr(n);
    in_.read(hdr.data(), n);
    if (std::memcmp(hdr.data() + 4, "IOHE", 4) != 0) header_error(22, "the IOHeader identifier \"IOHE\"");
    const auto t = FlatTable::root(hdr);
    if (!t.ok) header_error(18, "a valid IOHeader flatbuffer table");
    compression_ = t.scalar<std::int32_t>(0, 0);
    data_table_ = t.scalar<std::int64_t>(1, -1);
    std::string xml;
    t.string(2, xml);
    if (compression_ < 0 || compression_ > 4)
      header_error(18, "compression 0..4 in the IOHeader (got " + std::to_string(compression_) + ")");
    static const char* kNames[] = {"none", "lz4", "lz4_high", "zstd", "zstd_high"};
    info_.attributes["compression"] = kNames[compression_];
    info_.attributes["data_table_position"] = std::to_string(data_table_);
    streams_ = parse_aedat4_info_node(xml);
    for (const auto& s : streams_) {
      info_.attributes["stream." + std::to_string(s.id)] = s.type;
      if (s.type == "EVTS" && !info_.geometry_known && s.size_x > 0 && s.size_y > 0 && s.size_x < 65536 &&
          s.size_y < 65536) {
        info_.geometry = {static_cast<std::uint16_t>(s.size_x), static_cast<std::uint16_t>(s.size_y)};
        info_.geometry_known = true;
        const auto us = s.source.find('_');
        info_.camera = s.source.substr(0, us);
        if (us != std::string::npos) info_.serial = s.source.substr(us + 1);
      }
    }
    packets_start_ = in_.offset();
    read_data_table();
    in_.seek(packets_start_);
  }

  std::string stream_type(int id) const {
    for (const auto& s : streams_)
      if (s.id == id) return s.type;
    return {};
  }

  // Decompresses into packet_ (contexts reused across packets) and sets
  // packet_data_/packet_len_; uncompressed packets are used in place in raw_.
  bool decompress(std::size_t size, std::uint64_t at) {
    const std::span<const std::byte> payload(raw_.data(), size);
    std::string why;
    bool ok = true;
    std::size_t n = 0;
    switch (compression_) {
      case 0:
        packet_data_ = raw_.data();
        packet_len_ = size;
        return true;
      case 1:
      case 2:
        if (!lz4_) lz4_ = std::make_unique<Lz4FrameDecoder>();
        ok = lz4_->decompress(payload, packet_, n, why);
        break;
      default:
        if (!zstd_) zstd_ = std::make_unique<ZstdDecoder>();
        ok = zstd_->decompress(payload, packet_, n, why);
        break;
    }
    if (!ok) {
      if (!fault(at, why)) failed_ = true;
      return false;
    }
    packet_data_ = packet_.data();
    packet_len_ = n;
    return true;
  }

  void read_data_table() {
    if (data_table_ < 0) return;
    const auto pos = static_cast<std::uint64_t>(data_table_);
    if (pos < packets_start_ || pos >= in_.size()) {
      info_.attributes["data_table"] = "missing (position beyond the end: truncated file)";
      table_problem_ = "the FileDataTable at byte " + std::to_string(pos) +
                       " that the IOHeader names (the file ends after " + std::to_string(in_.size()) +
                       " bytes: cut short)";
      return;
    }
    std::vector<std::byte> raw(
        static_cast<std::size_t>(std::min<std::uint64_t>(in_.size() - pos, kMaxDecompressedBytes)));
    in_.seek(pos);
    in_.read(raw.data(), raw.size());
    std::vector<std::byte> tab;
    std::string why;
    if (raw.size() >= 12 && std::memcmp(raw.data() + 8, "FTAB", 4) == 0)
      tab = raw;
    else if (compression_ == 1 || compression_ == 2)
      lz4_frame_decompress(raw, tab, why);
    else if (compression_ >= 3)
      zstd_decompress(raw, tab, why);
    // The table is a size-prefixed flatbuffer: fewer bytes than its prefix says is a cut table.
    std::uint32_t declared = 0;
    if (tab.size() >= 4) std::memcpy(&declared, tab.data(), 4);
    if (tab.size() < 12 || std::memcmp(tab.data() + 8, "FTAB", 4) != 0 || declared > tab.size() - 4) {
      info_.attributes["data_table"] = "unreadable";
      table_problem_ = "a whole FileDataTable at byte " + std::to_string(pos) +
                       " (the file is cut short or damaged there" + (why.empty() ? std::string(")") : ": " + why + ")");
      return;
    }
    const std::span<const std::byte> b(tab.data() + 4, tab.size() - 4);
    const auto root = FlatTable::root(b);
    std::uint32_t n = 0;
    std::uint64_t first = 0;
    if (!root.vector(0, 4, n, first)) {
      info_.attributes["data_table"] = "unreadable";
      return;
    }
    std::int64_t elements = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
      std::uint32_t off = 0;
      root.buf.get(first + 4ull * i, off);
      const auto def = FlatTable::at(b, first + 4ull * i + off);
      elements += def.scalar<std::int64_t>(2, 0);
    }
    info_.attributes["data_table"] = "present";
    info_.attributes["data_table_packets"] = std::to_string(n);
    info_.attributes["data_table_elements"] = std::to_string(elements);
  }

  void read_packet(Batch& out) {
    const std::uint64_t at = in_.offset();
    if (in_.at_end() || (data_table_ >= 0 && at >= static_cast<std::uint64_t>(data_table_))) {
      done_ = true;
      // Every packet before the table has been read: now a missing or cut table is reported.
      if (!table_problem_.empty() &&
          !fault(data_table_ >= 0 ? std::min<std::uint64_t>(static_cast<std::uint64_t>(data_table_), in_.size()) : at,
                 table_problem_))
        failed_ = true;
      return;
    }
    std::int32_t hdr[2] = {0, 0};
    if (!in_.read(hdr, 8)) {
      done_ = true;
      if (!fault(at, "an 8-byte packet header (stream id, size); file ends after " + std::to_string(in_.remaining()) +
                         " bytes"))
        failed_ = true;
      return;
    }
    const std::int32_t id = hdr[0], size = hdr[1];
    if (size < 0 || static_cast<std::uint64_t>(size) > in_.remaining()) {
      done_ = true;  // cannot resync without a valid size
      if (!fault(at, "a packet of " + std::to_string(size) + " bytes (only " + std::to_string(in_.remaining()) +
                         " remain: truncated or corrupt)"))
        failed_ = true;
      return;
    }
    const std::string type = stream_type(id);
    if (type != "EVTS" && type != "IMUS" && type != "TRIG") {
      skip(type.empty() ? "unknown_stream_packets" : "frame_packets");
      in_.skip(static_cast<std::uint64_t>(size));
      return;
    }
    raw_.grow(static_cast<std::size_t>(size));
    in_.read(raw_.data(), static_cast<std::size_t>(size));
    if (!decompress(static_cast<std::size_t>(size), at + 8)) return;
    if (packet_len_ < 12 || std::memcmp(packet_data_ + 8, type.data(), 4) != 0) {
      if (!fault(at + 8, "a size-prefixed \"" + type + "\" flatbuffer")) failed_ = true;
      return;
    }
    const std::span<const std::byte> b(packet_data_ + 4, packet_len_ - 4);
    const auto root = FlatTable::root(b);
    std::uint32_t n = 0;
    std::uint64_t first = 0;
    if (type == "EVTS") {
      if (!root.ok || (root.field(0) != 0 && !root.vector(0, 16, n, first))) {
        if (!fault(at + 8, "an EVTS packet whose event vector fits in the packet")) failed_ = true;
        return;
      }
      slice_base_ = 4 + first;
      slice_pos_ = 0;
      slice_count_ = n;
      return;
    }
    if (!root.ok || (root.field(0) != 0 && !root.vector(0, 4, n, first))) {
      if (!fault(at + 8, "an " + type + " packet whose element vector fits in the packet")) failed_ = true;
      return;
    }
    // The n tables of the element vector at `first`; one that does not parse is counted.
    const auto each_table = [&](const char* malformed, auto&& use) {
      for (std::uint32_t i = 0; i < n; ++i) {
        std::uint32_t off = 0;
        root.buf.get(first + 4ull * i, off);
        const auto t = FlatTable::at(b, first + 4ull * i + off);
        if (t.ok)
          use(t);
        else
          count(malformed);
      }
    };
    if (type == "TRIG") {
      // Trigger table: timestamp (int64), type (int8). External input/generator edges and
      // pulses are triggers; timestamp resets and frame/exposure markers are not.
      each_table("trigger_malformed", [&](const FlatTable& t) {
        const auto kind = t.scalar<std::int8_t>(1, 0);
        const auto ts = t.scalar<std::int64_t>(0, 0);
        if (kind == 1 || kind == 3 || kind == 4)
          out.triggers.push_back({ts, 0, 1});
        else if (kind == 2 || kind == 5)
          out.triggers.push_back({ts, 0, 0});
        else
          skip("trigger_markers");  // timestamp reset, frame / exposure begin and end
      });
      return;
    }
    each_table("imu_malformed", [&](const FlatTable& t) {
      ImuSample s;
      s.t_us = t.scalar<std::int64_t>(0, 0);
      s.temperature_c = t.scalar<float>(1, NAN);
      for (unsigned k = 0; k < 3; ++k) {
        s.accel_g[k] = t.scalar<float>(2 + k, 0.f);
        s.gyro_dps[k] = t.scalar<float>(5 + k, 0.f);
      }
      out.imu.push_back(s);
    });
  }

  void deliver_slice(Batch& out) {
    const std::size_t k = slice_size();
    out.events.resize(k);
    std::memcpy(static_cast<void*>(out.events.data()), packet_data_ + slice_base_ + 16 * slice_pos_, 16 * k);
    out.events.resize(filter(out.events.data(), k));
    slice_pos_ += k;
  }

  [[nodiscard]] std::size_t slice_size() const {
    return std::min<std::size_t>(slice_count_ - slice_pos_, std::max<std::size_t>(1, options_.batch_events));
  }

  // Normalises polarity, drops (and counts) out-of-sensor events, counts time
  // disorder; compacts ev[0, k) in place and returns the survivors.
  std::size_t filter(events::Event* ev, std::size_t k) {
    const int W = info_.geometry.width, H = info_.geometry.height;
    std::size_t w = 0;
    for (std::size_t i = 0; i < k; ++i) {
      auto e = ev[i];
      e.polarity = e.polarity ? 1 : 0;
      if (info_.geometry_known && (e.x < 0 || e.y < 0 || e.x >= W || e.y >= H)) {
        count("address_out_of_range");
        continue;
      }
      order(e.t_us);
      ev[w++] = e;
    }
    return w;
  }

 public:
  // The batches of next(). EVTS slices are filtered in place in the packet
  // buffer (ours: decompressed, or the raw read) and handed out as spans when
  // the event vector is 8-byte aligned there; otherwise they are copied into
  // scratch_ as next() does.
  ReadStatus next_view(BatchView& out) override {
    out = {};
    for (;;) {
      if (slice_pos_ < slice_count_) {
        if (reinterpret_cast<std::uintptr_t>(packet_data_ + slice_base_) % alignof(events::Event) == 0) {
          const std::size_t k = slice_size();
          auto* ev = reinterpret_cast<events::Event*>(packet_data_ + slice_base_ + 16 * slice_pos_);
          const std::size_t n = filter(ev, k);
          slice_pos_ += k;
          out.events = std::span<const events::Event>(ev, n);
          return ReadStatus::kOk;
        }
        scratch_.clear();
        deliver_slice(scratch_);
        out.events = scratch_.events;
        return ReadStatus::kOk;
      }
      if (failed_) return ReadStatus::kError;
      if (done_) return ReadStatus::kEnd;
      scratch_.clear();
      read_packet(scratch_);
      if (!scratch_.imu.empty() || !scratch_.triggers.empty()) {
        out.imu = scratch_.imu;
        out.triggers = scratch_.triggers;
        return ReadStatus::kOk;
      }
    }
  }

 private:
  std::int32_t compression_ = 0;
  std::int64_t data_table_ = -1;
  std::string table_problem_;  ///< why the FileDataTable named by the IOHeader is missing or unreadable
  std::vector<Aedat4Stream> streams_;
  std::uint64_t packets_start_ = 0;
  ByteBuffer raw_, packet_;           ///< grow-only (raw_: the packet as read, packet_: decompressed)
  std::byte* packet_data_ = nullptr;  ///< the current packet (in raw_ or packet_)
  Batch scratch_;                     ///< next_view() storage when a view cannot be used
  std::size_t packet_len_ = 0;
  std::unique_ptr<Lz4FrameDecoder> lz4_;
  std::unique_ptr<ZstdDecoder> zstd_;
  std::size_t slice_base_ = 0, slice_pos_ = 0, slice_count_ = 0;
  bool done_ = false, failed_ = false;
};

}  // namespace

std::unique_ptr<EventReader> make_aedat4_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Aedat4Reader>(std::move(src), o);
}

}  // namespace horizon::io::detail
