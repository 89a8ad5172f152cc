// HDF5 (through libhdf5) and Prophesee DAT: files built independently of horizon's writer —
// DAT bytes from the format's definition, HDF5 files with libhdf5's own API in the layouts
// other tools write (DSEC-style events/{x,y,t,p} with uint32 t and t_offset, float-second
// xs/ys/ts/ps, Prophesee's CD/events compound, an ECF-filtered one that must be refused) —
// and horizon's HDF5 writer round-tripping events, IMU samples and triggers.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>

#include "horizon/error.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "horizon/io/writer.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;

// ---- DAT

TEST(Dat, version_2_and_1_records_as_the_format_defines_them) {
  const auto d = temp_dir();
  Bytes v2;
  v2.str("% Data file containing CD events\n% Date 2020-09-14 14:18:29\n% Version 2\n% Width 640\n% Height 480\n");
  v2.le<std::uint8_t>(12).le<std::uint8_t>(8);
  v2.le<std::uint32_t>(100).le<std::uint32_t>(5u | (7u << 14) | (1u << 28));
  v2.le<std::uint32_t>(101).le<std::uint32_t>(639u | (479u << 14));
  v2.le<std::uint32_t>(5).le<std::uint32_t>(1u | (1u << 14));  // 96 µs back: not a wrap, counted
  write_file(d / "v2.dat", v2.b);
  EXPECT_EQ(io::detect_format(d / "v2.dat"), io::Format::kDat);
  auto r = io::open_reader(d / "v2.dat");
  EXPECT_EQ(r->info().geometry.width, 640);
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 3u);
  EXPECT_EQ(a.events[0], (Event{100, 5, 7, 1}));
  EXPECT_EQ(a.events[1], (Event{101, 639, 479, 0}));
  EXPECT_EQ(r->violations().at("non_monotonic_time"), 1u);
  Bytes v1;
  v1.str("% Data file containing Event2D\n% Version 1\n").le<std::uint8_t>(0).le<std::uint8_t>(8);
  v1.le<std::uint32_t>(0xFFFFFFF0u).le<std::uint32_t>(3u | (4u << 9) | (1u << 17));
  v1.le<std::uint32_t>(0x10u).le<std::uint32_t>(303u | (239u << 9));  // wraps: + 2^32
  write_file(d / "v1.dat", v1.b);
  auto r1 = io::open_reader(d / "v1.dat");
  const auto b = read_all(*r1);
  ASSERT_EQ(b.events.size(), 2u);
  EXPECT_EQ(b.events[0], (Event{0xFFFFFFF0ll, 3, 4, 1}));
  EXPECT_EQ(b.events[1], (Event{(std::int64_t{1} << 32) + 0x10, 303, 239, 0}));
}

TEST(Dat, cut_header_trigger_files_and_trailing_bytes_are_errors) {
  const auto d = temp_dir();
  write_file(d / "cut.dat", std::string("% Data file containing CD events\n% Vers"));
  EXPECT_THROW(io::open_reader(d / "cut.dat", {io::Format::kDat}), std::runtime_error);
  write_file(d / "trig.dat", Bytes{}.str("% Version 2\n").le<std::uint8_t>(14).le<std::uint8_t>(8).b);
  EXPECT_THROW(io::open_reader(d / "trig.dat"), std::runtime_error);
  Bytes t;
  t.str("% Version 2\n")
      .le<std::uint8_t>(12)
      .le<std::uint8_t>(8)
      .le<std::uint32_t>(1)
      .le<std::uint32_t>(1)
      .le<std::uint16_t>(0);
  write_file(d / "tail.dat", t.b);
  auto r = io::open_reader(d / "tail.dat");
  const auto s = io::summarize(*r);
  EXPECT_EQ(s.events, 1u);
  EXPECT_FALSE(s.complete);
  ASSERT_EQ(r->errors().size(), 1u);
}

// Fuzz finding (fuzz_dat): a header line ending right after "Data file containing" made the
// reader take a substring past the line's end (std::out_of_range escaped from open_reader).
TEST(Dat, header_line_ending_at_data_file_containing_is_read) {
  const auto d = temp_dir();
  for (const char* line : {"% Data file containing\n", "% x Data file containing\n", "% Data file containing   \n"}) {
    Bytes b;
    b.str(line).str("% Version 2\n").le<std::uint8_t>(12).le<std::uint8_t>(8);
    b.le<std::uint32_t>(7).le<std::uint32_t>(3u | (4u << 14) | (1u << 28));
    write_file(d / "c.dat", b.b);
    auto r = io::open_reader(d / "c.dat");
    EXPECT_EQ(r->info().attributes.at("contents"), "");
    const auto a = read_all(*r);
    ASSERT_EQ(a.events.size(), 1u);
    EXPECT_EQ(a.events[0], (Event{7, 3, 4, 1}));
  }
  Bytes b;
  b.str("% Data file containing CD events\n% Version 2\n").le<std::uint8_t>(12).le<std::uint8_t>(8);
  write_file(d / "e.dat", b.b);
  EXPECT_EQ(io::open_reader(d / "e.dat")->info().attributes.at("contents"), "CD events");
}

// ---- HDF5 built with libhdf5

template <class T>
void dataset(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, const std::vector<T>& v, hsize_t cols = 1) {
  const hsize_t dims[2] = {v.size() / cols, cols};
  const hid_t sp = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  const hid_t ds = H5Dcreate2(loc, name, file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(ds);
  H5Sclose(sp);
}

/// A DSEC-style file: events/{x,y,t,p} (uint16, uint16, t's type, uint8) and the scalar
/// /t_offset [µs].
template <class T>
void dsec_file(const std::filesystem::path& path, const std::vector<std::uint16_t>& x,
               const std::vector<std::uint16_t>& y, hid_t t_file_type, hid_t t_mem_type, const std::vector<T>& t,
               const std::vector<std::uint8_t>& p, std::int64_t off) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "events", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  dataset<std::uint16_t>(g, "x", H5T_STD_U16LE, H5T_NATIVE_UINT16, x);
  dataset<std::uint16_t>(g, "y", H5T_STD_U16LE, H5T_NATIVE_UINT16, y);
  dataset<T>(g, "t", t_file_type, t_mem_type, t);
  dataset<std::uint8_t>(g, "p", H5T_STD_U8LE, H5T_NATIVE_UINT8, p);
  const hid_t sc = H5Screate(H5S_SCALAR);
  const hid_t ds = H5Dcreate2(f, "t_offset", H5T_STD_I64LE, sc, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &off);
  H5Dclose(ds);
  H5Sclose(sc);
  H5Gclose(g);
  H5Fclose(f);
}

TEST(Hdf5, dsec_layout_with_uint32_time_and_t_offset) {
  const auto d = temp_dir();
  const auto p = d / "dsec.h5";
  const std::int64_t off = 1'600'000'000'000'000;
  dsec_file<std::uint32_t>(p, {1, 639, 5}, {2, 479, 6}, H5T_STD_U32LE, H5T_NATIVE_UINT32, {0, 10, 4000000000u},
                           {1, 0, 1}, off);
  EXPECT_EQ(io::detect_format(p), io::Format::kHdf5);
  auto r = io::open_reader(p);
  EXPECT_EQ(r->info().geometry.width, 640);  // from the largest x and y (no size attributes)
  EXPECT_EQ(r->info().geometry.height, 480);
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 3u);
  EXPECT_EQ(a.events[0], (Event{off, 1, 2, 1}));
  EXPECT_EQ(a.events[1], (Event{off + 10, 639, 479, 0}));
  EXPECT_EQ(a.events[2], (Event{off + 4000000000ll, 5, 6, 1}));
}

// Fuzz finding (fuzz_hdf5): t + t_offset past the 64-bit range was a signed overflow. Such a
// row is counted and dropped; the others are read.
TEST(Hdf5, a_time_plus_t_offset_beyond_64_bits_is_counted_not_overflowed) {
  const auto d = temp_dir();
  const auto p = d / "far.h5";
  const std::int64_t off = 1000;
  dsec_file<std::int64_t>(p, {1, 2, 3}, {4, 5, 6}, H5T_STD_I64LE, H5T_NATIVE_INT64, {5, INT64_MAX - 10, 7}, {1, 0, 1},
                          off);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  EXPECT_EQ(r->violations().at("time_out_of_range"), 1u);
  ASSERT_FALSE(a.events.empty());
  EXPECT_EQ(a.events[0], (Event{off + 5, 1, 4, 1}));
  for (const auto& e : a.events) EXPECT_NE(e.x, 2);  // the row past the range is not delivered
}

// Fuzz finding (fuzz_hdf5, a timeout): a dataset declaring chunks of 1.2 GB made libhdf5 fill a
// whole chunk for each read. Chunks above 256 MiB are refused when the file is opened.
TEST(Hdf5, chunks_larger_than_256_mib_are_refused_naming_the_dataset) {
  const auto d = temp_dir();
  const auto p = d / "huge_chunks.h5";
  dsec_file<std::int64_t>(p, {1, 2}, {3, 4}, H5T_STD_I64LE, H5T_NATIVE_INT64, {5, 6}, {1, 0}, 0);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "triggers", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[1] = {2}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {40'000'000};  // 320 MB of int64
  const hid_t sp = H5Screate_simple(1, dims, maxdims);
  const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(pl, 1, chunk);
  for (const char* name : {"t", "channel", "edge"}) {
    const hid_t ds = H5Dcreate2(g, name, H5T_STD_I64LE, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
    H5Dclose(ds);
  }
  H5Pclose(pl);
  H5Sclose(sp);
  H5Gclose(g);
  H5Fclose(f);
  try {
    auto r = io::open_reader(p);
    FAIL() << "a 320 MB chunk was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("256 MiB"), std::string::npos) << what;
    EXPECT_NE(what.find("/triggers/t has chunks of 320000000 bytes"), std::string::npos) << what;
  }
}

// Fuzz findings inside libhdf5 1.10 itself (its reproducers are in the fuzz corpus): a damaged
// chunk layout makes H5Dopen2 divide by zero, a damaged object header makes H5Gopen2 read through a
// null pointer. The reader decodes in a helper process, so each file is refused naming the signal
// and the step, and this process goes on reading HDF5 files (the reader used to die, or to refuse
// every later file).
TEST(Hdf5, files_that_crash_libhdf5_are_refused_and_the_next_file_reads) {
  const std::filesystem::path corpus = HORIZON_SOURCE_DIR "/tests/fuzz/corpus/hdf5";
  const std::pair<const char*, const char*> crashes[] = {
      {"finding-libhdf5-chunk-division-by-zero", "crashed on it (SIGFPE, signal 8) while opening dataset triggers/t"},
      {"finding-libhdf5-segv-in-h5gopen2", "crashed on it (SIGSEGV, signal 11) while opening group events"}};
  const auto d = temp_dir();
  dsec_file<std::int64_t>(d / "good.h5", {1, 2}, {3, 4}, H5T_STD_I64LE, H5T_NATIVE_INT64, {5, 6}, {1, 0}, 0);
  for (int round = 0; round < 2; ++round) {
    for (const auto& [file, says] : crashes) {
      try {
        auto r = io::open_reader(corpus / file);
        FAIL() << file << " was accepted";
      } catch (const horizon::InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(std::string(file) + ": at byte 0: expected a file libhdf5 can decode: libhdf5 " + says),
                  std::string::npos)
            << what;
      }
      auto r = io::open_reader(d / "good.h5");
      const auto good = read_all(*r);
      EXPECT_EQ(good.events.size(), 2U);
      EXPECT_EQ(good.last, io::ReadStatus::kEnd);
    }
  }
}

TEST(Hdf5, float_seconds_xs_ys_ts_ps_at_the_root_with_polarity_minus_one) {
  const auto d = temp_dir();
  const auto p = d / "f.h5";
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  dataset<std::int16_t>(f, "xs", H5T_STD_I16LE, H5T_NATIVE_INT16, {3, 4});
  dataset<std::int16_t>(f, "ys", H5T_STD_I16LE, H5T_NATIVE_INT16, {5, 6});
  dataset<double>(f, "ts", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {0.5, 1.25});
  dataset<std::int8_t>(f, "ps", H5T_STD_I8LE, H5T_NATIVE_INT8, {-1, 1});
  H5Fclose(f);
  auto r = io::open_reader(p);
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0], (Event{500000, 3, 5, 0}));
  EXPECT_EQ(a.events[1], (Event{1250000, 4, 6, 1}));
}

struct Cd {
  std::uint16_t x, y;
  std::int16_t p;
  std::int64_t t;
};

hid_t cd_type() {
  const hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(Cd));
  H5Tinsert(t, "x", HOFFSET(Cd, x), H5T_NATIVE_UINT16);
  H5Tinsert(t, "y", HOFFSET(Cd, y), H5T_NATIVE_UINT16);
  H5Tinsert(t, "p", HOFFSET(Cd, p), H5T_NATIVE_INT16);
  H5Tinsert(t, "t", HOFFSET(Cd, t), H5T_NATIVE_INT64);
  return t;
}

void write_cd(const fs::path& p, bool ecf) {
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "CD", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const std::vector<Cd> ev = {{10, 20, 1, 1000}, {11, 21, 0, 1001}};
  const hsize_t dims[1] = {ev.size()}, chunk[1] = {2};
  const hid_t sp = H5Screate_simple(1, dims, nullptr);
  const hid_t pl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(pl, 1, chunk);
  if (ecf) H5Pset_filter(pl, 36559, H5Z_FLAG_OPTIONAL, 0, nullptr);  // not registered: stored as if unfiltered
  const hid_t t = cd_type();
  const hid_t ds = H5Dcreate2(g, "events", t, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
  H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, ev.data());
  H5Dclose(ds);
  H5Tclose(t);
  H5Pclose(pl);
  H5Sclose(sp);
  H5Gclose(g);
  H5Fclose(f);
}

TEST(Hdf5, prophesee_cd_events_and_a_clear_refusal_of_ecf) {
  const auto d = temp_dir();
  write_cd(d / "cd.hdf5", false);
  auto r = io::open_reader(d / "cd.hdf5");
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0], (Event{1000, 10, 20, 1}));
  EXPECT_EQ(a.events[1], (Event{1001, 11, 21, 0}));
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  write_cd(d / "ecf.hdf5", true);
  try {
    io::open_reader(d / "ecf.hdf5");
    ADD_FAILURE() << "an ECF-filtered dataset must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ECF"), std::string::npos) << e.what();
  }
}

TEST(Hdf5, not_an_event_layout_is_a_clear_error) {
  const auto d = temp_dir();
  const hid_t f = H5Fcreate((d / "other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  dataset<float>(f, "image", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {1, 2, 3});
  H5Fclose(f);
  EXPECT_THROW(io::open_reader(d / "other.h5"), std::runtime_error);
  write_file(d / "garbage.h5", std::string("\x89HDF\r\n\x1a\n garbage", 17));
  EXPECT_THROW(io::open_reader(d / "garbage.h5"), std::runtime_error);
}

TEST(Hdf5Writer, round_trips_events_imu_and_triggers_in_small_batches) {
  const auto d = temp_dir();
  const auto ev = random_events(200'000, 346, 260, 42, 1'700'000'000'000'000);
  std::vector<io::ImuSample> imu;
  std::vector<io::TriggerEvent> tr;
  for (std::size_t i = 0; i < ev.size(); i += 97) {
    io::ImuSample s;
    s.t_us = ev[i].t_us;
    s.accel_g = {0.1f * static_cast<float>(i % 7), -1.0f, 0.03f};
    s.gyro_dps = {1.5f, static_cast<float>(i % 11), -2.25f};
    s.temperature_c = i % 2 ? 31.5f : NAN;
    imu.push_back(s);
  }
  for (std::size_t i = 0; i < ev.size(); i += 5003)
    tr.push_back({ev[i].t_us, static_cast<std::uint8_t>(i % 5), static_cast<std::uint8_t>(i & 1)});
  for (const char* codec : {"none", "gzip"}) {
    const auto p = d / (std::string(codec) + ".h5");
    io::WriterOptions o;
    o.geometry = {346, 260};
    o.codec = codec;
    o.camera = "DAVIS346";
    auto w = io::open_writer(io::OutputFormat::kHdf5, p, o);
    w->write(ev, imu, tr, horizon::events::kUnknownHostTime);
    w->close();
    io::ReaderOptions ro;
    ro.batch_events = 30000;
    auto r = io::open_reader(p, ro);
    EXPECT_EQ(r->info().geometry.width, 346);
    EXPECT_EQ(r->info().camera, "DAVIS346");
    const auto a = read_all(*r);
    EXPECT_EQ(a.last, io::ReadStatus::kEnd);
    ASSERT_EQ(a.events.size(), ev.size());
    EXPECT_TRUE(a.events == ev);
    ASSERT_EQ(a.imu.size(), imu.size());
    for (std::size_t i = 0; i < imu.size(); ++i) {
      EXPECT_EQ(a.imu[i].t_us, imu[i].t_us);
      EXPECT_EQ(a.imu[i].accel_g, imu[i].accel_g);
      EXPECT_EQ(a.imu[i].gyro_dps, imu[i].gyro_dps);
      EXPECT_EQ(std::isnan(a.imu[i].temperature_c), std::isnan(imu[i].temperature_c));
    }
    EXPECT_TRUE(a.triggers == tr);
    // IMU samples arrive with the events of their time, not all at once.
    auto r2 = io::open_reader(p, ro);
    io::Batch b;
    ASSERT_EQ(r2->next(b), io::ReadStatus::kOk);
    ASSERT_FALSE(b.imu.empty());
    EXPECT_LE(b.imu.back().t_us, b.events.back().t_us);
    EXPECT_LT(b.imu.size(), imu.size());
  }
}

}  // namespace
