// tests/runtime/davis_stream_imu_test.cpp — DavisStream hands the decoded IMU samples on.
//
// A word stream of events with IMU samples between them in time order (DavisWireEncoder, DAVIS
// and DVXplorer formats), cut into small transfers so that samples straddle transfer ends: with
// an IMU handler every sample comes out equal to the one encoded (raw values, scale codes, the
// DVXplorer's axes turned back), with the stream's time offset, after its transfer's events;
// without a handler they are only counted, and the events are the same either way.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "davis_test_events.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/davis_stream.hpp"

namespace horizon::runtime {
namespace {

struct Stream {
  std::vector<events::Event> events;
  std::vector<protocol::WireImuSample> imu;
  std::vector<std::byte> wire;
};

// Events with an IMU sample every ~1 ms of their time, encoded in time order.
Stream make_stream(protocol::WireFormat format, std::uint64_t seed) {
  Stream s;
  s.events = make_events(4000, seed);
  const bool bosch = format == protocol::WireFormat::kDvxplorer;
  std::mt19937_64 rng(seed + 1);
  for (std::int64_t t = s.events.front().t_us + 300; t < s.events.back().t_us;
       t += 900 + static_cast<std::int64_t>(rng() % 200)) {
    protocol::WireImuSample w;
    w.t_us = t;
    for (auto& a : w.accel_raw) a = static_cast<std::int16_t>(rng());
    for (auto& g : w.gyro_raw) g = static_cast<std::int16_t>(rng());
    w.temperature_raw = static_cast<std::int16_t>(rng());
    w.accel_scale = static_cast<std::uint8_t>(rng() % 4);
    w.gyro_scale = static_cast<std::uint8_t>(rng() % (bosch ? 5 : 4));
    w.bosch = bosch;
    s.imu.push_back(w);
  }
  protocol::DavisWireEncoder enc(format);
  s.wire.resize(s.events.size() * 12 + s.imu.size() * 48 + 64);
  std::size_t at = 0, e = 0;
  const auto out = [&] { return std::span<std::byte>(s.wire.data() + at, s.wire.size() - at); };
  for (const auto& w : s.imu) {
    std::size_t n = 0;
    while (e + n < s.events.size() && s.events[e + n].t_us <= w.t_us) ++n;
    const auto r = enc.encode(std::span<const events::Event>(s.events.data() + e, n), out());
    EXPECT_EQ(r.items_consumed, n);
    at += r.bytes_written;
    e += n;
    const auto ri = enc.encode_imu(std::span<const protocol::WireImuSample>(&w, 1), out());
    EXPECT_EQ(ri.items_consumed, 1U);
    at += ri.bytes_written;
  }
  const auto r = enc.encode(std::span<const events::Event>(s.events.data() + e, s.events.size() - e), out());
  EXPECT_EQ(r.items_consumed, s.events.size() - e);
  s.wire.resize(at + r.bytes_written);
  return s;
}

class DavisStreamImu : public ::testing::TestWithParam<protocol::WireFormat> {};

TEST_P(DavisStreamImu, hands_every_sample_on_equal_with_the_time_offset_and_the_events_unchanged) {
  const protocol::WireFormat format = GetParam();
  const Stream in = make_stream(format, 11);
  ASSERT_GT(in.imu.size(), 50U);
  constexpr std::int64_t kOffset = 123'456;
  for (const bool handler : {true, false}) {
    TraceRing trace(1024);
    DavisStream st(trace, 512);
    st.reset(240, 180, format);
    st.set_time_offset_us(kOffset);
    std::vector<events::Event> got;
    std::vector<protocol::WireImuSample> imu;
    std::size_t events_before_last_imu = 0;
    st.set_packet_handler(
        [&](const events::EventPacket& p) { got.insert(got.end(), p.events.begin(), p.events.end()); });
    if (handler)
      st.set_imu_handler([&](std::span<const protocol::WireImuSample> s, std::int64_t) {
        imu.insert(imu.end(), s.begin(), s.end());
        events_before_last_imu = got.size();
      });
    // 61-byte transfers: a 34-byte IMU sample often straddles two.
    for (std::size_t off = 0; off < in.wire.size(); off += 61) {
      const std::size_t n = std::min<std::size_t>(61, in.wire.size() - off);
      ASSERT_EQ(st.on_transfer(DavisTransferStatus::kCompleted, std::span<const std::byte>(in.wire.data() + off, n),
                               static_cast<std::int64_t>(off) * 1000),
                DavisStream::Verdict::kResubmit);
    }
    ASSERT_EQ(got.size(), in.events.size()) << "handler " << handler;
    for (std::size_t i = 0; i < got.size(); ++i) {
      events::Event want = in.events[i];
      want.t_us += kOffset;
      ASSERT_EQ(got[i], want) << "event " << i << ", handler " << handler;
    }
    EXPECT_EQ(st.wire().imu_samples, in.imu.size());
    EXPECT_EQ(st.wire().total_violations(), st.wire()[protocol::WireViolation::kOddLength]);
    EXPECT_EQ(st.wire()[protocol::WireViolation::kImuMalformed], 0U);
    if (!handler) {
      EXPECT_TRUE(imu.empty());
      continue;
    }
    ASSERT_EQ(imu.size(), in.imu.size());
    for (std::size_t k = 0; k < imu.size(); ++k) {
      const auto& g = imu[k];
      const auto& w = in.imu[k];
      ASSERT_EQ(g.t_us, w.t_us + kOffset) << k;
      ASSERT_EQ(g.accel_raw, w.accel_raw) << k;
      ASSERT_EQ(g.gyro_raw, w.gyro_raw) << k;
      ASSERT_EQ(g.temperature_raw, w.temperature_raw) << k;
      ASSERT_EQ(g.accel_scale, w.accel_scale) << k;
      ASSERT_EQ(g.gyro_scale, w.gyro_scale) << k;
      ASSERT_EQ(g.bosch, w.bosch) << k;
    }
    EXPECT_GT(events_before_last_imu, in.events.size() * 9 / 10);  // the last sample comes near the end
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, DavisStreamImu,
                         ::testing::Values(protocol::WireFormat::kDavis, protocol::WireFormat::kDvxplorer),
                         [](const auto& p) {
                           return std::string(p.param == protocol::WireFormat::kDvxplorer ? "dvxplorer" : "davis");
                         });

}  // namespace
}  // namespace horizon::runtime
