// src/io/rosbag2_reader.cpp — ROS 2 bags: sqlite3 (.db3) and MCAP storage, one reader.
//
// Messages are stepped one at a time in bag time order (sqlite: ORDER BY timestamp;
// MCAP: chunk by chunk, see mcap.hpp) and dispatched by topic type:
// event_camera_msgs/msg/EventPacket and event_array_msgs/msg/EventArray (every
// event_camera codec encoding, event_packet.hpp), dvs_msgs/msg/EventArray and
// prophesee_event_msgs/msg/EventArray, sensor_msgs/msg/Imu. Every other topic is
// counted as skipped and named; an event topic whose encoding is unknown makes the
// recording incomplete. Layouts: docs/recordings.md.
#include <sqlite3.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "event_packet.hpp"
#include "horizon/error.hpp"
#include "mcap.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

struct Topic {
  std::string name, type, serialization;
  enum class Kind { kPacket, kDvsArray, kImu, kOther } kind = Kind::kOther;
  EventPacketDecoder decoder;
  StreamInfo* stream = nullptr;
  std::uint64_t skipped = 0;
};

Topic::Kind kind_of(const std::string& type) {
  if (type == "event_camera_msgs/msg/EventPacket" || type == "event_array_msgs/msg/EventArray")
    return Topic::Kind::kPacket;
  if (type == "dvs_msgs/msg/EventArray" || type == "prophesee_event_msgs/msg/EventArray") return Topic::Kind::kDvsArray;
  if (type == "sensor_msgs/msg/Imu") return Topic::Kind::kImu;
  return Topic::Kind::kOther;
}

bool is_event_type(const std::string& type) {
  return type.find("Event") != std::string::npos;  // EventPacket, EventArray, Event... of any package
}

struct Raw {
  int topic = -1;
  std::int64_t time_ns = 0;
  std::uint64_t offset = 0;
  std::span<const std::byte> data;
};

class Rosbag2Reader final : public ReaderBase {
 public:
  Rosbag2Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o, bool mcap)
      : ReaderBase(o, mcap ? Format::kMcap : Format::kRosBag2, src->name()), src_(std::move(src)) {
    info_.attributes["storage"] = mcap ? "mcap" : "sqlite3";
    if (mcap)
      open_mcap();
    else
      open_db();
  }
  ~Rosbag2Reader() override { close_db(); }

  ReadStatus next(Batch& out) override {
    out.clear();
    const std::size_t want = std::max<std::size_t>(1, options_.batch_events);
    while (!done_ && out.events.size() < want && out.imu.size() < want && out.triggers.size() < want) {
      Raw m;
      const int st = step(m);
      if (st == 0) {
        done_ = true;
        break;
      }
      if (st < 0) {
        if (!options_.keep_going) {
          done_ = failed_ = true;
          break;
        }
        continue;
      }
      dispatch(m, out);
    }
    if (!out.empty()) return ReadStatus::kOk;
    return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
  }

 private:
  // ---- storage: sqlite3
  void close_db() {
    if (stmt_) sqlite3_finalize(stmt_);
    if (db_) sqlite3_close(db_);
    stmt_ = nullptr;
    db_ = nullptr;
  }
  [[noreturn]] void fail_open(const std::string& what) {
    close_db();  // the destructor does not run when the constructor throws
    header_error(0, what);
  }
  // An sqlite3 file is whole pages, as many as its header says (when that count is valid:
  // "version-valid-for" equal to the change counter). sqlite itself reads a cut last page as
  // zeros, so a file cut short is refused here, before it can pass for a whole bag.
  void check_db_size() {
    std::byte h[100];
    const auto size = src_->size();
    if (size < 100 || src_->read_at(0, h) != 100) return;  // sqlite reports what is wrong
    auto be32 = [&](std::size_t at) {
      return (std::to_integer<std::uint32_t>(h[at]) << 24) | (std::to_integer<std::uint32_t>(h[at + 1]) << 16) |
             (std::to_integer<std::uint32_t>(h[at + 2]) << 8) | std::to_integer<std::uint32_t>(h[at + 3]);
    };
    std::uint32_t page = (std::to_integer<std::uint32_t>(h[16]) << 8) | std::to_integer<std::uint32_t>(h[17]);
    if (page == 1) page = 65536;
    if (page < 512 || (page & (page - 1)) != 0) return;
    const std::uint64_t pages = be32(28);
    const std::uint64_t want = pages * page;
    if (size % page != 0 || (pages > 0 && be32(92) == be32(24) && size < want))
      fail_open("an sqlite3 database of whole " + std::to_string(page) + "-byte pages" +
                (pages > 0 ? " (" + std::to_string(want) + " bytes by its header)" : std::string()) + ", not " +
                std::to_string(size) + " bytes: the file was cut short");
  }
  void open_db() {
    check_db_size();
    const auto path = src_->path();
    int rc = 0;
    if (!path.empty()) {
      const std::string uri = "file:" + path.string() + "?immutable=1";
      rc = sqlite3_open_v2(uri.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    } else {
      // In-memory image (fuzzers/tests): copy into sqlite-owned memory.
      rc = sqlite3_open_v2(":memory:", &db_, SQLITE_OPEN_READWRITE, nullptr);
      if (rc == SQLITE_OK) {
        const auto size = src_->size();
        auto* mem = static_cast<unsigned char*>(sqlite3_malloc64(size ? size : 1));
        if (!mem) fail_open("memory for the database image");
        src_->read_at(0, std::span<std::byte>(reinterpret_cast<std::byte*>(mem), size));
        rc = sqlite3_deserialize(db_, "main", mem, static_cast<sqlite3_int64>(size), static_cast<sqlite3_int64>(size),
                                 SQLITE_DESERIALIZE_FREEONCLOSE | SQLITE_DESERIALIZE_READONLY);
      }
    }
    if (rc != SQLITE_OK)
      fail_open(std::string("an sqlite3 database (") + (db_ ? sqlite3_errmsg(db_) : "open failed") + ")");
    sqlite3_stmt* t = nullptr;
    if (sqlite3_prepare_v2(db_, "SELECT id, name, type, serialization_format FROM topics", -1, &t, nullptr) !=
        SQLITE_OK)
      fail_open(std::string("a rosbag2 'topics' table (sqlite: ") + sqlite3_errmsg(db_) + ")");
    while (sqlite3_step(t) == SQLITE_ROW) {
      auto text = [&](int c) {
        const auto* s = sqlite3_column_text(t, c);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
      };
      add_topic(sqlite3_column_int64(t, 0), text(1), text(2), text(3));
    }
    sqlite3_finalize(t);
    if (topics_.empty()) fail_open("at least one topic in the rosbag2 'topics' table");
    if (sqlite3_prepare_v2(db_, "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id", -1, &stmt_,
                           nullptr) != SQLITE_OK)
      fail_open(std::string("a rosbag2 'messages' table (sqlite: ") + sqlite3_errmsg(db_) + ")");
  }

  // ---- storage: MCAP
  void open_mcap() {
    mcap_ = std::make_unique<McapSource>(*src_, info_.file);
    info_.attributes["mcap_profile"] = mcap_->profile();
    info_.attributes["mcap_read"] = mcap_->indexed() ? "summary index" : "linear scan";
  }

  int topic_for_channel(std::uint16_t ch) {
    const auto it = channel_topic_.find(ch);
    if (it != channel_topic_.end()) return it->second;
    const auto c = mcap_->channels().find(ch);
    if (c == mcap_->channels().end()) return -1;
    const int id = add_topic(ch, c->second.topic, c->second.schema_name, c->second.message_encoding);
    channel_topic_[ch] = id;
    return id;
  }

  int add_topic(std::int64_t key, const std::string& name, const std::string& type, const std::string& ser) {
    auto t = std::make_unique<Topic>();
    t->name = name;
    t->type = type;
    t->serialization = ser;
    t->kind = kind_of(type);
    if (ser != "cdr" && t->kind != Topic::Kind::kOther) t->kind = Topic::Kind::kOther;
    topics_.push_back(std::move(t));
    const int id = static_cast<int>(topics_.size() - 1);
    topic_by_key_[key] = id;
    return id;
  }

  // 1 message, 0 end, -1 fault (recorded).
  int step(Raw& m) {
    if (mcap_) {
      McapMessage mm;
      const auto st = mcap_->next(mm);
      if (st == McapSource::Step::kEnd) return 0;
      if (st == McapSource::Step::kFault) {
        fault(mcap_->fault_offset(), mcap_->fault_what());
        return -1;
      }
      m.topic = topic_for_channel(mm.channel);
      m.time_ns = static_cast<std::int64_t>(mm.log_time);
      m.offset = mm.offset;
      m.data = mm.data;
      if (m.topic < 0) {
        count("message_without_channel");
        m.topic = -1;
      }
      return 1;
    }
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_DONE) return 0;
    if (rc != SQLITE_ROW) {
      fault(0, std::string("readable message rows (sqlite: ") + sqlite3_errmsg(db_) + ")");
      done_ = true;
      return -1;
    }
    const auto it = topic_by_key_.find(sqlite3_column_int64(stmt_, 0));
    m.topic = it == topic_by_key_.end() ? -1 : it->second;
    if (m.topic < 0) count("message_without_topic");
    m.time_ns = sqlite3_column_int64(stmt_, 1);
    const auto* data = static_cast<const std::byte*>(sqlite3_column_blob(stmt_, 2));
    m.data = std::span<const std::byte>(data, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, 2)));
    return 1;
  }

  StreamInfo& topic_stream(Topic& t, const std::string& encoding) {
    // Streams are held by value in streams_; find by name/type/encoding each time a topic's
    // encoding may change (pointer reuse is safe only while streams_ does not grow).
    return stream(t.name, t.type, encoding);
  }

  void dispatch(const Raw& m, Batch& out) {
    if (m.topic < 0) return;
    Topic& t = *topics_[static_cast<std::size_t>(m.topic)];
    const std::string where = "message of " + t.name + " at bag time " + std::to_string(m.time_ns) + " ns: ";
    switch (t.kind) {
      case Topic::Kind::kPacket: {
        EventPacketMsg p;
        if (!parse_event_packet_cdr(m.data, p)) {
          bad(m.offset, where + "a complete " + t.type + " CDR message");
          return;
        }
        if (adopt_geometry(out, p.width, p.height)) {
          info_.attributes["frame_id"] = p.frame_id;
          info_.attributes["encoding"] = p.encoding;
          info_.attributes["topic"] = t.name;
          info_.camera =
              p.encoding == "evt3" ? "Prophesee (evt3)" : (p.encoding.rfind("libcaer", 0) == 0 ? "libcaer" : "");
        }
        auto& st = topic_stream(t, p.encoding);
        ++st.messages;
        const auto ev0 = out.events.size(), tr0 = out.triggers.size();
        if (!t.decoder.decode(p, out)) {
          st.decoded = false;
          skip_event_data("encoding " + p.encoding + " (topic " + t.name + ") messages", 1,
                          "topic " + t.name + " (" + t.type + "): encoding \"" + p.encoding +
                              "\" is not one horizon decodes (evt3, libcaer, libcaer_cmp, mono, trigger); its events "
                              "were skipped");
          return;
        }
        for (const auto& [k, n] : t.decoder.take_counts()) violations_[k] += n;
        keep_inside(out, ev0);
        for (std::size_t i = ev0; i < out.events.size(); ++i) order(out.events[i].t_us), st.add(out.events[i].t_us);
        for (std::size_t i = tr0; i < out.triggers.size(); ++i) st.add(out.triggers[i].t_us);
        return;
      }
      case Topic::Kind::kDvsArray: {
        auto& st = topic_stream(t, "");
        ++st.messages;
        std::uint32_t w = 0, h = 0;
        std::uint64_t outside = 0;
        const auto ev0 = out.events.size();
        if (!parse_dvs_event_array_cdr(m.data, out.events, w, h, outside)) {
          out.events.resize(ev0);
          bad(m.offset, where + "a complete " + t.type + " CDR message");
          return;
        }
        if (outside) count("address_out_of_range", outside);
        if (adopt_geometry(out, w, h)) info_.attributes["topic"] = t.name;
        keep_inside(out, ev0);
        for (std::size_t i = ev0; i < out.events.size(); ++i) order(out.events[i].t_us), st.add(out.events[i].t_us);
        return;
      }
      case Topic::Kind::kImu: {
        auto& st = topic_stream(t, "");
        ++st.messages;
        ImuSample s;
        if (!parse_imu_cdr(m.data, s)) {
          count("imu_malformed");
          return;
        }
        out.imu.push_back(s);
        st.add(s.t_us);
        return;
      }
      case Topic::Kind::kOther: {
        auto& st = topic_stream(t, t.serialization == "cdr" ? "" : t.serialization);
        st.decoded = false;
        ++st.messages;
        const std::string kind = "topic " + t.name + " (" + t.type + ") messages";
        if (is_event_type(t.type))
          skip_event_data(kind, 1,
                          "topic " + t.name + ": message type " + t.type +
                              (t.serialization == "cdr" ? "" : " in serialization " + t.serialization) +
                              " is not one horizon decodes; its events were skipped");
        else {
          if (skipped_.find(kind) == skipped_.end())
            warn("topic " + t.name + " (" + t.type + ") holds no events or IMU samples: skipped");
          skip(kind);
        }
        return;
      }
    }
  }

  void bad(std::uint64_t at, std::string what) {
    if (!fault(at, std::move(what))) done_ = failed_ = true;
  }

  std::unique_ptr<ByteSource> src_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::unique_ptr<McapSource> mcap_;
  std::vector<std::unique_ptr<Topic>> topics_;
  std::map<std::int64_t, int> topic_by_key_;
  std::map<std::uint16_t, int> channel_topic_;
  bool done_ = false, failed_ = false;
};

}  // namespace

std::unique_ptr<EventReader> make_rosbag2_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Rosbag2Reader>(std::move(src), o, false);
}

std::unique_ptr<EventReader> make_mcap_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Rosbag2Reader>(std::move(src), o, true);
}

}  // namespace horizon::io::detail
