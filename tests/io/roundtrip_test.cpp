// Round trips: AEDAT 2.0 → USB wire → decoder; any format → AEDAT 4.0 → back; capture write → read.
#include <gtest/gtest.h>

#include "horizon/io/aedat4_writer.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "test_util.hpp"

namespace {

using namespace iotest;
namespace io = horizon::io;
namespace proto = horizon::protocol;

std::vector<std::byte> encode_wire(std::span<const Event> ev) {
  proto::DavisWireEncoder enc;
  std::vector<std::byte> out;
  std::vector<std::byte> buf(8192);
  while (!ev.empty()) {
    auto r = enc.encode(ev, std::span<std::byte>(buf));
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.bytes_written));
    ev = ev.subspan(r.items_consumed);
  }
  return out;
}

TEST(RoundTrip, aedat2_davis_file_through_usb_wire_stream_is_exact) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c/IMU_translBoxes.aedat";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = io::open_reader(p);
  const auto in = read_all(*r);
  ASSERT_EQ(in.events.size(), 162771u);
  const auto stream = encode_wire(in.events);
  proto::DavisWireDecoder dec(240, 180);
  std::vector<Event> out;
  std::vector<Event> buf(4200);
  // 8192-byte transfers, as libcaer submits them.
  for (std::size_t at = 0; at < stream.size(); at += 8192) {
    std::span<const std::byte> t(stream.data() + at, std::min<std::size_t>(8192, stream.size() - at));
    while (!t.empty()) {
      auto d = dec.decode(t, std::span<Event>(buf));
      out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(d.events));
      t = t.subspan(d.bytes_consumed);
    }
  }
  ASSERT_EQ(out.size(), in.events.size());
  EXPECT_TRUE(out == in.events);
  EXPECT_EQ(dec.counters().total_violations(), 0u);
}

void aedat4_round_trip(const fs::path& src, io::Aedat4Codec codec, const fs::path& dir) {
  auto r = io::open_reader(src);
  const auto in = read_all(*r);
  const fs::path out = dir / (src.filename().string() + ".aedat4");
  {
    io::Aedat4WriterOptions o;
    o.codec = codec;
    o.geometry = r->info().geometry;
    o.packet_events = 5000;
    io::Aedat4Writer w(out, o);
    w.write(in.events);
    w.close();
  }
  EXPECT_EQ(io::detect_format(out), io::Format::kAedat4);
  auto back = io::open_reader(out);
  const auto got = read_all(*back);
  EXPECT_EQ(got.last, io::ReadStatus::kEnd);
  ASSERT_EQ(got.events.size(), in.events.size()) << src;
  EXPECT_TRUE(got.events == in.events) << src;
  EXPECT_EQ(back->info().geometry, r->info().geometry);
  EXPECT_EQ(back->info().attributes.at("data_table"), "present");
  EXPECT_EQ(back->info().attributes.at("data_table_elements"), std::to_string(in.events.size()));
}

TEST(RoundTrip, every_format_to_aedat4_and_back_is_identical) {
  const fs::path d(HORIZON_SHARED_DATA_DIR);
  if (!fs::exists(d)) GTEST_SKIP();
  const auto dir = temp_dir();
  const char* files[] = {"davis240c/IMU_translBoxes.aedat",
                         "dvs128/DVS128-2017-03-21-short.aedat",
                         "ecd-text/boxes_rotation/events.txt",
                         "prophesee/evt2_sample.raw",
                         "prophesee/evt3_sample.raw",
                         "ros2-bag/libcaer_rollover_0.db3",
                         "dvxplorer/sample.aedat4",
                         "davis346-wheel/dvSave-2024_11_26_11_35_12.aedat4crop_100x100.aedat4"};
  int k = 0;
  for (const char* f : files) {
    if (!fs::exists(d / f)) continue;
    const io::Aedat4Codec codec[] = {io::Aedat4Codec::kLz4, io::Aedat4Codec::kZstd, io::Aedat4Codec::kNone};
    aedat4_round_trip(d / f, codec[k++ % 3], dir);
  }
}

TEST(RoundTrip, synthetic_events_to_aedat4_each_codec) {
  const auto dir = temp_dir();
  const auto ev = random_events(30000, 346, 260, 7, 1'700'000'000'000'000);
  for (auto codec : {io::Aedat4Codec::kNone, io::Aedat4Codec::kLz4, io::Aedat4Codec::kZstd}) {
    const auto p = dir / ("s" + std::to_string(static_cast<int>(codec)) + ".aedat4");
    io::Aedat4WriterOptions o;
    o.codec = codec;
    o.geometry = horizon::events::kDavis346;
    o.source = "DAVIS346_00000305";
    io::Aedat4Writer w(p, o);
    w.write(ev);
    w.close();
    auto r = io::open_reader(p);
    EXPECT_EQ(r->info().camera, "DAVIS346");
    EXPECT_EQ(r->info().serial, "00000305");
    EXPECT_TRUE(read_all(*r).events == ev);
  }
}

std::vector<std::vector<std::byte>> random_transfers(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto ev = random_events(n * 300, 240, 180, seed);
  const auto stream = encode_wire(ev);
  std::vector<std::vector<std::byte>> t;
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t len = std::min<std::size_t>(stream.size() - at, 1 + rng() % 8192);  // odd lengths too
    t.emplace_back(stream.begin() + static_cast<std::ptrdiff_t>(at),
                   stream.begin() + static_cast<std::ptrdiff_t>(at + len));
    at += len;
  }
  return t;
}

io::CaptureHeader test_header() {
  io::CaptureHeader h;
  h.serial = "02460045";
  h.monotonic_start_ns = 123456789;
  h.realtime_start_ns = 1'700'000'000'000'000'000;
  h.host = "test\nhost";
  h.config = {{"bias.DiffBn", "N(4,39)"}, {"bias.OnBn", "N(5,255)"}, {"usb.early_packet_delay_125us", "8"}};
  return h;
}

TEST(Capture, write_then_read_is_identical_including_arrival_times) {
  const auto dir = temp_dir();
  const auto transfers = random_transfers(40, 3);
  for (bool zstd : {false, true}) {
    const auto p = dir / (zstd ? "z.hcap" : "r.hcap");
    write_capture(p, transfers, {zstd, 3, 64 * 1024}, test_header(), 1'000'000, 125'000);
    io::CaptureReader r(p);
    EXPECT_TRUE(r.indexed());
    EXPECT_EQ(r.header(), test_header());
    io::Transfer t;
    std::size_t i = 0;
    while (r.next_transfer(t)) {
      ASSERT_LT(i, transfers.size());
      EXPECT_EQ(t.arrival_ns, static_cast<std::int64_t>(1'000'000 + 125'000 * i));
      EXPECT_TRUE(t.bytes == transfers[i]) << i;
      ++i;
    }
    EXPECT_EQ(i, transfers.size());
    EXPECT_TRUE(r.errors().empty());
    // As an EventReader: decoded events equal the encoded ones, one batch per transfer.
    auto er = io::open_reader(p);
    EXPECT_EQ(er->info().format, io::Format::kCapture);
    const auto all = read_all(*er);
    EXPECT_TRUE(all.events == random_events(40 * 300, 240, 180, 3));
    ASSERT_EQ(all.arrivals.size(), transfers.size());
    EXPECT_EQ(all.arrivals[5], 1'000'000 + 125'000 * 5);
  }
}

TEST(Capture, seek_uses_the_index) {
  const auto dir = temp_dir();
  const auto p = dir / "s.hcap";
  const auto transfers = random_transfers(60, 4);
  write_capture(p, transfers, {false, 3, 16 * 1024}, test_header(), 0, 1000);
  io::CaptureReader r(p);
  ASSERT_GT(r.chunk_count_indexed(), 3u);
  const std::int64_t target = 1000 * static_cast<std::int64_t>(transfers.size() / 2);
  r.seek_arrival(target);
  io::Transfer t;
  ASSERT_TRUE(r.next_transfer(t));
  EXPECT_LE(t.arrival_ns, target);
  while (t.arrival_ns < target) ASSERT_TRUE(r.next_transfer(t));
  EXPECT_EQ(t.arrival_ns, target);
  EXPECT_TRUE(t.bytes == transfers[transfers.size() / 2]);
}

TEST(Capture, tail_truncated_file_keeps_every_whole_chunk_and_names_the_offset) {
  const auto dir = temp_dir();
  const auto p = dir / "t.hcap";
  const auto transfers = random_transfers(30, 5);
  write_capture(p, transfers, {true, 3, 16 * 1024}, test_header());
  auto bytes = read_file(p);
  io::CaptureReader full(p);
  std::size_t n_full = 0;
  io::Transfer t;
  while (full.next_transfer(t)) ++n_full;
  bytes.resize(bytes.size() * 2 / 3);  // cut through a chunk, index gone
  const auto q = dir / "cut.hcap";
  write_file(q, bytes);
  io::CaptureReader r(q);
  EXPECT_FALSE(r.indexed());
  std::size_t n = 0;
  while (r.next_transfer(t)) {
    EXPECT_TRUE(t.bytes == transfers[n]);
    ++n;
  }
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, n_full);
  ASSERT_EQ(r.errors().size(), 1u);
  EXPECT_NE(r.errors()[0].expected.find("truncated"), std::string::npos);
  EXPECT_GT(r.errors()[0].offset, 0u);
  EXPECT_LT(r.errors()[0].offset, bytes.size());
  EXPECT_NE(r.errors()[0].message().find("cut.hcap"), std::string::npos);
}

TEST(Capture, corrupt_chunk_is_reported_and_keep_going_resumes_at_the_next) {
  const auto dir = temp_dir();
  const auto p = dir / "c.hcap";
  const auto transfers = random_transfers(30, 6);
  write_capture(p, transfers, {false, 3, 16 * 1024}, test_header());
  auto bytes = read_file(p);
  const std::size_t hit = bytes.size() / 3;
  bytes[hit] ^= std::byte{0x5A};
  const auto q = dir / "bad.hcap";
  write_file(q, bytes);
  io::Transfer t;
  std::size_t strict = 0, lenient = 0;
  {
    io::CaptureReader r(q);
    while (r.next_transfer(t)) ++strict;
    ASSERT_EQ(r.errors().size(), 1u);
    EXPECT_LT(r.errors()[0].offset, hit);  // the chunk that holds the flipped byte
  }
  {
    io::CaptureReader r(q, true);
    while (r.next_transfer(t)) ++lenient;
    EXPECT_GE(r.errors().size(), 1u);
  }
  EXPECT_GT(lenient, strict);
  EXPECT_LT(lenient, transfers.size());
}

}  // namespace
