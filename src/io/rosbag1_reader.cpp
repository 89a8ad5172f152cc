// src/io/rosbag1_reader.cpp — ROS 1 bag format 2.0: dvs_msgs/EventArray (and
// prophesee_event_msgs/EventArray), event_camera_msgs/EventPacket and
// event_array_msgs/EventArray (every event_camera codec encoding), sensor_msgs/Imu;
// every other connection is counted as skipped under its topic and type.
//
// Records (u32 header length, name=value fields, u32 data length, data) are read
// in file order; CHUNK records are decompressed one at a time (none, lz4 frame
// as roslz4 writes it, bz2) and their CONNECTION and MSG_DATA records handled.
// Index records are skipped. Times: ROS sec/nsec rounded to µs.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include "compression.hpp"
#include "event_packet.hpp"
#include "horizon/error.hpp"
#include "horizon/units.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

constexpr std::uint8_t kOpMsgData = 0x02, kOpBagHeader = 0x03, kOpChunk = 0x05, kOpConnection = 0x07;
constexpr std::uint32_t kMaxRecordBytes = 1u << 30;

using Fields = std::map<std::string, std::string>;

bool parse_fields(std::span<const std::byte> h, Fields& f) {
  std::size_t i = 0;
  while (i < h.size()) {
    if (i + 4 > h.size()) return false;
    const auto n = load_le<std::uint32_t>(h.data() + i);
    i += 4;
    if (n > h.size() - i) return false;
    const std::string_view s(reinterpret_cast<const char*>(h.data() + i), n);
    const auto eq = s.find('=');
    if (eq == std::string_view::npos) return false;
    f[std::string(s.substr(0, eq))] = std::string(s.substr(eq + 1));
    i += n;
  }
  return true;
}

template <class T>
T field_le(const Fields& f, const char* k, T def) {
  const auto it = f.find(k);
  if (it == f.end() || it->second.size() < sizeof(T)) return def;
  return load_le<T>(reinterpret_cast<const std::byte*>(it->second.data()));
}

std::int64_t ros_time_us(std::uint32_t sec, std::uint32_t nsec) {
  return static_cast<std::int64_t>(sec) * 1'000'000 + (static_cast<std::int64_t>(nsec) + 500) / 1000;
}

class Rosbag1Reader final : public StreamReader {
 public:
  Rosbag1Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : StreamReader(std::move(src), o, Format::kRosBag1) {
    char magic[13];
    if (!in_.read(magic, 13) || std::memcmp(magic, "#ROSBAG V2.0\n", 13) != 0)
      header_error(0, "the ROS bag magic \"#ROSBAG V2.0\\n\"");
    preload_connections();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    while (out.empty()) {
      if (failed_) return ReadStatus::kError;
      if (chunk_pos_ < chunk_.size()) {
        chunk_record(out);
        continue;
      }
      if (in_.at_end()) return at_end();
      top_record(out);
    }
    return ReadStatus::kOk;
  }

 private:
  // Reads header fields + data of one record from `b` at `pos` (chunk) — returns false if malformed.
  static bool split_record(std::span<const std::byte> b, std::size_t& pos, Fields& f,
                           std::span<const std::byte>& data) {
    if (b.size() - pos < 4) return false;
    const auto hl = load_le<std::uint32_t>(b.data() + pos);
    if (hl > b.size() - pos - 4) return false;
    if (!parse_fields(b.subspan(pos + 4, hl), f)) return false;
    const std::size_t dpos = pos + 4 + hl;
    if (b.size() - dpos < 4) return false;
    const auto dl = load_le<std::uint32_t>(b.data() + dpos);
    if (dl > b.size() - dpos - 4) return false;
    data = b.subspan(dpos + 4, dl);
    pos = dpos + 4 + dl;
    return true;
  }

  // The index section (bag header index_pos) repeats every connection record;
  // reading it first keeps messages decodable even if the chunk that first
  // declared their connection is corrupt.
  //
  // A bag starts with its bag header record (op 3): a file that ends before it was cut short.
  // A bag its writer closed has index_pos > 0, the offset of that index section: if it lies at
  // or beyond the end of the file, the file was cut short (reported when the records before the
  // cut have been read). index_pos 0 is a bag that was never closed: it is read by a linear scan
  // with a warning, and one that holds no record after its header is an error.
  void preload_connections() {
    const std::uint64_t start = in_.offset();
    const auto cut = [&](const std::string& what) { header_error(start, what + " (the file was cut short)"); };
    std::uint32_t hl = 0;
    if (!in_.read(&hl, 4) || hl > in_.remaining() || hl > (1u << 20))
      cut("the bag header record (op=3) after the magic");
    std::vector<std::byte> h(hl);
    in_.read(h.data(), hl);
    Fields f;
    if (!parse_fields(h, f) || !f.count("op") || static_cast<std::uint8_t>(f["op"][0]) != kOpBagHeader)
      return in_.seek(start);  // not a bag header: the records are read as they come
    std::uint32_t hdl = 0;
    if (!in_.read(&hdl, 4) || hdl > in_.remaining()) cut("the bag header record's data (its padding)");
    const auto index_pos = field_le<std::uint64_t>(f, "index_pos", 0);
    index_pos_ = index_pos;
    first_record_ = start + 8 + hl + hdl;
    info_.attributes["index_pos"] = std::to_string(index_pos);
    if (index_pos == 0)
      warn(
          "the bag was not closed by its writer (index_pos 0, no index section): read by a linear scan; "
          "a cut at a record boundary cannot be told from the end of such a bag");
    if (index_pos > start && index_pos < in_.size()) {
      in_.seek(index_pos);
      Batch unused;
      while (!in_.at_end() && !failed_) {
        const std::uint64_t at = in_.offset();
        std::uint32_t rl = 0, dl = 0;
        if (!in_.read(&rl, 4) || rl > in_.remaining() || rl > (1u << 20)) break;
        h.resize(rl);
        in_.read(h.data(), rl);
        Fields rf;
        if (!parse_fields(h, rf) || !rf.count("op") || !in_.read(&dl, 4) || dl > in_.remaining()) break;
        if (static_cast<std::uint8_t>(rf["op"][0]) == kOpConnection) {
          data_.resize(dl);
          in_.read(data_.data(), dl);
          handle(kOpConnection, rf, data_, unused, at);
        } else {
          in_.skip(dl);
        }
      }
    }
    in_.seek(start);
  }

  ReadStatus at_end() {
    if (!end_checked_) {
      end_checked_ = true;
      const std::uint64_t size = in_.size();
      bool bad = false;
      if (index_pos_ > 0 && index_pos_ >= size)
        bad = !fault(size, "the index section at byte " + std::to_string(index_pos_) +
                               " that the bag header names (the file ends after " + std::to_string(size) +
                               " bytes: cut short)");
      else if (index_pos_ == 0 && first_record_ > 0 && first_record_ >= size)
        bad = !fault(size, "records after the bag header (an unclosed bag that holds nothing, or one cut short)");
      if (bad) return ReadStatus::kError;
    }
    return ReadStatus::kEnd;
  }

  void top_record(Batch& out) {
    const std::uint64_t at = in_.offset();
    std::uint32_t hl = 0, dl = 0;
    auto bad = [&](const std::string& what) {
      if (!fault(at, what)) failed_ = true;
      in_.skip(in_.remaining());
    };
    if (!in_.read(&hl, 4) || hl > kMaxRecordBytes || hl > in_.remaining())
      return bad("a record header length within the file");
    header_.resize(hl);
    in_.read(header_.data(), hl);
    Fields f;
    if (!parse_fields(header_, f) || !f.count("op"))
      return bad("record header fields (u32 length, name=value) with an op");
    if (!in_.read(&dl, 4) || dl > kMaxRecordBytes || dl > in_.remaining())
      return bad("a record data length within the file");
    const auto op = static_cast<std::uint8_t>(f["op"][0]);
    if (op == kOpChunk) {
      raw_.resize(dl);
      in_.read(raw_.data(), dl);
      const std::string comp = f.count("compression") ? f["compression"] : "none";
      const auto size = field_le<std::uint32_t>(f, "size", 0);
      std::string why;
      bool ok = true;
      if (comp == "none")
        chunk_ = raw_;
      else if (comp == "lz4")
        ok = lz4_frame_decompress(raw_, chunk_, why);
      else if (comp == "bz2")
        ok = bz2_decompress(raw_, size, chunk_, why);
      else {
        ok = false;
        why = "compression none, lz4 or bz2 (got \"" + comp + "\")";
      }
      if (ok && chunk_.size() != size) {
        ok = false;
        why = "a chunk of " + std::to_string(size) + " bytes after decompression";
      }
      if (!ok) {
        chunk_.clear();
        if (!fault(at, why)) failed_ = true;
        return;
      }
      chunk_pos_ = 0;
      chunk_at_ = at;
      return;
    }
    data_.resize(dl);
    in_.read(data_.data(), dl);
    if (op == kOpBagHeader) return;
    handle(op, f, data_, out, at);
  }

  void chunk_record(Batch& out) {
    Fields f;
    std::span<const std::byte> data;
    const std::size_t start = chunk_pos_;
    if (!split_record(chunk_, chunk_pos_, f, data) || !f.count("op")) {
      chunk_.clear();
      chunk_pos_ = 0;
      if (!fault(chunk_at_,
                 "well-formed records inside the chunk (at decompressed byte " + std::to_string(start) + ")"))
        failed_ = true;
      return;
    }
    handle(static_cast<std::uint8_t>(f["op"][0]), f, data, out, chunk_at_);
    if (chunk_pos_ >= chunk_.size()) {
      chunk_.clear();
      chunk_pos_ = 0;
    }
  }

  void handle(std::uint8_t op, const Fields& f, std::span<const std::byte> data, Batch& out, std::uint64_t at) {
    if (op == kOpConnection) {
      Fields c;
      if (!parse_fields(data, c)) {
        count("malformed_connection");
        return;
      }
      const auto id = field_le<std::uint32_t>(f, "conn", 0xFFFFFFFF);
      const std::string type = c.count("type") ? c["type"] : "";
      types_[id] = type;
      topics_[id] = f.count("topic") ? f.at("topic") : (c.count("topic") ? c["topic"] : "");
      if (type == "dvs_msgs/EventArray" && f.count("topic")) info_.attributes["topic"] = f.at("topic");
      return;
    }
    if (op != kOpMsgData) return;
    const auto id = field_le<std::uint32_t>(f, "conn", 0xFFFFFFFF);
    const auto it = types_.find(id);
    if (it == types_.end()) {
      count("message_without_connection");
      return;
    }
    const std::string& type = it->second;
    const std::string& topic = topics_[id];
    if (type == "dvs_msgs/EventArray" || type == "prophesee_event_msgs/EventArray") {
      auto& st = stream(topic, type);
      ++st.messages;
      const auto n0 = out.events.size();
      event_array(data, out, at);
      for (std::size_t i = n0; i < out.events.size(); ++i) st.add(out.events[i].t_us);
    } else if (type == "event_camera_msgs/EventPacket" || type == "event_array_msgs/EventArray") {
      packet(topic, type, id, data, out, at);
    } else if (type == "sensor_msgs/Imu") {
      auto& st = stream(topic, type);
      ++st.messages;
      const auto n0 = out.imu.size();
      imu(data, out);
      if (out.imu.size() > n0) st.add(out.imu.back().t_us);
    } else {
      auto& st = stream(topic, type);
      st.decoded = false;
      ++st.messages;
      const std::string kind = "topic " + topic + " (" + type + ") messages";
      if (type.find("Event") != std::string::npos) {
        skip_event_data(kind, 1,
                        "topic " + topic + ": message type " + type +
                            " is not one horizon decodes; its events were "
                            "skipped");
      } else {
        if (skipped_.find(kind) == skipped_.end())
          warn("topic " + topic + " (" + type + ") holds no events or IMU samples: skipped");
        skip(kind);
      }
    }
  }

  void packet(const std::string& topic, const std::string& type, std::uint32_t conn, std::span<const std::byte> d,
              Batch& out, std::uint64_t at) {
    EventPacketMsg p;
    if (!parse_event_packet_ros1(d, p)) {
      if (!fault(at, "a complete " + type + " message on " + topic)) failed_ = true;
      return;
    }
    if (adopt_geometry(out, p.width, p.height)) {
      info_.attributes["topic"] = topic;
      info_.attributes["encoding"] = p.encoding;
    }
    auto& st = stream(topic, type, p.encoding);
    ++st.messages;
    auto& dec = decoders_[conn];
    const auto e0 = out.events.size(), t0 = out.triggers.size();
    if (!dec.decode(p, out)) {
      st.decoded = false;
      skip_event_data("encoding " + p.encoding + " (topic " + topic + ") messages", 1,
                      "topic " + topic + " (" + type + "): encoding \"" + p.encoding +
                          "\" is not one horizon decodes (evt3, libcaer, libcaer_cmp, mono, trigger); its events were "
                          "skipped");
      return;
    }
    for (const auto& [k, n] : dec.take_counts()) violations_[k] += n;
    keep_inside(out, e0);
    for (std::size_t i = e0; i < out.events.size(); ++i) {
      order(out.events[i].t_us);
      st.add(out.events[i].t_us);
    }
    for (std::size_t i = t0; i < out.triggers.size(); ++i) st.add(out.triggers[i].t_us);
  }

  static bool skip_header(Bytes b, std::uint64_t& p) {
    std::uint32_t n = 0;
    if (!b.get(p + 12, n) || !b.has(p + 16, n)) return false;
    p += 16 + n;
    return true;
  }

  void event_array(std::span<const std::byte> d, Batch& out, std::uint64_t at) {
    Bytes b{d};
    std::uint64_t p = 0;
    std::uint32_t h = 0, w = 0, n = 0;
    if (!skip_header(b, p) || !b.get(p, h) || !b.get(p + 4, w) || !b.get(p + 8, n) || !b.has(p + 12, 13ull * n)) {
      if (!fault(at, "a complete dvs_msgs/EventArray message")) failed_ = true;
      return;
    }
    adopt_geometry(out, w, h);
    const std::byte* e = d.data() + p + 12;
    for (std::uint32_t i = 0; i < n; ++i, e += 13) {
      const int x = load_le<std::uint16_t>(e), y = load_le<std::uint16_t>(e + 2);
      const auto t = ros_time_us(load_le<std::uint32_t>(e + 4), load_le<std::uint32_t>(e + 8));
      emit_inside(out, t, x, y, e[12] != std::byte{0} ? 1 : 0);
    }
  }

  void imu(std::span<const std::byte> d, Batch& out) {
    Bytes b{d};
    std::uint64_t p = 0;
    std::uint32_t sec = 0, nsec = 0;
    if (!b.get(4, sec) || !b.get(8, nsec) || !skip_header(b, p) || !b.has(p, 8ull * (4 + 9 + 3 + 9 + 3))) {
      count("imu_malformed");
      return;
    }
    ImuSample s;
    s.t_us = ros_time_us(sec, nsec);
    const std::uint64_t av = p + 8 * (4 + 9), la = av + 8 * (3 + 9);
    for (std::size_t k = 0; k < 3; ++k) {
      s.gyro_dps[k] = static_cast<float>(load_le<double>(d.data() + av + 8 * k) * 180.0 / units::kPi);
      s.accel_g[k] = static_cast<float>(load_le<double>(d.data() + la + 8 * k) / 9.80665);
    }
    out.imu.push_back(s);
  }

  std::vector<std::byte> header_, data_, raw_, chunk_;
  std::size_t chunk_pos_ = 0;
  std::uint64_t chunk_at_ = 0;
  std::map<std::uint32_t, std::string> types_, topics_;
  std::map<std::uint32_t, EventPacketDecoder> decoders_;
  bool failed_ = false;
  bool end_checked_ = false;
  std::uint64_t index_pos_ = 0, first_record_ = 0;  ///< from the bag header record
};

}  // namespace

std::unique_ptr<EventReader> make_rosbag1_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Rosbag1Reader>(std::move(src), o);
}

}  // namespace horizon::io::detail
