// Writers: every output format round-trips events, IMU samples and triggers exactly where it
// can hold them and reports what it drops where it cannot; A → B → A chains; the never-lose-data
// output helper; AEDAT 2.0 header truth (cut headers, layout inference).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/safe_output.hpp"
#include "horizon/io/summary.hpp"
#include "horizon/io/writer.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;
using io::OutputFormat;

using Rec = Recording;

Rec synthetic(int w, int h, std::size_t n, std::uint64_t seed, std::int64_t t0) {
  Rec r;
  r.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
  r.events = random_events(n, w, h, seed, t0);
  r.imu = grid_imu(r.events.front().t_us, r.events.back().t_us, 997, seed + 1);
  for (std::int64_t t = r.events.front().t_us + 13; t < r.events.back().t_us; t += 4321)
    r.triggers.push_back({t, 0, static_cast<std::uint8_t>((t / 4321) & 1)});
  return r;
}

void write_rec(const Rec& r, OutputFormat f, const fs::path& p, const std::string& layout = {},
               std::size_t batch = 5000) {
  io::WriterOptions o;
  o.geometry = r.geometry;
  o.camera = "DAVIS240C";
  o.layout = layout;
  write_batches(*io::open_writer(f, p, o), r, batch);
}

Rec read_rec(const fs::path& p) { return read_recording(*io::open_reader(p)); }

bool same_imu(const io::ImuSample& a, const io::ImuSample& b) {
  return a.t_us == b.t_us && a.accel_g == b.accel_g && a.gyro_dps == b.gyro_dps &&
         (a.temperature_c == b.temperature_c || (std::isnan(a.temperature_c) && std::isnan(b.temperature_c)));
}

void expect_same(const Rec& a, const Rec& b, bool imu = true, bool triggers = true) {
  EXPECT_EQ(a.geometry.width, b.geometry.width);
  EXPECT_EQ(a.geometry.height, b.geometry.height);
  ASSERT_EQ(a.events.size(), b.events.size());
  EXPECT_TRUE(a.events == b.events);
  if (imu) {
    ASSERT_EQ(a.imu.size(), b.imu.size());
    for (std::size_t i = 0; i < a.imu.size(); ++i) ASSERT_TRUE(same_imu(a.imu[i], b.imu[i])) << "imu " << i;
  }
  if (triggers) {
    ASSERT_EQ(a.triggers.size(), b.triggers.size());
    EXPECT_TRUE(a.triggers == b.triggers);
  }
}

// ---------------------------------------------------------------- AEDAT 2.0

TEST(Aedat2Writer, davis_layout_round_trips_events_imu_and_triggers) {
  const auto d = temp_dir();
  for (auto [w, h] : {std::pair{240, 180}, std::pair{346, 260}, std::pair{640, 480}, std::pair{300, 200}}) {
    // t0 past 2^32 µs: the horizon_time_offset_us header line keeps 64-bit times exact.
    const auto r = synthetic(w, h, 20000, 5, (std::int64_t{1} << 33) + 17);
    const auto p = d / ("davis" + std::to_string(w) + ".aedat");
    write_rec(r, OutputFormat::kAedat2, p);
    EXPECT_EQ(io::detect_format(p), io::Format::kAedat2);
    expect_same(r, read_rec(p));
  }
}

TEST(Aedat2Writer, dvs128_layout_round_trips_events_and_triggers_and_reports_dropped_imu) {
  const auto d = temp_dir();
  const auto r = synthetic(128, 128, 20000, 6, 1000);
  const auto p = d / "dvs.aedat";
  io::WriterOptions o;
  o.geometry = r.geometry;
  auto w = io::open_writer(OutputFormat::kAedat2, p, o);  // 128x128 → DVS128 layout by default
  w->write(r.events, r.imu, r.triggers, horizon::events::kUnknownHostTime);
  w->close();
  ASSERT_EQ(w->dropped().count("imu_samples"), 1u);
  EXPECT_EQ(w->dropped().at("imu_samples"), r.imu.size());
  auto back = read_rec(p);
  expect_same(r, back, false, true);
  EXPECT_TRUE(back.imu.empty());
  auto rd = io::open_reader(p);
  EXPECT_EQ(rd->info().attributes.at("layout"), "dvs128");
}

TEST(Aedat2Writer, refuses_sizes_the_layout_cannot_address) {
  const auto d = temp_dir();
  io::WriterOptions o;
  o.geometry = {1280, 720};
  EXPECT_THROW(io::open_writer(OutputFormat::kAedat2, d / "big.aedat", o), std::runtime_error);
  o.geometry = {240, 180};
  o.layout = "dvs128";
  EXPECT_THROW(io::open_writer(OutputFormat::kAedat2, d / "dvs.aedat", o), std::runtime_error);
}

// Hand-built per jAER's layouts (not by horizon's writer): a DVS128 event at (x=5, y=9) ON
// is address ((127-9) << 8) | ((127-5) << 1) | 0; a DAVIS240 event at (x=5, y=9) OFF is
// ((179-9) << 22) | ((239-5) << 12); a DAVIS external event has bit 10 set.
TEST(Aedat2Reader, hand_built_records_of_both_layouts) {
  const auto d = temp_dir();
  Bytes dvs;
  dvs.str("#!AER-DAT2.0\r\n# AEChip: ch.unizh.ini.jaer.chip.retina.DVS128\r\n");
  dvs.be<std::uint32_t>((118u << 8) | (122u << 1)).be<std::uint32_t>(100);
  dvs.be<std::uint32_t>((118u << 8) | (122u << 1) | 1u).be<std::uint32_t>(101);
  dvs.be<std::uint32_t>(0x8000u).be<std::uint32_t>(102);
  write_file(d / "dvs.aedat", dvs.b);
  auto a = read_rec(d / "dvs.aedat");
  ASSERT_EQ(a.events.size(), 2u);
  EXPECT_EQ(a.events[0], (Event{100, 5, 9, 1}));
  EXPECT_EQ(a.events[1], (Event{101, 5, 9, 0}));
  ASSERT_EQ(a.triggers.size(), 1u);
  EXPECT_EQ(a.triggers[0].t_us, 102);
  Bytes davis;
  davis.str("#!AER-DAT2.0\r\n# AEChip: eu.seebetter.ini.chips.davis.DAVIS240C\r\n");
  davis.be<std::uint32_t>((170u << 22) | (234u << 12)).be<std::uint32_t>(7);
  davis.be<std::uint32_t>(0x400u).be<std::uint32_t>(8);
  write_file(d / "davis.aedat", davis.b);
  auto b = read_rec(d / "davis.aedat");
  ASSERT_EQ(b.events.size(), 1u);
  EXPECT_EQ(b.events[0], (Event{7, 5, 9, 0}));
  ASSERT_EQ(b.triggers.size(), 1u);
  EXPECT_EQ(b.triggers[0], (io::TriggerEvent{8, 0, 1}));
}

TEST(Aedat2Reader, header_cut_short_is_an_error) {
  const auto d = temp_dir();
  const std::string head =
      "#!AER-DAT2.0\r\n# This is a raw AE data file\r\n# AEChip: eu.seebetter.ini.chips.davis.DAVIS240C\r\n";
  // Cut inside a line, and cut at a line end with neither an end line nor data.
  for (std::size_t cut : {head.size() - 10, head.size()}) {
    write_file(d / "cut.aedat", head.substr(0, cut));
    EXPECT_THROW(io::open_reader(d / "cut.aedat"), std::runtime_error) << cut;
  }
  // A complete header-only file (with its end line) is an empty recording, not an error.
  write_file(d / "empty.aedat", head + "#End Of ASCII Header\r\n");
  auto r = io::open_reader(d / "empty.aedat");
  const auto s = io::summarize(*r);
  EXPECT_EQ(s.events, 0u);
  EXPECT_TRUE(s.complete);
}

TEST(Aedat2Reader, layout_is_inferred_without_a_chip_line) {
  const auto d = temp_dir();
  // DVS128 addresses only (< 2^16): inferred DVS128, not decoded as DAVIS at y = 0.
  Bytes dvs;
  dvs.str("#!AER-DAT2.0\r\n# no chip line here\r\n");
  for (int i = 0; i < 100; ++i)
    dvs.be<std::uint32_t>((static_cast<std::uint32_t>(127 - i % 128) << 8) | (static_cast<std::uint32_t>(i % 128) << 1))
        .be<std::uint32_t>(static_cast<std::uint32_t>(10 + i));
  write_file(d / "dvs.aedat", dvs.b);
  auto r = io::open_reader(d / "dvs.aedat");
  EXPECT_EQ(r->info().attributes.at("layout"), "dvs128");
  EXPECT_EQ(r->info().attributes.at("layout_inferred"), "true");
  EXPECT_EQ(r->info().geometry.width, 128);
  ASSERT_FALSE(r->warnings().empty());
  const auto a = read_all(*r);
  ASSERT_EQ(a.events.size(), 100u);
  EXPECT_EQ(a.events[3].y, 3);
  EXPECT_EQ(a.events[3].x, 124);
  // DAVIS addresses (x, y in bits 12..30): inferred DAVIS.
  Bytes davis;
  davis.str("#!AER-DAT2.0\r\n# no chip line here\r\n");
  davis.be<std::uint32_t>((100u << 22) | (50u << 12)).be<std::uint32_t>(1);
  write_file(d / "davis.aedat", davis.b);
  auto r2 = io::open_reader(d / "davis.aedat");
  EXPECT_EQ(r2->info().attributes.at("layout"), "davis");
  EXPECT_EQ(r2->info().attributes.at("layout_inferred"), "true");
}

// ---------------------------------------------------------------- AEDAT 4.0, text, capture

TEST(Aedat4Writer, keeps_imu_and_triggers_for_every_codec) {
  const auto d = temp_dir();
  const auto r = synthetic(346, 260, 30000, 7, 1'700'000'000'000'000);
  for (const char* codec : {"lz4", "zstd", "none"}) {
    const auto p = d / (std::string(codec) + ".aedat4");
    io::WriterOptions o;
    o.geometry = r.geometry;
    o.codec = codec;
    auto w = io::open_writer(OutputFormat::kAedat4, p, o);
    w->write(r.events, r.imu, r.triggers, horizon::events::kUnknownHostTime);
    w->close();
    EXPECT_TRUE(w->dropped().empty());
    expect_same(r, read_rec(p));
  }
}

TEST(TextWriter, keeps_events_and_reports_dropped_imu_and_triggers) {
  const auto d = temp_dir();
  auto r = synthetic(240, 180, 5000, 8, 1000);
  r.events.front().t_us = -3;  // negative times keep their sign
  const auto p = d / "e.txt";
  io::WriterOptions o;
  o.geometry = r.geometry;
  auto w = io::open_writer(OutputFormat::kText, p, o);
  w->write(r.events, r.imu, r.triggers, horizon::events::kUnknownHostTime);
  w->close();
  EXPECT_EQ(w->dropped().at("imu_samples"), r.imu.size());
  EXPECT_EQ(w->dropped().at("triggers"), r.triggers.size());
  auto rd = io::open_reader(p);
  const auto a = read_all(*rd);
  ASSERT_EQ(a.events.size(), r.events.size());
  EXPECT_TRUE(a.events == r.events);
}

// r written as A, read and written as B, read and written as A again: exactly r, for every
// ordered pair of the formats.
void expect_chains_exact(const Rec& r, const std::vector<std::pair<OutputFormat, std::string>>& formats) {
  const auto d = temp_dir();
  for (const auto& [fa, ea] : formats)
    for (const auto& [fb, eb] : formats) {
      const auto pa = d / ("a" + ea), pb = d / ("b" + eb), pa2 = d / ("a2" + ea);
      for (const auto& p : {pa, pb, pa2}) fs::remove(p);
      write_rec(r, fa, pa);
      write_rec(read_rec(pa), fb, pb);
      write_rec(read_rec(pb), fa, pa2);
      expect_same(r, read_rec(pa2));
    }
}

TEST(Writers, a_to_b_to_a_chains_are_exact) {
  const auto r = synthetic(240, 180, 20000, 9, 123456);
  const std::vector<std::pair<OutputFormat, std::string>> formats = {{OutputFormat::kAedat2, ".aedat"},
                                                                     {OutputFormat::kAedat4, ".aedat4"}};
  expect_chains_exact(r, formats);
}

// The formats that hold events, IMU samples without temperature and channel-0 triggers alike:
// AEDAT 4.0, HDF5 and ROS 2 bags (sqlite3 and MCAP, libcaer), every ordered pair A → B → A.
TEST(Writers, a_to_b_to_a_chains_with_ros_bags_and_hdf5_are_exact) {
  auto r = synthetic(346, 260, 20000, 10, 1'700'000'000'000'000);
  for (auto& s : r.imu) s.temperature_c = NAN;
  const std::vector<std::pair<OutputFormat, std::string>> formats = {{OutputFormat::kAedat4, ".aedat4"},
                                                                     {OutputFormat::kHdf5, ".h5"},
                                                                     {OutputFormat::kRosBag2Sqlite, ".db3"},
                                                                     {OutputFormat::kRosBag2Mcap, ".mcap"}};
  expect_chains_exact(r, formats);
}

TEST(OutputFormats, extensions_name_formats) {
  EXPECT_EQ(io::output_format_for_extension("x.aedat"), OutputFormat::kAedat2);
  EXPECT_EQ(io::output_format_for_extension("x.AEDAT4"), OutputFormat::kAedat4);
  EXPECT_EQ(io::output_format_for_extension("x.db3"), OutputFormat::kRosBag2Sqlite);
  EXPECT_EQ(io::output_format_for_extension("x.mcap"), OutputFormat::kRosBag2Mcap);
  EXPECT_EQ(io::output_format_for_extension("x.h5"), OutputFormat::kHdf5);
  EXPECT_FALSE(io::output_format_for_extension("x.bin").has_value());
}

// ---------------------------------------------------------------- never lose data

TEST(SafeOutput, refuses_inputs_under_any_spelling) {
  const auto d = temp_dir();
  const auto in = d / "in.aedat";
  write_file(in, std::string("precious"));
  fs::create_symlink(in, d / "link.aedat");
  fs::create_hard_link(in, d / "hard.aedat");
  const std::vector<fs::path> inputs{in};
  for (const fs::path& out :
       {in, d / "link.aedat", d / "hard.aedat", d / "." / "in.aedat", d / "sub" / ".." / "in.aedat"}) {
    std::error_code ec;
    fs::create_directories(d / "sub", ec);
    EXPECT_THROW(io::OutputFile(out, inputs, true), std::runtime_error) << out;
  }
  EXPECT_EQ(read_file(in).size(), 8u);
  // An input folder protects the files inside it.
  const std::vector<fs::path> dir_inputs{d};
  EXPECT_THROW(io::OutputFile(in, dir_inputs, true), std::runtime_error);
}

TEST(SafeOutput, existing_output_needs_force_and_is_replaced_only_on_commit) {
  const auto d = temp_dir();
  const auto out = d / "out.txt";
  write_file(out, std::string("old"));
  const std::vector<fs::path> none;
  EXPECT_THROW(io::OutputFile(out, none, false), std::runtime_error);
  {
    io::OutputFile f(out, none, true);
    write_file(f.temp_path(), std::string("new but unfinished"));
    EXPECT_EQ(f.temp_path().parent_path(), out.parent_path());
    // destroyed without commit: the old file stays, the temporary is gone
  }
  EXPECT_EQ(read_file(out).size(), 3u);
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path(), out);
  {
    io::OutputFile f(out, none, true);
    write_file(f.temp_path(), std::string("complete"));
    f.commit();
  }
  EXPECT_EQ(read_file(out).size(), 8u);
  struct stat st {};
  ASSERT_EQ(::stat(out.c_str(), &st), 0);
  EXPECT_NE(st.st_mode & 0044, 0u);  // not mkstemp's private 0600
}

}  // namespace
