// tests/fuzz/make_corpus.cpp — builds the fuzz seed corpora in the build tree.
//
// Usage: make_corpus OUT_DIR [SHARED_DATA_DIR]. Writes OUT_DIR/<target>/ seeds:
// prefixes (≤ 256 KiB) of the real recordings in ../shared/data (never copied
// into the repository) plus small generated files for every format. Runs at
// test time (ctest fixture), so nothing third-party is committed.
#include <hdf5.h>
#include <lz4frame.h>
#include <sqlite3.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "byte_builder.hpp"
#include "horizon/io/aedat4_writer.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/writer.hpp"
#include "horizon/protocol/davis_wire.hpp"

namespace fs = std::filesystem;
using horizon::events::Event;

namespace {

std::vector<Event> events(std::size_t n, int w, int h, std::int64_t t0, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Event> v;
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    t += rng() % 3;
    v.push_back({t, static_cast<std::int16_t>(rng() % static_cast<unsigned>(w)),
                 static_cast<std::int16_t>(rng() % static_cast<unsigned>(h)), static_cast<std::uint8_t>(rng() & 1)});
  }
  return v;
}

using B = horizon::test::ByteBuilder;

void put(const fs::path& p, const std::vector<std::byte>& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

void prefix(const fs::path& src, const fs::path& dst, std::size_t max) {
  if (!fs::exists(src)) return;
  std::ifstream f(src, std::ios::binary);
  std::vector<char> c(max);
  f.read(c.data(), static_cast<std::streamsize>(max));
  c.resize(static_cast<std::size_t>(f.gcount()));
  std::ofstream o(dst, std::ios::binary);
  o.write(c.data(), static_cast<std::streamsize>(c.size()));
}

std::vector<std::byte> wire(const std::vector<Event>& ev) {
  horizon::protocol::DavisWireEncoder enc;
  std::vector<std::byte> out(ev.size() * 12 + 4096);
  const auto r = enc.encode(std::span<const Event>(ev), std::span<std::byte>(out));
  out.resize(r.bytes_written);
  return out;
}

using namespace horizon::test::ros1;

std::vector<std::byte> bag(bool lz4) {
  B inner;
  record(inner, fields({{"op", u8(7)}, {"conn", u32(0)}, {"topic", s("/dvs/events")}}),
         fields({{"topic", s("/dvs/events")},
                 {"type", s("dvs_msgs/EventArray")},
                 {"md5sum", s("5e8beee5a6c107e504c2e78903c224b8")}})
             .b);
  const auto ev = events(40, 240, 180, 1'000'000, 5);
  record(inner, fields({{"op", u8(2)}, {"conn", u32(0)}, {"time", u64(1)}}), event_array(ev, 1, 1));
  std::vector<std::byte> data = inner.b;
  if (lz4) {
    LZ4F_preferences_t prefs{};
    data.resize(LZ4F_compressFrameBound(inner.b.size(), &prefs));
    data.resize(LZ4F_compressFrame(data.data(), data.size(), inner.b.data(), inner.b.size(), &prefs));
  }
  B out;
  out.str("#ROSBAG V2.0\n");
  record(out, fields({{"op", u8(3)}, {"index_pos", u64(0)}}), {});
  record(out,
         fields({{"op", u8(5)},
                 {"compression", s(lz4 ? "lz4" : "none")},
                 {"size", u32(static_cast<std::uint32_t>(inner.b.size()))}}),
         data);
  return out.b;
}

std::vector<std::byte> aedat31() {
  B f;
  f.str("#!AER-DAT3.1\r\n#Format: RAW\r\n#Source 1: DAVIS240C\r\n#!END-HEADER\r\n");
  const auto ev = events(30, 240, 180, 100, 6);
  f.le<std::int16_t>(1).le<std::int16_t>(1).le<std::int32_t>(8).le<std::int32_t>(4).le<std::int32_t>(0);
  f.le<std::int32_t>(30).le<std::int32_t>(30).le<std::int32_t>(30);
  for (const auto& e : ev)
    f.le<std::uint32_t>((static_cast<std::uint32_t>(e.x) << 17) | (static_cast<std::uint32_t>(e.y) << 2) |
                        (e.polarity << 1) | 1u)
        .le<std::int32_t>(static_cast<std::int32_t>(e.t_us));
  f.le<std::int16_t>(3).le<std::int16_t>(1).le<std::int32_t>(36).le<std::int32_t>(4).le<std::int32_t>(0);
  f.le<std::int32_t>(1).le<std::int32_t>(1).le<std::int32_t>(1).le<std::uint32_t>(1).le<std::int32_t>(200);
  for (int i = 0; i < 7; ++i) f.le<float>(1.0f);
  return f.b;
}

void ros2(const fs::path& p) {
  fs::remove(p);
  sqlite3* db = nullptr;
  if (sqlite3_open(p.string().c_str(), &db) != SQLITE_OK) return;
  sqlite3_exec(db,
               "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT, "
               "offered_qos_profiles TEXT);"
               "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);"
               "INSERT INTO topics VALUES(1,'/event_camera/events','event_camera_msgs/msg/EventPacket','cdr','');",
               nullptr, nullptr, nullptr);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES(1, ?, ?)", -1, &st, nullptr);
  for (int k = 0; k < 3; ++k) {
    const auto ev = events(20, 640, 480, 1000 * k, static_cast<unsigned>(k));
    B m;
    m.le<std::uint32_t>(0x00000100);  // 00 01 00 00
    m.le<std::int32_t>(1).le<std::uint32_t>(0).le<std::uint32_t>(4).str("cam").le<std::uint8_t>(0);
    m.le<std::uint32_t>(480)
        .le<std::uint32_t>(640)
        .le<std::uint64_t>(static_cast<std::uint64_t>(k))
        .le<std::uint64_t>(1'000'000'000);
    m.le<std::uint32_t>(8).str("libcaer").le<std::uint8_t>(0).le<std::uint8_t>(0);
    while (m.b.size() % 4) m.b.push_back(std::byte{0});
    m.le<std::uint32_t>(static_cast<std::uint32_t>(ev.size() * 8));
    for (const auto& e : ev)
      m.le<std::uint32_t>((static_cast<std::uint32_t>(e.x) << 17) | (static_cast<std::uint32_t>(e.y) << 2) |
                          (e.polarity << 1) | 1u)
          .le<std::int32_t>(static_cast<std::int32_t>(e.t_us));
    sqlite3_bind_int64(st, 1, k);
    sqlite3_bind_blob(st, 2, m.b.data(), static_cast<int>(m.b.size()), SQLITE_TRANSIENT);
    sqlite3_step(st);
    sqlite3_reset(st);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
}

// Small HDF5 files built with libhdf5 directly (contiguous datasets, newest file format, so a
// seed is a few kB): the plain layout in /events and at the root (xs/ys/ts/ps, float seconds,
// polarity -1/1, size attributes, t_offset), and Prophesee's /CD/events compound.
template <class T>
void h5_put(hid_t loc, const char* name, hid_t type, const std::vector<T>& v) {
  const hsize_t n = v.size();
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t ds = H5Dcreate2(loc, name, type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(ds);
  H5Sclose(sp);
}
void h5_attr(hid_t loc, const char* name, std::int32_t v) {
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(loc, name, H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT32, &v);
  H5Aclose(a);
  H5Sclose(sp);
}
/// Four event columns under `names` (x, y, t, p order) in loc.
template <class X, class T, class P>
void h5_events(hid_t loc, const std::array<const char*, 4>& names, hid_t xy_type, const std::vector<X>& x,
               const std::vector<X>& y, hid_t t_type, const std::vector<T>& t, hid_t p_type, const std::vector<P>& p) {
  h5_put(loc, names[0], xy_type, x);
  h5_put(loc, names[1], xy_type, y);
  h5_put(loc, names[2], t_type, t);
  h5_put(loc, names[3], p_type, p);
}
hid_t h5_create(const fs::path& p) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  const hid_t f = H5Fcreate(p.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  return f;
}
void hdf5_seeds(const fs::path& dir) {
  const auto ev = events(60, 240, 180, 2000, 9);
  std::vector<std::uint16_t> x, y;
  std::vector<std::int64_t> t;
  std::vector<std::uint8_t> p;
  std::vector<double> ts;
  std::vector<std::int8_t> ps;
  for (const auto& e : ev) {
    x.push_back(static_cast<std::uint16_t>(e.x));
    y.push_back(static_cast<std::uint16_t>(e.y));
    t.push_back(e.t_us);
    p.push_back(e.polarity);
    ts.push_back(static_cast<double>(e.t_us) * 1e-6);
    ps.push_back(static_cast<std::int8_t>(e.polarity ? 1 : -1));
  }
  {
    const hid_t f = h5_create(dir / "events_group");
    const hid_t g = H5Gcreate2(f, "events", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    h5_events(g, {"x", "y", "t", "p"}, H5T_NATIVE_UINT16, x, y, H5T_NATIVE_INT64, t, H5T_NATIVE_UINT8, p);
    h5_attr(g, "width", 240);
    h5_attr(g, "height", 180);
    h5_put(f, "t_offset", H5T_NATIVE_INT64, std::vector<std::int64_t>{1000});
    H5Gclose(g);
    H5Fclose(f);
  }
  {
    const hid_t f = h5_create(dir / "root_xs_float_seconds");
    h5_events(f, {"xs", "ys", "ts", "ps"}, H5T_NATIVE_UINT16, x, y, H5T_NATIVE_DOUBLE, ts, H5T_NATIVE_INT8, ps);
    h5_attr(f, "sensor_width", 240);
    h5_attr(f, "sensor_height", 180);
    H5Fclose(f);
  }
  {
    struct Cd {
      std::uint16_t x, y;
      std::int16_t p;
      std::int64_t t;
    };
    std::vector<Cd> cd;
    for (const auto& e : ev)
      cd.push_back({static_cast<std::uint16_t>(e.x), static_cast<std::uint16_t>(e.y), e.polarity, e.t_us});
    const hid_t type = H5Tcreate(H5T_COMPOUND, sizeof(Cd));
    H5Tinsert(type, "x", HOFFSET(Cd, x), H5T_NATIVE_UINT16);
    H5Tinsert(type, "y", HOFFSET(Cd, y), H5T_NATIVE_UINT16);
    H5Tinsert(type, "p", HOFFSET(Cd, p), H5T_NATIVE_INT16);
    H5Tinsert(type, "t", HOFFSET(Cd, t), H5T_NATIVE_INT64);
    const hid_t f = h5_create(dir / "prophesee_cd");
    const hid_t g = H5Gcreate2(f, "CD", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    h5_put(g, "events", type, cd);
    H5Gclose(g);
    H5Fclose(f);
    H5Tclose(type);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_corpus OUT_DIR [SHARED_DATA_DIR]\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path data = argc > 2 ? fs::path(argv[2]) : fs::path();
  for (const char* d : {"davis_wire", "aedat2", "aedat31", "aedat4", "ecd", "rosbag1", "rosbag2", "evt2", "evt3",
                        "capture", "mcap", "dat", "hdf5", "event_packet"})
    fs::create_directories(out / d);
  constexpr std::size_t kMax = 256 * 1024;
  // Real recordings (prefixes) when available.
  if (!data.empty() && fs::exists(data)) {
    prefix(data / "davis240c/IMU_translBoxes.aedat", out / "aedat2/davis240c", kMax);
    prefix(data / "synthetic/RotatingBar.aedat", out / "aedat2/rotatingbar", 4096);
    prefix(data / "dvs128/DVS128-2017-03-21-short.aedat", out / "aedat2/dvs128", 64 * 1024);
    prefix(data / "dvxplorer/sample.aedat4", out / "aedat4/dvxplorer", 64 * 1024);
    prefix(data / "ecd-text/boxes_rotation/events.txt", out / "ecd/boxes_rotation", 8192);
    prefix(data / "prophesee/evt2_sample.raw", out / "evt2/evt2", 32 * 1024);
    prefix(data / "prophesee/evt3_sample.raw", out / "evt3/evt3", 32 * 1024);
    prefix(data / "ros2-bag/libcaer_rollover_0.db3", out / "rosbag2/libcaer_rollover", kMax);
  }
  // Generated seeds.
  const auto ev = events(500, 240, 180, 5'000'000, 1);
  put(out / "davis_wire/stream", [&] {
    auto w = wire(ev);
    w.insert(w.begin(), std::byte{7});
    return w;
  }());
  for (auto codec :
       {horizon::io::Aedat4Codec::kNone, horizon::io::Aedat4Codec::kLz4, horizon::io::Aedat4Codec::kZstd}) {
    horizon::io::Aedat4WriterOptions o;
    o.codec = codec;
    o.packet_events = 100;
    horizon::io::Aedat4Writer w(out / "aedat4" / ("gen" + std::to_string(static_cast<int>(codec))), o);
    w.write(ev);
    w.close();
  }
  {
    horizon::io::CaptureHeader h;
    h.config = {{"bias.DiffBn", "N(4,39)"}};
    horizon::io::CaptureWriter w(out / "capture/gen", h, {false, 3, 2048});
    const auto s = wire(ev);
    for (std::size_t at = 0, i = 0; at < s.size(); at += 777, ++i)
      w.write_transfer(static_cast<std::int64_t>(i * 1000),
                       std::span<const std::byte>(s).subspan(at, std::min<std::size_t>(777, s.size() - at)));
    w.close();
    horizon::io::CaptureWriter z(out / "capture/genz", h, {true, 3, 2048});
    z.write_transfer(1, s);
    z.close();
  }
  put(out / "aedat31/gen", aedat31());
  put(out / "rosbag1/plain", bag(false));
  put(out / "rosbag1/lz4", bag(true));
  ros2(out / "rosbag2/gen.db3");
  put(out / "ecd/gen", B{}.str("0.000001000 1 2 1\r\n0.000002500 3 4 0\n1.5 239 179 1\n").b);
  put(out / "evt2/gen",
      B{}.str("% evt 2.0\n% geometry 640x480\n").le<std::uint32_t>(0x80000001u).le<std::uint32_t>(0x10C00814u).b);
  put(out / "evt3/gen", B{}.str("% evt 3.0\n% format EVT3;height=720;width=1280\n")
                            .le<std::uint16_t>(0x8001)
                            .le<std::uint16_t>(0x6005)
                            .le<std::uint16_t>(0x0010)
                            .le<std::uint16_t>(0x2807)
                            .le<std::uint16_t>(0x3064)
                            .le<std::uint16_t>(0x4005)
                            .le<std::uint16_t>(0x5081)
                            .b);
  // Every writer's output, small: events with IMU samples and triggers.
  {
    std::vector<horizon::io::ImuSample> imu(5);
    std::vector<horizon::io::TriggerEvent> tr(3);
    for (std::size_t i = 0; i < imu.size(); ++i) imu[i].t_us = ev[i * 90].t_us, imu[i].accel_g = {0.5f, -1, 0.25f};
    for (std::size_t i = 0; i < tr.size(); ++i) tr[i] = {ev[i * 150].t_us, static_cast<std::uint8_t>(i), 1};
    const std::vector<Event> head(ev.begin(), ev.begin() + 300);
    struct W {
      horizon::io::OutputFormat f;
      const char* dir;
      const char* name;
      const char* layout;
      const char* codec;
    };
    for (const W w : {W{horizon::io::OutputFormat::kRosBag2Mcap, "mcap", "libcaer_zstd", "libcaer", "zstd"},
                      W{horizon::io::OutputFormat::kRosBag2Mcap, "mcap", "evt3_lz4", "evt3", "lz4"},
                      W{horizon::io::OutputFormat::kRosBag2Mcap, "mcap", "libcaer_none", "libcaer", "none"},
                      W{horizon::io::OutputFormat::kRosBag2Sqlite, "rosbag2", "libcaer", "libcaer", ""},
                      W{horizon::io::OutputFormat::kRosBag2Sqlite, "rosbag2", "evt3", "evt3", ""},
                      W{horizon::io::OutputFormat::kHdf5, "hdf5", "writer_gzip", "", "gzip"},
                      W{horizon::io::OutputFormat::kAedat2, "aedat2", "writer_davis", "davis", ""}}) {
      horizon::io::WriterOptions o;
      o.geometry = {240, 180};
      o.layout = w.layout;
      o.codec = w.codec;
      auto wr = horizon::io::open_writer(w.f, out / w.dir / w.name, o);
      wr->write(head, imu, tr, horizon::events::kUnknownHostTime);
      wr->close();
    }
  }
  hdf5_seeds(out / "hdf5");
  // Prophesee DAT, version 2 and 1.
  {
    B d;
    d.str("% Data file containing CD events\n% Version 2\n% Width 640\n% Height 480\n")
        .le<std::uint8_t>(12)
        .le<std::uint8_t>(8);
    for (const auto& e : events(200, 640, 480, 1000, 3))
      d.le<std::uint32_t>(static_cast<std::uint32_t>(e.t_us))
          .le<std::uint32_t>(static_cast<std::uint32_t>(e.x) | (static_cast<std::uint32_t>(e.y) << 14) |
                             (static_cast<std::uint32_t>(e.polarity) << 28));
    put(out / "dat/v2", d.b);
    B v1;
    v1.str("% Data file containing Event2D\n% Version 1\n").le<std::uint8_t>(0).le<std::uint8_t>(8);
    for (const auto& e : events(100, 304, 240, 50, 4))
      v1.le<std::uint32_t>(static_cast<std::uint32_t>(e.t_us))
          .le<std::uint32_t>(static_cast<std::uint32_t>(e.x) | (static_cast<std::uint32_t>(e.y) << 9) |
                             (static_cast<std::uint32_t>(e.polarity) << 17));
    put(out / "dat/v1", v1.b);
  }
  // EventPacket payloads: [encoding selector][width u16][height u16][payload].
  {
    auto packet = [&](std::uint8_t enc, const B& payload) {
      B p;
      p.le<std::uint8_t>(enc).le<std::uint16_t>(640).le<std::uint16_t>(480).raw(payload.b);
      return p.b;
    };
    put(out / "event_packet/evt3", packet(0, B{}.le<std::uint16_t>(0x8003)
                                                 .le<std::uint16_t>(0x6007)
                                                 .le<std::uint16_t>(0x0014)
                                                 .le<std::uint16_t>(0x280A)
                                                 .le<std::uint16_t>(0x3064)
                                                 .le<std::uint16_t>(0x4003)
                                                 .le<std::uint16_t>(0x5001)
                                                 .le<std::uint16_t>(0xA201)));
    put(out / "event_packet/libcaer", packet(1, B{}.le<std::uint32_t>(1u | 2u | (20u << 2) | (10u << 17))
                                                    .le<std::int32_t>(5)
                                                    .le<std::uint32_t>(1u)
                                                    .le<std::int32_t>(2)));
    put(out / "event_packet/libcaer_cmp", packet(2, B{}.le<std::uint16_t>(0x0001)
                                                        .le<std::uint16_t>(0x1005)
                                                        .le<std::uint16_t>(0x200A)
                                                        .le<std::uint16_t>(0x3814)
                                                        .le<std::uint16_t>(0x401E)
                                                        .le<std::uint16_t>(0x5005)));
    put(out / "event_packet/mono",
        packet(3, B{}.le<std::uint64_t>(3000ull | (7ull << 32) | (8ull << 48) | (1ull << 63))));
    put(out / "event_packet/trigger", packet(4, B{}.le<std::uint64_t>(1000ull | (3ull << 48) | (1ull << 63))));
  }
  return 0;
}
