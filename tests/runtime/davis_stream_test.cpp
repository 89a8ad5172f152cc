// tests/runtime/davis_stream_test.cpp — DavisStream: transfers in, packets out, load shedding.
//
// Bulk transfers carrying encoded wire bytes (protocol::DavisWireEncoder), split at odd sizes:
// events exact, arrival stamps, packet ids, odd-byte counts, decode spans, the verdict for each
// completion status; stale transfers shed with the decoder state kept exact.
#include <gtest/gtest.h>

#include <random>

#include "davis_test_events.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/davis_stream.hpp"

namespace horizon::runtime {
namespace {

// ---- DavisStream: transfers in, packets out ------------------------------------------

TEST(DavisStream, decodes_across_transfer_boundaries_stamps_arrival_and_numbers_packets) {
  TraceRing trace(1024);
  DavisStream st(trace, 4096);
  st.reset(240, 180);
  const auto ev = make_events(3000, 7);
  const auto wire = encode(ev);
  std::vector<events::Event> got;
  std::vector<std::pair<std::uint64_t, std::int64_t>> ids;
  std::size_t tapped = 0;
  st.set_packet_handler([&](const events::EventPacket& p) {
    got.insert(got.end(), p.events.begin(), p.events.end());
    ids.emplace_back(p.id, p.arrival_ns);
  });
  st.set_raw_tap([&](std::int64_t, std::span<const std::byte> b) { tapped += b.size(); });
  // Odd-sized chunks: the odd byte is carried into the next transfer.
  std::size_t off = 0;
  std::int64_t arrival = 1'000'000;
  std::uint64_t transfers = 0;
  while (off < wire.size()) {
    const std::size_t n = std::min<std::size_t>(1023, wire.size() - off);
    EXPECT_EQ(
        st.on_transfer(DavisTransferStatus::kCompleted, std::span<const std::byte>(wire.data() + off, n), arrival),
        DavisStream::Verdict::kResubmit);
    off += n;
    arrival += 125'000;
    ++transfers;
  }
  ASSERT_EQ(got.size(), ev.size());
  EXPECT_TRUE(std::equal(got.begin(), got.end(), ev.begin()));
  EXPECT_EQ(tapped, wire.size());
  EXPECT_EQ(st.counters().events, ev.size());
  EXPECT_EQ(st.counters().bytes, wire.size());
  EXPECT_EQ(st.counters().packets, transfers);
  // The carried byte completes the next transfer's first word: a transfer leaves an odd
  // byte pending exactly when the stream so far has an odd length.
  std::uint64_t odd = 0;
  for (std::size_t end = 1023; end < wire.size() + 1023; end += 1023) odd += std::min(end, wire.size()) % 2;
  EXPECT_EQ(st.wire()[protocol::WireViolation::kOddLength], odd);
  EXPECT_GT(odd, 0U);
  EXPECT_EQ(st.counters().decode_violations, st.wire()[protocol::WireViolation::kOddLength]);  // odd lengths only
  for (std::size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(ids[i].first, i + 1);  // unique, increasing
    EXPECT_EQ(ids[i].second,
              1'000'000 + static_cast<std::int64_t>(i) * 125'000);  // stamped with its transfer's arrival
  }
  EXPECT_TRUE(st.mapping().valid() || ev.back().t_us - ev.front().t_us < 100'000);
  // One decode span per transfer.
  std::vector<Span> spans;
  trace.snapshot(spans);
  std::size_t decode_spans = 0;
  for (const Span& sp : spans)
    if (sp.kind == 0 && sp.id == static_cast<std::uint8_t>(Stage::kDecode)) ++decode_spans;
  EXPECT_EQ(decode_spans, transfers);
}

TEST(DavisStream, verdicts_for_each_completion_status) {
  TraceRing trace(64);
  DavisStream st(trace, 512);
  st.reset(240, 180);
  using S = DavisTransferStatus;
  using V = DavisStream::Verdict;
  EXPECT_EQ(st.on_transfer(S::kCompleted, {}, 1), V::kResubmit);
  EXPECT_EQ(st.empty_transfers(), 1U);
  EXPECT_EQ(st.counters().packets, 0U);
  EXPECT_EQ(st.on_transfer(S::kTimedOut, {}, 2), V::kResubmit);
  EXPECT_EQ(st.on_transfer(S::kCancelled, {}, 3), V::kRetire);
  for (S s : {S::kStall, S::kNoDevice, S::kOverflow, S::kError})
    EXPECT_EQ(st.on_transfer(s, {}, 4), V::kLost) << to_string(s);
  EXPECT_EQ(st.failed_transfers(), 4U);
  // A cancelled transfer's data is still decoded (libcaer does the same).
  const auto wire = encode(make_events(10, 3));
  std::size_t n = 0;
  st.set_packet_handler([&](const events::EventPacket& p) { n += p.size(); });
  EXPECT_EQ(st.on_transfer(S::kCancelled, wire, 5), V::kRetire);
  EXPECT_EQ(n, 10U);
}

// ---- DavisStream: load shedding -------------------------------------------------------

// The reference: a plain decoder over the same transfers, events per transfer.
std::vector<std::vector<events::Event>> reference_split(const std::vector<std::byte>& wire, std::size_t chunk) {
  protocol::DavisWireDecoder dec(240, 180);
  std::vector<std::vector<events::Event>> per;
  std::vector<events::Event> buf(chunk + 2);
  for (std::size_t off = 0; off < wire.size(); off += chunk) {
    const std::size_t n = std::min(chunk, wire.size() - off);
    const auto r = dec.decode(std::span<const std::byte>(wire.data() + off, n), std::span<events::Event>(buf));
    per.emplace_back(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.events));
  }
  return per;
}

TEST(DavisStream, sheds_transfers_due_longer_ago_than_the_window_counts_them_and_keeps_the_decoder_exact) {
  // ~600 ms of camera time (about 18 timestamp wraps), cut into odd-sized transfers so
  // pending bytes cross shed boundaries too.
  std::mt19937_64 rng(11);
  std::vector<events::Event> ev(8000);
  std::int64_t t = 1000;
  for (auto& e : ev) {
    t += static_cast<std::int64_t>(rng() % 150);
    e = events::Event{t, static_cast<std::int16_t>(rng() % 240), static_cast<std::int16_t>(rng() % 180),
                      static_cast<std::uint8_t>(rng() & 1)};
  }
  const auto wire = encode(ev);
  constexpr std::size_t kChunk = 1021;
  const auto ref = reference_split(wire, kChunk);
  const std::size_t transfers = ref.size();
  ASSERT_GT(transfers, 30U);
  // "Host slow" on these transfers: handed over more than 3 ms after they were due. Newer
  // data is waiting behind each of them, except behind 12, 24, 30 and 31.
  auto late = [](std::size_t k) { return (k >= 4 && k < 13) || k == 17 || k == 18 || k == 24 || k == 30 || k == 31; };
  auto lateness = [&](std::size_t k) -> std::int64_t {
    if (k == 30) return 3'500'000;
    if (k == 31) return 3'200'000;
    if (late(k)) return 3'000'001;           // 1 ns past the window
    return k % 3 == 0 ? 3'000'000 : 20'000;  // on time, up to exactly the window
  };
  auto newer = [](std::size_t k) { return k != 12 && k != 24 && k != 30 && k != 31; };
  // Shed: 4..11, 17, 18 (newer data waits) and 31 (nothing newer, but 30 was decoded 0.7 ms
  // before); 12, 24 and 30 are stale with nothing newer and ≥ 1 ms since the last decode.
  auto shed_k = [](std::size_t k) { return (k >= 4 && k < 12) || k == 17 || k == 18 || k == 31; };
  TraceRing trace(4096);
  DavisStream st(trace, 4096);
  st.reset(240, 180);
  ShedConfig shed;
  shed.stale_ns = 3'000'000;
  shed.min_decode_period_ns = 1'000'000;
  shed.max_gap_ns = 10'000'000;  // the longest run of shed transfers here is 8 ms
  st.set_shedding(shed);
  std::vector<events::Event> got;
  std::vector<std::uint64_t> ids;
  std::size_t tapped = 0;
  st.set_packet_handler([&](const events::EventPacket& p) {
    got.insert(got.end(), p.events.begin(), p.events.end());
    ids.push_back(p.id);
  });
  st.set_raw_tap([&](std::int64_t, std::span<const std::byte> b) { tapped += b.size(); });
  std::vector<events::Event> want;
  std::vector<std::uint64_t> want_ids;
  std::uint64_t want_shed = 0, want_bytes = 0, true_shed_events = 0;
  for (std::size_t k = 0; k < transfers; ++k) {
    const std::size_t off = k * kChunk;
    const std::size_t n = std::min(kChunk, wire.size() - off);
    const std::int64_t due = static_cast<std::int64_t>(k) * 1'000'000;
    EXPECT_EQ(st.on_transfer(DavisTransferStatus::kCompleted, std::span<const std::byte>(wire.data() + off, n),
                             due + lateness(k), due, newer(k)),
              DavisStream::Verdict::kResubmit);
    if (shed_k(k)) {
      ++want_shed;
      want_bytes += n;
      true_shed_events += ref[k].size();
    } else {
      want.insert(want.end(), ref[k].begin(), ref[k].end());
      if (!ref[k].empty()) want_ids.push_back(k + 1);
    }
  }
  EXPECT_EQ(ids, want_ids);  // every transfer takes an id: the ids say which were decoded
  // Every event of the transfers decoded is exactly the reference's (time base kept across the shed ones).
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_EQ(got[i], want[i]) << i;
  EXPECT_EQ(st.shed().transfers, want_shed);
  EXPECT_EQ(st.shed().bytes, want_bytes);
  EXPECT_EQ(st.counters().shed_transfers, want_shed);
  EXPECT_EQ(st.counters().shed_bytes, want_bytes);
  EXPECT_EQ(st.counters().shed_events, st.shed().events_estimate);
  // The estimate (bytes × decoded events per byte) is close to the truth on a uniform stream.
  EXPECT_NEAR(static_cast<double>(st.shed().events_estimate), static_cast<double>(true_shed_events),
              0.1 * static_cast<double>(true_shed_events));
  EXPECT_EQ(st.counters().events, want.size());
  EXPECT_EQ(st.counters().bytes, wire.size());
  EXPECT_EQ(st.counters().packets, transfers - want_shed);
  EXPECT_EQ(want_shed, 11U);
  EXPECT_EQ(tapped, wire.size());  // the raw tap (horizon record) still sees everything
  EXPECT_EQ(st.counters().decode_violations, st.wire()[protocol::WireViolation::kOddLength]);  // nothing spurious
  // One decode span per decoded transfer, one shed span (payload: bytes) per shed one.
  std::vector<Span> spans;
  trace.snapshot(spans);
  std::uint64_t decodes = 0, sheds = 0, shed_payload = 0;
  for (const Span& sp : spans) {
    if (sp.kind != 0) continue;
    if (sp.id == static_cast<std::uint8_t>(Stage::kDecode)) ++decodes;
    if (sp.id == static_cast<std::uint8_t>(Stage::kShed)) {
      ++sheds;
      shed_payload += static_cast<std::uint64_t>(sp.payload);
    }
  }
  EXPECT_EQ(decodes, transfers - want_shed);
  EXPECT_EQ(sheds, want_shed);
  EXPECT_EQ(shed_payload, want_bytes);
  // A backlog that never ends (every transfer stale, newer data always waiting, 1 ms apart):
  // one transfer per max_gap_ns is still decoded, the first one and then every 4th.
  {
    DavisStream live(trace, 4096);
    live.reset(240, 180);
    shed.max_gap_ns = 4'000'000;
    live.set_shedding(shed);
    std::vector<std::uint64_t> got_ids;
    live.set_packet_handler([&](const events::EventPacket& p) { got_ids.push_back(p.id); });
    for (std::size_t k = 0; k < 20; ++k) {
      const std::int64_t due = static_cast<std::int64_t>(k) * 1'000'000;
      live.on_transfer(DavisTransferStatus::kCompleted, std::span<const std::byte>(wire.data() + k * kChunk, kChunk),
                       due + 50'000'000, due, true);
    }
    EXPECT_EQ(got_ids, (std::vector<std::uint64_t>{1, 5, 9, 13, 17}));
    EXPECT_EQ(live.shed().transfers, 15U);
  }
  // Disabled: the same late transfers are all decoded.
  DavisStream all(trace, 4096);
  all.reset(240, 180);
  shed.enabled = false;
  all.set_shedding(shed);
  std::size_t n_all = 0;
  all.set_packet_handler([&](const events::EventPacket& p) { n_all += p.size(); });
  for (std::size_t k = 0; k < transfers; ++k) {
    const std::size_t off = k * kChunk;
    all.on_transfer(DavisTransferStatus::kCompleted,
                    std::span<const std::byte>(wire.data() + off, std::min(kChunk, wire.size() - off)), 10'000'000'000,
                    0);
  }
  EXPECT_EQ(n_all, ev.size());
  EXPECT_EQ(all.shed().transfers, 0U);
}

TEST(DavisStream, live_stream_sheds_while_transfers_land_later_than_the_window_after_their_data) {
  // 1 ms of camera time per transfer; the first 200 land on time (1 ms after their first
  // event). Then the host stalls: transfers 200..211 land in one burst 10 µs apart, from
  // 212 ms (transfer 200 is 10 ms late), and they are on time again from 212 on.
  std::mt19937_64 rng(5);
  protocol::DavisWireEncoder enc;
  std::vector<std::vector<std::byte>> tr;
  for (int k = 0; k < 240; ++k) {
    std::vector<events::Event> ev(40);
    for (std::size_t i = 0; i < ev.size(); ++i)
      ev[i] = events::Event{1000 + k * 1000 + static_cast<std::int64_t>(i) * 25, static_cast<std::int16_t>(rng() % 240),
                            static_cast<std::int16_t>(rng() % 180), 1};
    std::vector<std::byte> b(ev.size() * 10 + 64);
    const auto r = enc.encode(std::span<const events::Event>(ev), std::span<std::byte>(b));
    b.resize(r.bytes_written);
    tr.push_back(std::move(b));
  }
  TraceRing trace(1024);
  DavisStream st(trace, 4096);
  st.reset(240, 180);
  std::vector<int> decoded_k;
  int current = -1;
  st.set_packet_handler([&](const events::EventPacket&) { decoded_k.push_back(current); });
  std::int64_t last_arrival = 0;
  for (int k = 0; k < 240; ++k) {
    const std::int64_t on_time = (2000 + k * 1000) * 1000LL;  // host ns = camera µs × 1000 + 1 ms
    const std::int64_t arrival =
        k >= 200 && k < 212 ? 212'000'000 + (k - 200) * 10'000 : std::max(on_time, last_arrival + 10'000);
    current = k;
    st.on_transfer(DavisTransferStatus::kCompleted, tr[static_cast<std::size_t>(k)], arrival);
    last_arrival = arrival;
  }
  // 200 (10 ms late) is decoded — that is how the lag is seen — then 201..207 (9.01 down to
  // 3.07 ms late: transfer k's on-time arrival is 2 + k ms) are shed unread; 208 (2.08 ms) is
  // within the window again and decoded, and so is everything after it.
  EXPECT_EQ(st.shed().transfers, 7U);
  std::vector<int> want;
  for (int k = 0; k < 240; ++k)
    if (k < 201 || k > 207) want.push_back(k);
  EXPECT_EQ(decoded_k, want);
  EXPECT_EQ(st.counters().events, (240 - 7) * 40U);
  EXPECT_FALSE(st.behind());
}

}  // namespace
}  // namespace horizon::runtime
