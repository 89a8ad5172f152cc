// Readers tell the truth about a file cut short, for every format horizon reads.
//
// Each file is cut at many offsets. A container (AEDAT 4.0, MCAP, sqlite3 and ROS 1 bags, HDF5,
// captures) is only complete whole: every cut must be refused at open or end incomplete. A flat
// format (AEDAT 2.0, DAT, EVT 2.0 / 3.0) cut inside its header must be refused or incomplete
// too; cut inside its records it must be incomplete unless the cut falls between two records,
// where it is a shorter recording: then it is complete and yields a prefix of the whole file's
// events. Never a crash, never "complete" with nothing read from a file that holds data.
#include <gtest/gtest.h>

#include <stdexcept>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "horizon/io/writer.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;

struct Sample {
  std::string name;
  std::vector<std::byte> bytes;
  std::size_t header = 0;  ///< flat formats: bytes before the first record
  std::size_t record = 0;  ///< flat formats: record size; 0 = container
};

std::vector<Event> some_events(int w, int h, std::int64_t t0) { return random_events(300, w, h, 31, t0); }

std::vector<std::byte> written(io::OutputFormat f, const fs::path& p, const std::string& layout,
                               const std::string& codec, std::int64_t t0) {
  io::WriterOptions o;
  o.geometry = {240, 180};
  o.layout = layout;
  o.codec = codec;
  const auto ev = some_events(240, 180, t0);
  std::vector<io::ImuSample> imu(3);
  for (std::size_t i = 0; i < imu.size(); ++i) imu[i].t_us = ev[i * 100].t_us, imu[i].accel_g = {0.5f, -1, 0.25f};
  std::vector<io::TriggerEvent> tr = {{ev[50].t_us, 0, 1}};
  fs::remove(p);
  auto w = io::open_writer(f, p, o);
  w->write(ev, imu, tr, horizon::events::kUnknownHostTime);
  w->close();
  return read_file(p);
}

std::size_t after_percent_lines(const std::vector<std::byte>& b) {
  std::size_t at = 0;
  while (at < b.size() && b[at] == std::byte{'%'}) {
    while (at < b.size() && b[at] != std::byte{'\n'}) ++at;
    ++at;
  }
  return at;
}

std::vector<Sample> samples() {
  const auto d = temp_dir();
  std::vector<Sample> v;
  const std::int64_t unix_t0 = 1'700'000'000'000'000;
  v.push_back({"aedat4", written(io::OutputFormat::kAedat4, d / "a.aedat4", "", "lz4", unix_t0)});
  v.push_back({"mcap", written(io::OutputFormat::kRosBag2Mcap, d / "a.mcap", "libcaer", "zstd", unix_t0)});
  v.push_back({"mcap_evt3", written(io::OutputFormat::kRosBag2Mcap, d / "b.mcap", "evt3", "none", 5000)});
  v.push_back({"db3", written(io::OutputFormat::kRosBag2Sqlite, d / "a.db3", "libcaer", "", unix_t0)});
  v.push_back({"hdf5", written(io::OutputFormat::kHdf5, d / "a.h5", "", "", unix_t0)});
  v.push_back({"capture", written(io::OutputFormat::kCapture, d / "a.hcap", "", "", 5000)});
  {  // AEDAT 2.0 from horizon's writer: header, then 8-byte records.
    Sample s{"aedat2", written(io::OutputFormat::kAedat2, d / "a.aedat", "davis", "", 5000)};
    auto r = io::open_reader(d / "a.aedat");
    s.header = std::stoul(r->info().attributes.at("header_bytes"));
    s.record = 8;
    v.push_back(std::move(s));
  }
  {  // ROS 1 bag, hand-built: bag header record, one uncompressed chunk, no index section.
    using namespace horizon::test::ros1;
    Bytes inner;
    record(inner, fields({{"op", u8(7)}, {"conn", u32(0)}, {"topic", s("/e")}}),
           fields({{"topic", s("/e")}, {"type", s("dvs_msgs/EventArray")}, {"md5sum", s("*")}}).b);
    const auto ev = some_events(240, 180, 5000);
    record(inner, fields({{"op", u8(2)}, {"conn", u32(0)}, {"time", u64(1)}}), event_array(ev, 1, 0));
    Bytes out;
    out.str("#ROSBAG V2.0\n");
    record(out, fields({{"op", u8(3)}, {"index_pos", u64(0)}}), {});
    record(
        out,
        fields({{"op", u8(5)}, {"compression", s("none")}, {"size", u32(static_cast<std::uint32_t>(inner.b.size()))}}),
        inner.b);
    v.push_back({"rosbag1", out.b});
  }
  {  // Prophesee DAT version 2: '%' lines, event type and size bytes, 8-byte records.
    Bytes b;
    b.str("% Data file containing CD events\n% Version 2\n% Width 240\n% Height 180\n");
    b.le<std::uint8_t>(12).le<std::uint8_t>(8);
    const std::size_t header = b.b.size();
    for (const auto& e : some_events(240, 180, 5000))
      b.le<std::uint32_t>(static_cast<std::uint32_t>(e.t_us))
          .le<std::uint32_t>(static_cast<std::uint32_t>(e.x) | (static_cast<std::uint32_t>(e.y) << 14) |
                             (static_cast<std::uint32_t>(e.polarity) << 28));
    v.push_back({"dat", b.b, header, 8});
  }
  {  // EVT 3.0: '%' lines then 16-bit words (TIME_HIGH, TIME_LOW, ADDR_Y, ADDR_X ...).
    Bytes b;
    b.str("% evt 3.0\n% format EVT3;height=720;width=1280\n% end\n");
    const std::size_t header = b.b.size();
    b.le<std::uint16_t>(0x8001).le<std::uint16_t>(0x6005);
    for (std::uint16_t i = 0; i < 200; ++i)
      b.le<std::uint16_t>(static_cast<std::uint16_t>(0x0000 | (i % 700)))
          .le<std::uint16_t>(static_cast<std::uint16_t>(0x2000 | (i % 1200) | ((i & 1) << 11)));
    v.push_back({"evt3", b.b, header, 2});
    EXPECT_EQ(after_percent_lines(b.b), header);
  }
  {  // EVT 2.0: '%' lines then 32-bit words (TIME_HIGH, then CD ON / OFF).
    Bytes b;
    b.str("% evt 2.0\n% geometry 640x480\n");
    const std::size_t header = b.b.size();
    b.le<std::uint32_t>(0x80000001u);
    for (std::uint32_t i = 0; i < 200; ++i)
      b.le<std::uint32_t>(((i & 1u) << 28) | ((i % 64u) << 22) | ((i % 640u) << 11) | (i % 480u));
    v.push_back({"evt2", b.b, header, 4});
  }
  return v;
}

struct Outcome {
  bool opened = false;
  bool complete = false;
  std::vector<Event> events;
};

Outcome read_cut(const fs::path& p) {
  Outcome o;
  try {
    auto r = io::open_reader(p);
    o.opened = true;
    io::Batch b;
    io::ReadStatus st;
    while ((st = r->next(b)) == io::ReadStatus::kOk) o.events.insert(o.events.end(), b.events.begin(), b.events.end());
    // The same judgement as summarize(): no fault, no event data skipped, something from data.
    auto again = io::open_reader(p);
    o.complete = io::summarize(*again).complete;
  } catch (const std::runtime_error&) {
    o.opened = false;
  }
  return o;
}

TEST(Truncation, every_reader_reports_a_file_cut_short) {
  const auto d = temp_dir();
  for (const auto& s : samples()) {
    SCOPED_TRACE(s.name);
    const auto whole_path = d / ("whole_" + s.name);
    write_file(whole_path, s.bytes);
    const auto whole = read_cut(whole_path);
    ASSERT_TRUE(whole.opened);
    ASSERT_TRUE(whole.complete);
    ASSERT_FALSE(whole.events.empty());
    // Every offset in the first 96 bytes and the last 48, and 64 spread over the rest.
    std::vector<std::size_t> cuts;
    for (std::size_t c = 1; c < std::min<std::size_t>(96, s.bytes.size()); ++c) cuts.push_back(c);
    for (std::size_t k = 1; k < 64; ++k) cuts.push_back(s.bytes.size() * k / 64);
    for (std::size_t c = s.bytes.size() > 48 ? s.bytes.size() - 48 : 1; c < s.bytes.size(); ++c) cuts.push_back(c);
    int refused = 0, incomplete = 0, shorter = 0;
    for (const auto c : cuts) {
      if (c == 0 || c >= s.bytes.size()) continue;
      const auto p = d / ("cut_" + s.name);
      write_file(p, std::vector<std::byte>(s.bytes.begin(), s.bytes.begin() + static_cast<std::ptrdiff_t>(c)));
      const auto o = read_cut(p);
      const bool between_records = s.record && c >= s.header && (c - s.header) % s.record == 0;
      if (!o.opened) {
        ++refused;
      } else if (!o.complete) {
        ++incomplete;
      } else {
        ++shorter;
        EXPECT_TRUE(between_records) << "cut at " << c << " of " << s.bytes.size() << " reads as complete ("
                                     << o.events.size() << " events)";
      }
      if (o.opened) {  // whatever was delivered is the start of the whole file's events
        ASSERT_LE(o.events.size(), whole.events.size()) << "cut at " << c;
        EXPECT_TRUE(std::equal(o.events.begin(), o.events.end(), whole.events.begin())) << "cut at " << c;
      }
    }
    EXPECT_GT(refused + incomplete, 0);
    RecordProperty(s.name, std::to_string(refused) + " refused, " + std::to_string(incomplete) + " incomplete, " +
                               std::to_string(shorter) + " shorter");
  }
}

}  // namespace
