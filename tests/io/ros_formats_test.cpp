// ROS event messages in every storage: event_camera_msgs/EventPacket payloads of every codec
// encoding built by hand from the encodings' definitions, inside hand-built ROS 1 bags, MCAP
// files (linear and summary-indexed) and sqlite3 rosbag2 tables; horizon's ROS 2 writers
// (sqlite3 and MCAP, libcaer and evt3) round-trip events, IMU samples and triggers.
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <sqlite3.h>
#include <zstd.h>

#include <cmath>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "horizon/io/writer.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;

// CDR (little-endian, 4-byte encapsulation header, primitives aligned to their size).
struct Cdr {
  Bytes b;
  Cdr() { b.b = {std::byte{0}, std::byte{1}, std::byte{0}, std::byte{0}}; }
  void align(std::size_t a) {
    while ((b.b.size() - 4) % a) b.b.push_back(std::byte{0});
  }
  template <class T>
  Cdr& put(T v) {
    align(sizeof(T));
    b.le(v);
    return *this;
  }
  Cdr& str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    b.str(s);
    b.b.push_back(std::byte{0});
    return *this;
  }
  Cdr& bytes(const std::vector<std::byte>& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    b.raw(v);
    return *this;
  }
};

std::vector<std::byte> packet_cdr(const std::string& enc, std::uint64_t time_base,
                                  const std::vector<std::byte>& payload, std::uint32_t w = 640, std::uint32_t h = 480) {
  Cdr c;
  c.put<std::int32_t>(1).put<std::uint32_t>(2).str("cam");
  c.put<std::uint32_t>(h).put<std::uint32_t>(w).put<std::uint64_t>(0).put<std::uint64_t>(time_base).str(enc);
  c.put<std::uint8_t>(0).bytes(payload);
  return c.b.b;
}

std::vector<std::byte> packet_ros1(const std::string& enc, std::uint64_t time_base,
                                   const std::vector<std::byte>& payload) {
  Bytes m;
  m.le<std::uint32_t>(0).le<std::uint32_t>(1).le<std::uint32_t>(2).le<std::uint32_t>(3).str("cam");
  m.le<std::uint32_t>(480).le<std::uint32_t>(640).le<std::uint64_t>(0).le<std::uint64_t>(time_base);
  m.le<std::uint32_t>(static_cast<std::uint32_t>(enc.size())).str(enc).le<std::uint8_t>(0);
  m.le<std::uint32_t>(static_cast<std::uint32_t>(payload.size())).raw(payload);
  return m.b;
}

std::vector<std::byte> words(std::initializer_list<std::uint16_t> w) {
  Bytes b;
  for (auto v : w) b.le(v);
  return b.b;
}

struct Case {
  std::string encoding;
  std::uint64_t time_base;
  std::vector<std::byte> payload;
  std::vector<Event> events;
  std::vector<io::TriggerEvent> triggers;
};

// One payload per encoding, each word written from the encoding's definition.
std::vector<Case> cases() {
  std::vector<Case> v;
  {  // libcaer: u32 data (valid, polarity, y << 2, x << 17), i32 ts [µs]; ns time base.
    Bytes b;
    b.le<std::uint32_t>(1u | 2u | (20u << 2) | (10u << 17)).le<std::int32_t>(5);
    b.le<std::uint32_t>(1u | (21u << 2) | (11u << 17)).le<std::int32_t>(9);
    b.le<std::uint32_t>(0u | (22u << 2) | (12u << 17)).le<std::int32_t>(9);  // not valid: skipped
    v.push_back({"libcaer",
                 1'700'000'000'000'000'000ull,
                 b.b,
                 {{1'700'000'000'000'005, 10, 20, 1}, {1'700'000'000'000'009, 11, 21, 0}},
                 {}});
  }
  // libcaer_cmp: TIME_HIGH 1, TIME_LOW 5, ADDR_X 10, ADDR_Y 20 ON; VECT_BASE_Y 30 OFF, VECT_8 0b101.
  v.push_back(
      {"libcaer_cmp",
       1'700'000'000'000'000ull,
       words({0x0001, 0x1005, 0x200A, 0x3814, 0x401E, 0x5005}),
       {{1'700'000'000'004'101, 10, 20, 1}, {1'700'000'000'004'101, 10, 30, 0}, {1'700'000'000'004'101, 10, 32, 0}},
       {}});
  {  // mono: dt [ns] | x << 32 | y << 48 | polarity << 63.
    Bytes b;
    b.le<std::uint64_t>(3000ull | (7ull << 32) | (8ull << 48) | (1ull << 63));
    b.le<std::uint64_t>(4999ull | (9ull << 32) | (6ull << 48));
    v.push_back({"mono", 2'000'000'000ull, b.b, {{2'000'003, 7, 8, 1}, {2'000'004, 9, 6, 0}}, {}});
  }
  {  // trigger: dt [ns] | id << 48 | edge << 63.
    Bytes b;
    b.le<std::uint64_t>(1000ull | (3ull << 48) | (1ull << 63));
    b.le<std::uint64_t>(2000ull | (3ull << 48));
    v.push_back({"trigger", 5'000'000ull, b.b, {}, {{5001, 3, 1}, {5002, 3, 0}}});
  }
  // evt3: ADDR_X before any time (dropped); TIME_HIGH 3, TIME_LOW 7, ADDR_Y 20, ADDR_X 10 ON,
  // VECT_BASE_X 100 OFF, VECT_12 0b11, VECT_8 0b1, EXT_TRIGGER id 2 rising, TIME_LOW 9, ADDR_X 5 OFF.
  v.push_back({"evt3",
               0,
               words({0x2001, 0x8003, 0x6007, 0x0014, 0x280A, 0x3064, 0x4003, 0x5001, 0xA201, 0x6009, 0x2005}),
               {{12295, 10, 20, 1}, {12295, 100, 20, 0}, {12295, 101, 20, 0}, {12295, 112, 20, 0}, {12297, 5, 20, 0}},
               {{12295, 2, 1}}});
  return v;
}

void expect_case(const fs::path& p, const Case& c) {
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kEnd) << c.encoding;
  EXPECT_TRUE(r->errors().empty()) << c.encoding;
  EXPECT_TRUE(a.events == c.events) << c.encoding << ": " << a.events.size() << " events";
  EXPECT_TRUE(a.triggers == c.triggers) << c.encoding << ": " << a.triggers.size() << " triggers";
  EXPECT_FALSE(r->skipped_event_data()) << c.encoding;
  ASSERT_FALSE(r->streams().empty());
  EXPECT_EQ(r->streams()[0].encoding, c.encoding);
}

// ---- ROS 1

struct Ros1Bag {
  Bytes out;
  Ros1Bag() {
    out.str("#ROSBAG V2.0\n");
    record(fields({{"op", u8(3)}, {"index_pos", u64(0)}, {"conn_count", u32(1)}, {"chunk_count", u32(0)}}), {});
  }
  static std::vector<std::byte> u8(std::uint8_t v) { return {std::byte{v}}; }
  static std::vector<std::byte> u32(std::uint32_t v) { return Bytes{}.le(v).b; }
  static std::vector<std::byte> u64(std::uint64_t v) { return Bytes{}.le(v).b; }
  static std::vector<std::byte> s(std::string_view v) { return Bytes{}.str(v).b; }
  static Bytes fields(std::initializer_list<std::pair<std::string, std::vector<std::byte>>> f) {
    Bytes b;
    for (const auto& [k, v] : f)
      b.le<std::uint32_t>(static_cast<std::uint32_t>(k.size() + 1 + v.size())).str(k).str("=").raw(v);
    return b;
  }
  void record(const Bytes& header, const std::vector<std::byte>& data) {
    out.le<std::uint32_t>(static_cast<std::uint32_t>(header.b.size())).raw(header.b);
    out.le<std::uint32_t>(static_cast<std::uint32_t>(data.size())).raw(data);
  }
  void connection(std::uint32_t id, const char* topic, const char* type) {
    record(fields({{"op", u8(7)}, {"conn", u32(id)}, {"topic", s(topic)}}),
           fields({{"topic", s(topic)}, {"type", s(type)}, {"md5sum", s("*")}, {"message_definition", s("-")}}).b);
  }
  void message(std::uint32_t conn, const std::vector<std::byte>& data) {
    record(fields({{"op", u8(2)}, {"conn", u32(conn)}, {"time", u64(0)}}), data);
  }
};

TEST(RosEventPacket, every_encoding_in_a_ros1_bag_as_event_packet_and_event_array) {
  const auto d = temp_dir();
  for (const char* type : {"event_camera_msgs/EventPacket", "event_array_msgs/EventArray"})
    for (const auto& c : cases()) {
      SCOPED_TRACE(type);
      Ros1Bag bag;
      bag.connection(0, "/event_camera/events", type);
      bag.connection(1, "/camera/image", "sensor_msgs/Image");
      bag.message(0, packet_ros1(c.encoding, c.time_base, c.payload));
      bag.message(1, std::vector<std::byte>(10));
      const auto p = d / (c.encoding + ".bag");
      write_file(p, bag.out.b);
      expect_case(p, c);
      auto r = io::open_reader(p);
      const auto s = io::summarize(*r);
      EXPECT_TRUE(s.complete);  // the image topic is named, not event data
      EXPECT_EQ(r->skipped().at("topic /camera/image (sensor_msgs/Image) messages"), 1u);
    }
}

// Issue-14 row: a ROS 1 bag of EventPacket gave 0 events, complete, no error. An encoding
// horizon does not know is named and makes the recording incomplete; nothing else: an error.
TEST(RosEventPacket, unknown_encoding_is_named_and_incomplete) {
  const auto d = temp_dir();
  Ros1Bag bag;
  bag.connection(0, "/events", "event_array_msgs/EventArray");
  bag.message(0, packet_ros1("evt4", 0, words({1, 2, 3})));
  write_file(d / "x.bag", bag.out.b);
  auto r = io::open_reader(d / "x.bag");
  const auto s = io::summarize(*r);
  EXPECT_FALSE(s.complete);
  EXPECT_TRUE(r->skipped_event_data());
  EXPECT_EQ(r->skipped().count("encoding evt4 (topic /events) messages"), 1u);
  EXPECT_TRUE(std::any_of(r->warnings().begin(), r->warnings().end(),
                          [](const std::string& w) { return w.find("evt4") != std::string::npos; }));
  EXPECT_FALSE(s.problems.empty());
}

// ---- sqlite3 rosbag2, built with sqlite's API (tables as rosbag2 defines them)

void make_db3(const fs::path& p, const std::vector<std::pair<std::string, std::string>>& topics,
              const std::vector<std::pair<int, std::vector<std::byte>>>& messages) {
  fs::remove(p);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db,
               "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
               "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);"
               "CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL,"
               "data BLOB NOT NULL);",
               nullptr, nullptr, nullptr);
  int id = 1;
  for (const auto& [name, type] : topics) {
    const std::string q =
        "INSERT INTO topics VALUES(" + std::to_string(id++) + ",'" + name + "','" + type + "','cdr','')";
    sqlite3_exec(db, q.c_str(), nullptr, nullptr, nullptr);
  }
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id,timestamp,data) VALUES(?,?,?)", -1, &s, nullptr);
  std::int64_t t = 0;
  for (const auto& [topic, data] : messages) {
    sqlite3_bind_int(s, 1, topic);
    sqlite3_bind_int64(s, 2, ++t);
    sqlite3_bind_blob(s, 3, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
    sqlite3_step(s);
    sqlite3_reset(s);
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
}

TEST(RosEventPacket, every_encoding_in_a_sqlite_bag_and_as_event_array) {
  const auto d = temp_dir();
  for (const auto& c : cases())
    for (const char* type : {"event_camera_msgs/msg/EventPacket", "event_array_msgs/msg/EventArray"}) {
      const auto p = d / (c.encoding + ".db3");
      make_db3(p, {{"/events", type}}, {{1, packet_cdr(c.encoding, c.time_base, c.payload)}});
      expect_case(p, c);
    }
}

// ---- MCAP built by hand: magic, Header, [Schema, Channel, Message | Chunk], DataEnd, summary, Footer.

struct Mcap {
  Bytes b;
  Mcap() {
    b.raw({std::byte{0x89}, std::byte{'M'}, std::byte{'C'}, std::byte{'A'}, std::byte{'P'}, std::byte{'0'},
           std::byte{'\r'}, std::byte{'\n'}});
    rec(b, 0x01, Bytes{}.le<std::uint32_t>(4).str("ros2").le<std::uint32_t>(4).str("test"));
  }
  static void rec(Bytes& out, std::uint8_t op, const Bytes& body) {
    out.le(op).le<std::uint64_t>(body.b.size()).raw(body.b);
  }
  static Bytes str(Bytes x, std::string_view s) {
    x.le<std::uint32_t>(static_cast<std::uint32_t>(s.size())).str(s);
    return x;
  }
  static Bytes schema_channel(const std::string& type, const std::string& topic) {
    Bytes o;
    rec(o, 0x03, str(str(Bytes{}.le<std::uint16_t>(1), type), "ros2msg").le<std::uint32_t>(0));
    rec(o, 0x04, str(str(Bytes{}.le<std::uint16_t>(7).le<std::uint16_t>(1), topic), "cdr").le<std::uint32_t>(0));
    return o;
  }
  static Bytes message(std::uint64_t t, const std::vector<std::byte>& data) {
    Bytes o;
    rec(o, 0x05, Bytes{}.le<std::uint16_t>(7).le<std::uint32_t>(0).le<std::uint64_t>(t).le<std::uint64_t>(t).raw(data));
    return o;
  }
  void end(bool with_summary, std::uint64_t chunk_at = 0, std::uint64_t chunk_len = 0) {
    rec(b, 0x0F, Bytes{}.le<std::uint32_t>(0));
    std::uint64_t summary = 0;
    if (with_summary) {
      summary = b.b.size();
      Bytes ci;
      ci.le<std::uint64_t>(0).le<std::uint64_t>(0).le<std::uint64_t>(chunk_at).le<std::uint64_t>(chunk_len);
      ci.le<std::uint32_t>(0).le<std::uint64_t>(0).le<std::uint32_t>(0).le<std::uint64_t>(0).le<std::uint64_t>(0);
      rec(b, 0x08, ci);
    }
    rec(b, 0x02, Bytes{}.le<std::uint64_t>(summary).le<std::uint64_t>(0).le<std::uint32_t>(0));
    b.raw({std::byte{0x89}, std::byte{'M'}, std::byte{'C'}, std::byte{'A'}, std::byte{'P'}, std::byte{'0'},
           std::byte{'\r'}, std::byte{'\n'}});
  }
};

TEST(RosEventPacket, every_encoding_in_hand_built_mcap_linear_and_indexed) {
  const auto d = temp_dir();
  for (const auto& c : cases()) {
    const auto msg = packet_cdr(c.encoding, c.time_base, c.payload);
    {  // unchunked records, no summary: linear scan
      Mcap m;
      m.b.raw(Mcap::schema_channel("event_camera_msgs/msg/EventPacket", "/events").b);
      m.b.raw(Mcap::message(1, msg).b);
      m.end(false);
      const auto p = d / (c.encoding + "_linear.mcap");
      write_file(p, m.b.b);
      EXPECT_EQ(io::detect_format(p), io::Format::kMcap);
      expect_case(p, c);
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), "linear scan");
    }
    {  // one uncompressed chunk (uncompressed_crc 0 = not checked) found through its chunk index
      Mcap m;
      Bytes records;
      records.raw(Mcap::schema_channel("event_camera_msgs/msg/EventPacket", "/events").b);
      records.raw(Mcap::message(1, msg).b);
      Bytes chunk;
      chunk.le<std::uint64_t>(1).le<std::uint64_t>(1).le<std::uint64_t>(records.b.size()).le<std::uint32_t>(0);
      chunk.le<std::uint32_t>(0).le<std::uint64_t>(records.b.size()).raw(records.b);
      const std::uint64_t at = m.b.b.size();
      Mcap::rec(m.b, 0x06, chunk);
      m.end(true, at, m.b.b.size() - at);
      const auto p = d / (c.encoding + "_indexed.mcap");
      write_file(p, m.b.b);
      expect_case(p, c);
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), "summary index");
    }
  }
}

// ---- dvs_msgs / prophesee_event_msgs EventArray and sensor_msgs/Imu, CDR built by hand, in
// sqlite3 and in MCAP (unchunked, and in chunks uncompressed, LZ4 frame and zstd with their CRC).

// CRC-32 (IEEE 802.3, reflected, as MCAP uses it), bit by bit.
std::uint32_t crc32(const std::vector<std::byte>& b) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (auto x : b) {
    c ^= std::to_integer<std::uint32_t>(x);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

// dvs_msgs/msg/EventArray: header (stamp, frame_id), height, width, Event[] {x u16, y u16, ts
// (sec i32, nanosec u32), polarity bool}, each element aligned as its members are.
std::vector<std::byte> dvs_array_cdr() {
  Cdr c;
  c.put<std::int32_t>(100).put<std::uint32_t>(0).str("dvs");
  c.put<std::uint32_t>(180).put<std::uint32_t>(240).put<std::uint32_t>(4);
  c.put<std::uint16_t>(3).put<std::uint16_t>(4).put<std::int32_t>(100).put<std::uint32_t>(1'500).put<std::uint8_t>(1);
  c.put<std::uint16_t>(239).put<std::uint16_t>(179).put<std::int32_t>(100).put<std::uint32_t>(999'999'999);
  c.put<std::uint8_t>(0);
  c.put<std::uint16_t>(240).put<std::uint16_t>(0).put<std::int32_t>(101).put<std::uint32_t>(0).put<std::uint8_t>(1);
  c.put<std::uint16_t>(0).put<std::uint16_t>(0).put<std::int32_t>(101).put<std::uint32_t>(2'000).put<std::uint8_t>(0);
  return c.b.b;
}
// The events above: 1.5 µs floors to 1 µs; (240, 0) lies outside 240×180 and is dropped, counted.
const std::vector<Event> kDvsEvents = {{100'000'001, 3, 4, 1}, {100'999'999, 239, 179, 0}, {101'000'002, 0, 0, 0}};

// sensor_msgs/msg/Imu: header, orientation (4 f64) + covariance (9), angular_velocity (3, rad/s)
// + covariance, linear_acceleration (3, m/s²) + covariance; f64 aligned to 8.
std::vector<std::byte> imu_cdr(std::int32_t sec, std::uint32_t nsec) {
  Cdr c;
  c.put<std::int32_t>(sec).put<std::uint32_t>(nsec).str("imu");
  for (int i = 0; i < 4; ++i) c.put<double>(i == 3 ? 1.0 : 0.0);
  for (int i = 0; i < 9; ++i) c.put<double>(i == 0 ? -1.0 : 0.0);
  for (double v : {M_PI / 2, -M_PI, M_PI / 180}) c.put<double>(v);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
  for (double v : {9.80665 * 0.5, -9.80665, 9.80665 * 2}) c.put<double>(v);
  for (int i = 0; i < 9; ++i) c.put<double>(0.0);
  return c.b.b;
}

void expect_dvs_and_imu(const fs::path& p, const std::string& what) {
  SCOPED_TRACE(what);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(a.last, io::ReadStatus::kEnd);
  EXPECT_TRUE(r->errors().empty());
  EXPECT_TRUE(a.events == kDvsEvents) << a.events.size() << " events";
  EXPECT_EQ(r->violations().at("address_out_of_range"), 1u);
  ASSERT_EQ(a.imu.size(), 2u);
  EXPECT_EQ(a.imu[0].t_us, 100'000'500);
  EXPECT_EQ(a.imu[1].t_us, 101'000'000);
  for (const auto& s : a.imu) {
    EXPECT_FLOAT_EQ(s.gyro_dps[0], 90.0f);
    EXPECT_FLOAT_EQ(s.gyro_dps[1], -180.0f);
    EXPECT_FLOAT_EQ(s.gyro_dps[2], 1.0f);
    EXPECT_FLOAT_EQ(s.accel_g[0], 0.5f);
    EXPECT_FLOAT_EQ(s.accel_g[1], -1.0f);
    EXPECT_FLOAT_EQ(s.accel_g[2], 2.0f);
    EXPECT_TRUE(std::isnan(s.temperature_c));
  }
  EXPECT_FALSE(r->skipped_event_data());
  EXPECT_TRUE(io::summarize(*io::open_reader(p)).complete);
}

TEST(RosDvsArrayAndImu, hand_built_cdr_in_sqlite_and_in_every_mcap_chunk_compression) {
  const auto d = temp_dir();
  for (const char* type : {"dvs_msgs/msg/EventArray", "prophesee_event_msgs/msg/EventArray"}) {
    const auto db = d / "dvs.db3";
    make_db3(db, {{"/dvs/events", type}, {"/dvs/imu", "sensor_msgs/msg/Imu"}},
             {{2, imu_cdr(100, 500'000)}, {1, dvs_array_cdr()}, {2, imu_cdr(101, 0)}});
    expect_dvs_and_imu(db, std::string(type) + " sqlite3");
  }
  // The records of one MCAP data section: two schemas, two channels, three messages.
  auto channel = [](std::uint16_t id, const std::string& type, const std::string& topic) {
    Bytes o;
    Mcap::rec(o, 0x03, Mcap::str(Mcap::str(Bytes{}.le<std::uint16_t>(id), type), "ros2msg").le<std::uint32_t>(0));
    Mcap::rec(
        o, 0x04,
        Mcap::str(Mcap::str(Bytes{}.le<std::uint16_t>(id).le<std::uint16_t>(id), topic), "cdr").le<std::uint32_t>(0));
    return o;
  };
  auto message = [](std::uint16_t ch, std::uint64_t t, const std::vector<std::byte>& data) {
    Bytes o;
    Mcap::rec(o, 0x05,
              Bytes{}.le<std::uint16_t>(ch).le<std::uint32_t>(0).le<std::uint64_t>(t).le<std::uint64_t>(t).raw(data));
    return o;
  };
  Bytes records;
  records.raw(channel(1, "dvs_msgs/msg/EventArray", "/dvs/events").b);
  records.raw(channel(2, "sensor_msgs/msg/Imu", "/dvs/imu").b);
  records.raw(message(2, 100'000'500'000, imu_cdr(100, 500'000)).b);
  records.raw(message(1, 100'000'600'000, dvs_array_cdr()).b);
  records.raw(message(2, 101'000'000'000, imu_cdr(101, 0)).b);
  {
    Mcap m;
    m.b.raw(records.b);
    m.end(false);
    write_file(d / "linear.mcap", m.b.b);
    expect_dvs_and_imu(d / "linear.mcap", "mcap, unchunked");
  }
  for (const std::string compression : {"", "lz4", "zstd"}) {
    std::vector<std::byte> packed = records.b;
    if (compression == "lz4") {
      LZ4F_preferences_t prefs{};
      packed.resize(LZ4F_compressFrameBound(records.b.size(), &prefs));
      packed.resize(LZ4F_compressFrame(packed.data(), packed.size(), records.b.data(), records.b.size(), &prefs));
    } else if (compression == "zstd") {
      packed.resize(ZSTD_compressBound(records.b.size()));
      packed.resize(ZSTD_compress(packed.data(), packed.size(), records.b.data(), records.b.size(), 3));
    }
    for (bool indexed : {false, true}) {
      Mcap m;
      Bytes chunk;
      chunk.le<std::uint64_t>(100'000'500'000).le<std::uint64_t>(101'000'000'000);
      chunk.le<std::uint64_t>(records.b.size()).le<std::uint32_t>(crc32(records.b));
      chunk.le<std::uint32_t>(static_cast<std::uint32_t>(compression.size())).str(compression);
      chunk.le<std::uint64_t>(packed.size()).raw(packed);
      const std::uint64_t at = m.b.b.size();
      Mcap::rec(m.b, 0x06, chunk);
      m.end(indexed, at, m.b.b.size() - at);
      const auto p = d / ("chunk_" + compression + (indexed ? "_indexed" : "_linear") + ".mcap");
      write_file(p, m.b.b);
      expect_dvs_and_imu(p, "mcap chunk '" + compression + (indexed ? "', summary index" : "', linear scan"));
      EXPECT_EQ(io::open_reader(p)->info().attributes.at("mcap_read"), indexed ? "summary index" : "linear scan");
      // One flipped bit in the chunk's records fails its CRC: a fault at the chunk, not wrong events.
      if (compression.empty()) {
        auto bad = m.b.b;
        bad[at + 9 + 8 + 8 + 8 + 4 + 4 + 8 + 40] ^= std::byte{0x10};
        write_file(d / "bad_crc.mcap", bad);
        auto r = io::open_reader(d / "bad_crc.mcap");
        const auto a = read_all(*r);
        EXPECT_EQ(a.last, io::ReadStatus::kError);
        ASSERT_FALSE(r->errors().empty());
        EXPECT_EQ(r->errors()[0].offset, at);
        EXPECT_FALSE(io::summarize(*io::open_reader(d / "bad_crc.mcap")).complete);
      }
    }
  }
}

// ---- horizon's ROS 2 writers

struct Rec {
  std::vector<Event> events;
  std::vector<io::ImuSample> imu;
  std::vector<io::TriggerEvent> triggers;
};

Rec recording(std::int64_t t0) {
  Rec r;
  r.events = random_events(30000, 346, 260, 77, t0);
  std::mt19937_64 rng(5);
  for (std::int64_t t = t0; t < r.events.back().t_us; t += 1000) {
    io::ImuSample s;
    s.t_us = t;
    for (std::size_t k = 0; k < 3; ++k) {
      s.accel_g[k] =
          static_cast<float>(static_cast<int>(rng() % 2000) - 1000) / 512.0f + 0.001f * static_cast<float>(k);
      s.gyro_dps[k] = static_cast<float>(static_cast<int>(rng() % 2000) - 1000) / 7.0f;
    }
    r.imu.push_back(s);  // temperature NaN: sensor_msgs/Imu has none
  }
  for (std::int64_t t = t0 + 7; t < r.events.back().t_us; t += 3333)
    r.triggers.push_back({t, static_cast<std::uint8_t>(t % 3), static_cast<std::uint8_t>(t & 1)});
  return r;
}

TEST(Rosbag2Writer, sqlite_and_mcap_with_libcaer_and_evt3_round_trip_everything) {
  const auto d = temp_dir();
  struct W {
    io::OutputFormat f;
    const char* ext;
    const char* encoding;
    const char* codec;
    std::int64_t t0;
  };
  for (const W w : {W{io::OutputFormat::kRosBag2Sqlite, ".db3", "libcaer", "", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "libcaer", "zstd", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "libcaer", "lz4", 1'700'000'000'000'000},
                    W{io::OutputFormat::kRosBag2Mcap, ".mcap", "evt3", "none", 1000},
                    W{io::OutputFormat::kRosBag2Sqlite, ".db3", "evt3", "", 20'000'000}}) {
    const auto r = recording(w.t0);
    const auto p = d / (std::string(w.encoding) + "_" + w.codec + w.ext);
    io::WriterOptions o;
    o.geometry = {346, 260};
    o.layout = w.encoding;
    o.codec = w.codec;
    auto wr = io::open_writer(w.f, p, o);
    for (std::size_t i = 0; i < r.events.size(); i += 10000) {
      const auto e = std::min(r.events.size(), i + 10000);
      const std::int64_t lo = i == 0 ? INT64_MIN : r.events[i].t_us,
                         hi = e == r.events.size() ? INT64_MAX : r.events[e].t_us;
      std::vector<io::ImuSample> imu;
      std::vector<io::TriggerEvent> tr;
      for (const auto& s : r.imu)
        if (s.t_us >= lo && s.t_us < hi) imu.push_back(s);
      for (const auto& t : r.triggers)
        if (t.t_us >= lo && t.t_us < hi) tr.push_back(t);
      wr->write(std::span(r.events).subspan(i, e - i), imu, tr, horizon::events::kUnknownHostTime);
    }
    wr->close();
    auto rd = io::open_reader(p);
    const auto a = read_all(*rd);
    EXPECT_EQ(a.last, io::ReadStatus::kEnd) << p;
    EXPECT_TRUE(rd->errors().empty()) << p;
    EXPECT_EQ(rd->info().geometry.width, 346);
    std::int64_t shift = 0;
    if (std::string(w.encoding) == "evt3") shift = (w.t0 >> 24) << 24;
    ASSERT_EQ(a.events.size(), r.events.size()) << p;
    for (std::size_t i = 0; i < a.events.size(); ++i) {
      auto e = r.events[i];
      e.t_us -= shift;
      ASSERT_EQ(a.events[i], e) << p << " event " << i;
    }
    ASSERT_EQ(a.imu.size(), r.imu.size()) << p;
    for (std::size_t i = 0; i < a.imu.size(); ++i) {
      EXPECT_EQ(a.imu[i].t_us, r.imu[i].t_us);
      EXPECT_EQ(a.imu[i].accel_g, r.imu[i].accel_g);
      EXPECT_EQ(a.imu[i].gyro_dps, r.imu[i].gyro_dps);
    }
    ASSERT_EQ(a.triggers.size(), r.triggers.size()) << p;
    for (std::size_t i = 0; i < a.triggers.size(); ++i) {
      auto t = r.triggers[i];
      t.t_us -= shift;
      EXPECT_EQ(a.triggers[i], t) << p << " trigger " << i;
    }
    const auto s = io::summarize(*io::open_reader(p));
    EXPECT_TRUE(s.complete) << p;
    EXPECT_GE(s.streams.size(), std::string(w.encoding) == "evt3" ? 2u : 3u) << p;  // evt3 carries triggers inline
  }
}

TEST(Rosbag2Writer, mcap_without_its_summary_reads_by_linear_scan) {
  const auto d = temp_dir();
  const auto r = recording(1'000'000);
  const auto p = d / "full.mcap";
  io::WriterOptions o;
  o.geometry = {346, 260};
  auto w = io::open_writer(io::OutputFormat::kRosBag2Mcap, p, o);
  w->write(r.events, r.imu, r.triggers, horizon::events::kUnknownHostTime);
  w->close();
  auto full = read_file(p);
  // Keep everything up to and including Data End (opcode 0x0F, 4-byte body); append an empty Footer.
  std::size_t end = 0;
  for (std::size_t at = 8; at + 9 <= full.size();) {
    std::uint64_t n = 0;
    std::memcpy(&n, full.data() + at + 1, 8);
    if (std::to_integer<int>(full[at]) == 0x0F) {
      end = at + 9 + n;
      break;
    }
    at += 9 + n;
  }
  ASSERT_GT(end, 0u);
  full.resize(end);
  Bytes tail;
  tail.le<std::uint8_t>(0x02).le<std::uint64_t>(20).le<std::uint64_t>(0).le<std::uint64_t>(0).le<std::uint32_t>(0);
  tail.raw({std::byte{0x89}, std::byte{'M'}, std::byte{'C'}, std::byte{'A'}, std::byte{'P'}, std::byte{'0'},
            std::byte{'\r'}, std::byte{'\n'}});
  full.insert(full.end(), tail.b.begin(), tail.b.end());
  write_file(d / "linear.mcap", full);
  auto a = io::open_reader(p), b = io::open_reader(d / "linear.mcap");
  EXPECT_EQ(a->info().attributes.at("mcap_read"), "summary index");
  EXPECT_EQ(b->info().attributes.at("mcap_read"), "linear scan");
  const auto ra = read_all(*a), rb = read_all(*b);
  EXPECT_TRUE(ra.events == rb.events);
  EXPECT_EQ(ra.events.size(), r.events.size());
  EXPECT_EQ(ra.imu.size(), rb.imu.size());
  EXPECT_TRUE(ra.triggers == rb.triggers);
}

TEST(Rosbag2Reader, real_libcaer_bag_checksums) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "ros2-bag/libcaer_rollover_0.db3";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  std::uint64_t sx = 0, sy = 0, sp = 0;
  for (const auto& e : a.events)
    sx += static_cast<std::uint64_t>(e.x), sy += static_cast<std::uint64_t>(e.y), sp += e.polarity;
  // The README's sums of x, y and polarity over all events.
  EXPECT_EQ(sx, 111651612u);
  EXPECT_EQ(sy, 82801007u);
  EXPECT_EQ(sp, 181908u);
}

}  // namespace
