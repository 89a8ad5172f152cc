// Every writer × every writer: A → B → A is exact for what both formats hold.
//
// For each ordered pair of outputs (every format horizon writes, in each of its encodings and
// codecs), the recording is reduced to what A and B can both hold (IMU samples only if both
// have them, temperatures only if both have them, triggers only if both, trigger channels only
// if both). A's own image of it, read(write_A(r)), must equal r in everything A holds, and
// read(write_A(read(write_B(read(write_A(r)))))) must equal that image exactly: events, IMU
// samples and triggers. No writer may report a drop beyond the one documented representation
// change (an absent temperature in AEDAT 2.0, a temperature sensor_msgs/Imu cannot carry).
// Two recordings: 128×128 at device time from 1 ms (every output holds it), and 346×260 at Unix
// time (every output except the DVS128 layout, the 24-bit evt3 clock and captures, see below).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/writer.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;
using io::OutputFormat;

struct Out {
  const char* name;
  OutputFormat format;
  const char* ext;
  const char* layout;
  const char* codec;
  bool imu, temperature, triggers, channels;
  /// In the Unix-time pass. A capture holds them exactly too, but as the DAVIS device clock counted
  /// from 0: one timestamp-wrap word per 2^31 µs, ~800,000 before the first event of 2023 — 4 s of
  /// CPU for the pairs with it, so captures are checked at device time only.
  bool unix_time;
};

// clang-format off
const Out kOutputs[] = {
    {"aedat2_davis",      OutputFormat::kAedat2,        ".aedat",  "davis",   "",     true,  true,  true,  false, true},
    {"aedat2_dvs128",     OutputFormat::kAedat2,        ".aedat",  "dvs128",  "",     false, false, true,  false, false},
    {"aedat4_lz4",        OutputFormat::kAedat4,        ".aedat4", "",        "lz4",  true,  true,  true,  false, true},
    {"aedat4_zstd",       OutputFormat::kAedat4,        ".aedat4", "",        "zstd", true,  true,  true,  false, true},
    {"aedat4_none",       OutputFormat::kAedat4,        ".aedat4", "",        "none", true,  true,  true,  false, true},
    {"text",              OutputFormat::kText,          ".txt",    "",        "",     false, false, false, false, true},
    {"capture",           OutputFormat::kCapture,       ".hcap",   "",        "",     false, false, false, false, false},
    {"hdf5",              OutputFormat::kHdf5,          ".h5",     "",        "",     true,  true,  true,  true,  true},
    {"hdf5_gzip",         OutputFormat::kHdf5,          ".h5",     "",        "gzip", true,  true,  true,  true,  true},
    {"db3_libcaer",       OutputFormat::kRosBag2Sqlite, ".db3",    "libcaer", "",     true,  false, true,  true,  true},
    {"db3_evt3",          OutputFormat::kRosBag2Sqlite, ".db3",    "evt3",    "",     true,  false, true,  true,  false},
    {"mcap_libcaer_zstd", OutputFormat::kRosBag2Mcap,   ".mcap",   "libcaer", "zstd", true,  false, true,  true,  true},
    {"mcap_libcaer_lz4",  OutputFormat::kRosBag2Mcap,   ".mcap",   "libcaer", "lz4",  true,  false, true,  true,  true},
    {"mcap_libcaer_none", OutputFormat::kRosBag2Mcap,   ".mcap",   "libcaer", "none", true,  false, true,  true,  true},
    {"mcap_evt3",         OutputFormat::kRosBag2Mcap,   ".mcap",   "evt3",    "zstd", true,  false, true,  true,  false},
};
// clang-format on

using Rec = Recording;

Rec recording(int w, int h, std::int64_t t0, std::uint64_t seed) {
  Rec r;
  r.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
  r.events = random_events(3000, w, h, seed, t0);
  r.imu = grid_imu(r.events.front().t_us + 3, r.events.back().t_us, 997, seed + 1);
  int i = 0;
  for (std::int64_t t = r.events.front().t_us + 13; t < r.events.back().t_us; t += 1321, ++i)
    r.triggers.push_back({t, static_cast<std::uint8_t>(i % 3), static_cast<std::uint8_t>((i / 3) & 1)});
  return r;
}

Rec common(Rec r, const Out& a, const Out& b) {
  if (!(a.imu && b.imu)) r.imu.clear();
  if (!(a.temperature && b.temperature))
    for (auto& s : r.imu) s.temperature_c = NAN;
  if (!(a.triggers && b.triggers)) r.triggers.clear();
  if (!(a.channels && b.channels))
    for (auto& t : r.triggers) t.channel = 0;
  return r;
}

// The representation changes a writer may report for data the pair holds in common.
const std::set<std::string> kAllowedDrops = {"imu_temperature"};

void write_rec(const Rec& r, const Out& o, const fs::path& p) {
  fs::remove(p);
  io::WriterOptions wo;
  wo.geometry = r.geometry;
  wo.layout = o.layout;
  wo.codec = o.codec;
  auto w = io::open_writer(o.format, p, wo);
  write_batches(*w, r, 700);
  for (const auto& [what, n] : w->dropped())
    EXPECT_TRUE(kAllowedDrops.count(what)) << o.name << " dropped " << n << " " << what;
}

Rec read_rec(const fs::path& p) {
  auto r = io::open_reader(p);
  Rec out = read_recording(*r);
  EXPECT_FALSE(r->skipped_event_data()) << p;
  return out;
}

bool same_temperature(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// `got` against `want`; temperatures only when `temperature`.
void expect_same(const Rec& want, const Rec& got, bool temperature, const std::string& what) {
  EXPECT_EQ(got.geometry.width, want.geometry.width) << what;
  EXPECT_EQ(got.geometry.height, want.geometry.height) << what;
  ASSERT_EQ(got.events.size(), want.events.size()) << what;
  for (std::size_t i = 0; i < got.events.size(); ++i)
    ASSERT_EQ(got.events[i], want.events[i]) << what << " event " << i;
  ASSERT_EQ(got.imu.size(), want.imu.size()) << what;
  for (std::size_t i = 0; i < got.imu.size(); ++i) {
    const auto &a = got.imu[i], &b = want.imu[i];
    ASSERT_TRUE(a.t_us == b.t_us && a.accel_g == b.accel_g && a.gyro_dps == b.gyro_dps &&
                (!temperature || same_temperature(a.temperature_c, b.temperature_c)))
        << what << " imu " << i << " t " << a.t_us << " vs " << b.t_us;
  }
  ASSERT_EQ(got.triggers.size(), want.triggers.size()) << what;
  for (std::size_t i = 0; i < got.triggers.size(); ++i)
    ASSERT_EQ(got.triggers[i], want.triggers[i]) << what << " trigger " << i;
}

void run_pairs(const Rec& base, bool unix_time) {
  const auto d = temp_dir();
  int pairs = 0;
  for (const auto& a : kOutputs) {
    if (unix_time && !a.unix_time) continue;
    for (const auto& b : kOutputs) {
      if (unix_time && !b.unix_time) continue;
      const std::string what = std::string(a.name) + " -> " + b.name + " -> " + a.name;
      SCOPED_TRACE(what);
      const auto r = common(base, a, b);
      const auto pa = d / (std::string("a_") + a.name + a.ext), pb = d / (std::string("b_") + b.name + b.ext),
                 pa2 = d / (std::string("a2_") + a.name + a.ext);
      write_rec(r, a, pa);
      const auto image = read_rec(pa);
      expect_same(r, image, a.temperature && b.temperature, what + " (A's image)");
      write_rec(image, b, pb);
      write_rec(read_rec(pb), a, pa2);
      expect_same(image, read_rec(pa2), true, what);
      ++pairs;
    }
  }
  const std::size_t n = unix_time ? 11 : std::size(kOutputs);
  EXPECT_EQ(static_cast<std::size_t>(pairs), n * n);
}

TEST(FormatPairs, every_writer_pair_round_trips_at_device_time) { run_pairs(recording(128, 128, 1000, 21), false); }

TEST(FormatPairs, every_writer_pair_round_trips_at_unix_time) {
  run_pairs(recording(346, 260, 1'700'000'000'000'000, 22), true);
}

}  // namespace
