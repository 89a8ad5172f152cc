// src/io/rosbag2_writer.cpp — ROS 2 bags (sqlite3 .db3 or MCAP .mcap) of
// event_camera_msgs/msg/EventPacket (libcaer or evt3 payloads), sensor_msgs/msg/Imu and,
// with libcaer, EventPacket "trigger" messages for triggers.
//
// Topics: <topic> (default /event_camera/events), <namespace>/imu, <namespace>/triggers.
// A message holds up to 8192 events (fewer when the libcaer limits — non-decreasing
// times less than 2^31 µs apart — or the trigger limit of 2^32 ns require); its bag time
// and header stamp are its first item's time. The sqlite layout is rosbag2's (schema
// version 3); MCAP files use the "ros2" profile with "ros2msg" schemas and "cdr" messages.
#include <sqlite3.h>

#include <memory>
#include <stdexcept>

#include "event_packet.hpp"
#include "horizon/error.hpp"
#include "mcap.hpp"
#include "writers.hpp"

namespace horizon::io::detail {
namespace {

constexpr std::size_t kMessageEvents = 8192;

const char* const kTimeDef =
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n";

std::string packet_definition() {
  return std::string(
             "std_msgs/Header header\n"
             "uint32 height\n"
             "uint32 width\n"
             "uint64 seq\n"
             "uint64 time_base\n"
             "string encoding\n"
             "bool is_bigendian\n"
             "uint8[] events\n") +
         kTimeDef;
}

std::string imu_definition() {
  return std::string(
             "std_msgs/Header header\n"
             "geometry_msgs/Quaternion orientation\n"
             "float64[9] orientation_covariance\n"
             "geometry_msgs/Vector3 angular_velocity\n"
             "float64[9] angular_velocity_covariance\n"
             "geometry_msgs/Vector3 linear_acceleration\n"
             "float64[9] linear_acceleration_covariance\n") +
         kTimeDef +
         "================================================================================\n"
         "MSG: geometry_msgs/Quaternion\n"
         "float64 x 0\n"
         "float64 y 0\n"
         "float64 z 0\n"
         "float64 w 1\n"
         "================================================================================\n"
         "MSG: geometry_msgs/Vector3\n"
         "float64 x\n"
         "float64 y\n"
         "float64 z\n";
}

const char* const kQos =
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: "
    "854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  "
    "liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false";

class Storage {
 public:
  virtual ~Storage() = default;
  virtual int topic(const std::string& name, const std::string& type, const std::string& definition) = 0;
  virtual void write(int topic, std::int64_t time_ns, std::span<const std::byte> data) = 0;
  virtual void close() = 0;
};

class SqliteStorage final : public Storage {
 public:
  explicit SqliteStorage(const std::string& path) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK)
      fail("cannot create the sqlite3 database");
    exec(
        "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;"
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);"
        "INSERT INTO schema VALUES(3,'humble');"
        "CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,metadata TEXT NOT NULL);"
        "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
        "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);"
        "CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, "
        "data BLOB NOT NULL);"
        "BEGIN;");
    if (sqlite3_prepare_v2(db_, "INSERT INTO messages(topic_id, timestamp, data) VALUES(?,?,?)", -1, &insert_,
                           nullptr) != SQLITE_OK)
      fail("cannot prepare the message insert");
  }
  ~SqliteStorage() override {
    if (insert_) sqlite3_finalize(insert_);
    if (db_) sqlite3_close(db_);
  }
  int topic(const std::string& name, const std::string& type, const std::string&) override {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(
        db_, "INSERT INTO topics(id,name,type,serialization_format,offered_qos_profiles) VALUES(?,?,?,'cdr',?)", -1, &s,
        nullptr);
    const int id = ++topics_;
    sqlite3_bind_int(s, 1, id);
    sqlite3_bind_text(s, 2, name.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 3, type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 4, kQos, -1, SQLITE_STATIC);
    const int rc = sqlite3_step(s);
    sqlite3_finalize(s);
    if (rc != SQLITE_DONE) fail("cannot add topic " + name);
    return id;
  }
  void write(int topic, std::int64_t time_ns, std::span<const std::byte> data) override {
    sqlite3_bind_int(insert_, 1, topic);
    sqlite3_bind_int64(insert_, 2, time_ns);
    sqlite3_bind_blob64(insert_, 3, data.data(), data.size(), SQLITE_STATIC);
    const int rc = sqlite3_step(insert_);
    sqlite3_reset(insert_);
    if (rc != SQLITE_DONE) fail("cannot insert a message");
  }
  void close() override {
    exec("COMMIT; CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
    sqlite3_finalize(insert_);
    insert_ = nullptr;
    if (sqlite3_close(db_) != SQLITE_OK) fail("cannot close the database");
    db_ = nullptr;
  }

 private:
  void exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string e = err ? err : "?";
      sqlite3_free(err);
      fail(e);
    }
  }
  [[noreturn]] void fail(const std::string& what) {
    throw RuntimeFailure(path_ + ": " + what + (db_ ? std::string(" (sqlite: ") + sqlite3_errmsg(db_) + ")" : ""));
  }
  std::string path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  int topics_ = 0;
};

class McapStorage final : public Storage {
 public:
  McapStorage(const std::string& path, const std::string& codec) : w_(path, "ros2", codec.empty() ? "zstd" : codec) {}
  int topic(const std::string& name, const std::string& type, const std::string& definition) override {
    const auto schema = w_.add_schema(type, "ros2msg", definition);
    return w_.add_channel(schema, name, "cdr");
  }
  void write(int topic, std::int64_t time_ns, std::span<const std::byte> data) override {
    w_.write(static_cast<std::uint16_t>(topic), static_cast<std::uint64_t>(std::max<std::int64_t>(0, time_ns)), data);
  }
  void close() override { w_.close(); }

 private:
  McapWriter w_;
};

class Rosbag2Out final : public RecordingWriter {
 public:
  Rosbag2Out(const std::filesystem::path& path, const WriterOptions& o, bool mcap)
      : o_(o), events_(o.layout.empty() ? "libcaer" : o.layout), triggers_("trigger") {
    if (events_.encoding() != "libcaer" && events_.encoding() != "evt3")
      throw UsageError("EventPacket encoding " + events_.encoding() + ": expected libcaer or evt3");
    if (o_.topic.empty() || o_.topic.front() != '/') throw UsageError("--topic " + o_.topic + ": expected /name");
    if (mcap)
      storage_ = std::make_unique<McapStorage>(path.string(), o_.codec);
    else {
      if (!o_.codec.empty() && o_.codec != "none")
        throw UsageError("--codec " + o_.codec + ": sqlite3 bags are written uncompressed");
      storage_ = std::make_unique<SqliteStorage>(path.string());
    }
    const auto slash = o_.topic.rfind('/');
    ns_ = slash == 0 ? std::string() : o_.topic.substr(0, slash);
    frame_ = o_.camera.empty() ? "camera" : o_.camera;
    for (auto& c : frame_)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }

  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs) override {
    // Drop what ROS times cannot hold (before 1970) and events beyond the encoding's addresses.
    keep_.clear();
    const int max_xy = events_.encoding() == "evt3" ? 2047 : 32767;
    for (const auto& e : ev) {
      if (e.t_us < 0) {
        drop("events_before_epoch", 1, "ROS times cannot be negative");
        continue;
      }
      if (e.x < 0 || e.y < 0 || e.x > max_xy || e.y > max_xy) {
        drop("events_outside_address_range", 1, "the encoding cannot address these pixels");
        continue;
      }
      keep_.push_back(e);
    }
    trig_.clear();
    for (const auto& t : tr) {
      if (t.t_us < 0) {
        drop("triggers_before_epoch", 1, "ROS times cannot be negative");
        continue;
      }
      trig_.push_back(t);
    }
    std::span<const events::Event> rest(keep_);
    std::span<const TriggerEvent> trest(trig_);
    const bool inline_triggers = events_.encoding() == "evt3";
    while (!rest.empty() || (inline_triggers && !trest.empty())) {
      auto slice = rest.subspan(0, std::min(rest.size(), kMessageEvents));
      std::span<const TriggerEvent> tslice;
      if (inline_triggers) {
        std::size_t k = 0;
        const std::int64_t until = slice.size() < rest.size() ? rest[slice.size()].t_us : INT64_MAX;
        while (k < trest.size() && trest[k].t_us < until) ++k;
        tslice = trest.subspan(0, k);
      }
      EventPacketMsg m;
      const auto used = events_.encode(slice, tslice, m, payload_);
      if (used.events == 0 && used.triggers == 0) break;  // cannot happen; guards the loop
      const std::int64_t t0 =
          std::min(used.events ? slice.front().t_us : INT64_MAX, used.triggers ? tslice.front().t_us : INT64_MAX);
      publish(event_topic(), m, t0);
      rest = rest.subspan(used.events);
      trest = trest.subspan(used.triggers);
    }
    if (!inline_triggers) {
      while (!trest.empty()) {
        EventPacketMsg m;
        const auto used = triggers_.encode({}, trest.subspan(0, std::min(trest.size(), kMessageEvents)), m, payload_);
        if (used.triggers == 0) break;
        if (trigger_topic_ < 0)
          trigger_topic_ = storage_->topic(ns_ + "/triggers", "event_camera_msgs/msg/EventPacket", packet_definition());
        publish(trigger_topic_, m, trest.front().t_us);
        trest = trest.subspan(used.triggers);
      }
    }
    for (const auto& s : imu) {
      if (s.t_us < 0) {
        drop("imu_before_epoch", 1, "ROS times cannot be negative");
        continue;
      }
      if (!std::isnan(s.temperature_c)) drop("imu_temperature", 1, "sensor_msgs/Imu has no temperature field");
      if (imu_topic_ < 0) imu_topic_ = storage_->topic(ns_ + "/imu", "sensor_msgs/msg/Imu", imu_definition());
      serialize_imu_cdr(s, frame_, cdr_);
      storage_->write(imu_topic_, s.t_us * 1000, cdr_);
    }
  }

  void close() override {
    if (events_.rejected())
      drop("items_out_of_order", events_.rejected(), "evt3 cannot step back in time by more than 40 ms");
    if (events_.evt3_shift_us() != 0)
      drop("evt3_time_offset_us", static_cast<std::uint64_t>(events_.evt3_shift_us()),
           "evt3 carries 24-bit sensor time (plus rollovers): every time is shifted back by this many µs");
    storage_->close();
  }

 private:
  int event_topic() {
    if (event_topic_ < 0)
      event_topic_ = storage_->topic(o_.topic, "event_camera_msgs/msg/EventPacket", packet_definition());
    return event_topic_;
  }
  void publish(int topic, EventPacketMsg& m, std::int64_t t0_us) {
    m.stamp_ns = t0_us * 1000;
    m.frame_id = frame_;
    m.width = o_.geometry.width;
    m.height = o_.geometry.height;
    m.seq = seq_++;
    m.is_bigendian = false;
    m.events = payload_;
    serialize_event_packet_cdr(m, cdr_);
    storage_->write(topic, t0_us * 1000, cdr_);
  }

  WriterOptions o_;
  EventPacketEncoder events_, triggers_;
  std::unique_ptr<Storage> storage_;
  std::string ns_, frame_;
  int event_topic_ = -1, imu_topic_ = -1, trigger_topic_ = -1;
  std::uint64_t seq_ = 0;
  std::vector<events::Event> keep_;
  std::vector<TriggerEvent> trig_;
  std::vector<std::byte> payload_, cdr_;
};

}  // namespace

std::unique_ptr<RecordingWriter> make_rosbag2_writer(const std::filesystem::path& path, const WriterOptions& o,
                                                     bool mcap) {
  return std::make_unique<Rosbag2Out>(path, o, mcap);
}

}  // namespace horizon::io::detail
