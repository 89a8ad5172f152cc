// tests/io/ros_test_util.hpp — ROS messages and bags built by hand for the io tests:
// event_camera_msgs/EventPacket in CDR and ROS 1 serialisation, one payload per codec
// encoding written from the encoding's definition, ROS 1 bags, sqlite3 rosbag2 tables and
// MCAP files record by record.
#pragma once

#include <sqlite3.h>

#include <string>
#include <utility>
#include <vector>

#include "horizon/io/event_reader.hpp"
#include "test_util.hpp"

namespace rostest {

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

inline std::vector<std::byte> packet_cdr(const std::string& enc, std::uint64_t time_base,
                                         const std::vector<std::byte>& payload, std::uint32_t w = 640,
                                         std::uint32_t h = 480) {
  Cdr c;
  c.put<std::int32_t>(1).put<std::uint32_t>(2).str("cam");
  c.put<std::uint32_t>(h).put<std::uint32_t>(w).put<std::uint64_t>(0).put<std::uint64_t>(time_base).str(enc);
  c.put<std::uint8_t>(0).bytes(payload);
  return c.b.b;
}

inline std::vector<std::byte> packet_ros1(const std::string& enc, std::uint64_t time_base,
                                          const std::vector<std::byte>& payload) {
  Bytes m;
  m.le<std::uint32_t>(0).le<std::uint32_t>(1).le<std::uint32_t>(2).le<std::uint32_t>(3).str("cam");
  m.le<std::uint32_t>(480).le<std::uint32_t>(640).le<std::uint64_t>(0).le<std::uint64_t>(time_base);
  m.le<std::uint32_t>(static_cast<std::uint32_t>(enc.size())).str(enc).le<std::uint8_t>(0);
  m.le<std::uint32_t>(static_cast<std::uint32_t>(payload.size())).raw(payload);
  return m.b;
}

inline std::vector<std::byte> words(std::initializer_list<std::uint16_t> w) {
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
inline std::vector<Case> cases() {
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

inline void expect_case(const fs::path& p, const Case& c) {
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

// ROS 1 bag v2.0: the version line, a bag header record, then connection and message records.
struct Ros1Bag {
  Bytes out;
  Ros1Bag() {
    using namespace horizon::test::ros1;
    out.str("#ROSBAG V2.0\n");
    record(fields({{"op", u8(3)}, {"index_pos", u64(0)}, {"conn_count", u32(1)}, {"chunk_count", u32(0)}}), {});
  }
  void record(const Bytes& header, const std::vector<std::byte>& data) {
    horizon::test::ros1::record(out, header, data);
  }
  void connection(std::uint32_t id, const char* topic, const char* type) {
    using namespace horizon::test::ros1;
    record(fields({{"op", u8(7)}, {"conn", u32(id)}, {"topic", s(topic)}}),
           fields({{"topic", s(topic)}, {"type", s(type)}, {"md5sum", s("*")}, {"message_definition", s("-")}}).b);
  }
  void message(std::uint32_t conn, const std::vector<std::byte>& data) {
    using namespace horizon::test::ros1;
    record(fields({{"op", u8(2)}, {"conn", u32(conn)}, {"time", u64(0)}}), data);
  }
};

// sqlite3 rosbag2, built with sqlite's API (tables as rosbag2 defines them).
inline void make_db3(const fs::path& p, const std::vector<std::pair<std::string, std::string>>& topics,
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

// MCAP built by hand: magic, Header, [Schema, Channel, Message | Chunk], DataEnd, summary, Footer.
struct Mcap {
  Bytes b;
  /// The 8 bytes that open and close an MCAP file.
  static std::vector<std::byte> magic() {
    return {std::byte{0x89}, std::byte{'M'}, std::byte{'C'},  std::byte{'A'},
            std::byte{'P'},  std::byte{'0'}, std::byte{'\r'}, std::byte{'\n'}};
  }
  Mcap() {
    b.raw(magic());
    rec(b, 0x01, Bytes{}.le<std::uint32_t>(4).str("ros2").le<std::uint32_t>(4).str("test"));
  }
  static void rec(Bytes& out, std::uint8_t op, const Bytes& body) {
    out.le(op).le<std::uint64_t>(body.b.size()).raw(body.b);
  }
  static Bytes str(Bytes x, std::string_view s) {
    x.le<std::uint32_t>(static_cast<std::uint32_t>(s.size())).str(s);
    return x;
  }
  /// A Schema record (ros2msg) and the Channel record (cdr) of a topic using it.
  static Bytes schema_channel(const std::string& type, const std::string& topic, std::uint16_t schema = 1,
                              std::uint16_t channel = 7) {
    Bytes o;
    rec(o, 0x03, str(str(Bytes{}.le<std::uint16_t>(schema), type), "ros2msg").le<std::uint32_t>(0));
    rec(o, 0x04,
        str(str(Bytes{}.le<std::uint16_t>(channel).le<std::uint16_t>(schema), topic), "cdr").le<std::uint32_t>(0));
    return o;
  }
  /// A Message record logged and published at t [ns].
  static Bytes message(std::uint64_t t, const std::vector<std::byte>& data, std::uint16_t channel = 7) {
    Bytes o;
    rec(o, 0x05,
        Bytes{}.le<std::uint16_t>(channel).le<std::uint32_t>(0).le<std::uint64_t>(t).le<std::uint64_t>(t).raw(data));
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
    b.raw(magic());
  }
};

}  // namespace rostest
