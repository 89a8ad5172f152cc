// tests/protocol/davis_registers_test.cpp — the DAVIS register map, one model's tables, and the
// decoder state a skipped run of wire words leaves behind.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/protocol/davis240c.hpp"
#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/protocol/davis_wire_scan.hpp"

namespace pd = horizon::protocol::davis;
using horizon::protocol::DavisWireDecoder;
using horizon::protocol::DavisWireEncoder;

// The decoder is a template over the event type; the tests decode into horizon's own.
using Ev = horizon::events::Event;

TEST(DavisRegisters, multi_write_records_are_six_bytes_big_endian_and_round_trip) {
  const std::array<pd::ParamWrite, 2> pulse{
      {{pd::kModMux, pd::mux::kTimestampReset, 1}, {pd::kModMux, pd::mux::kTimestampReset, 0}}};
  std::array<std::uint8_t, 12> out{};
  ASSERT_EQ(pd::encode_records(pulse, out), 12U);
  EXPECT_EQ(out, (std::array<std::uint8_t, 12>{0, 2, 0, 0, 0, 1, 0, 2, 0, 0, 0, 0}));
  EXPECT_EQ(pd::decode_record(out, 0), pulse[0]);
  EXPECT_EQ(pd::decode_record(out, 1), pulse[1]);
  std::array<std::uint8_t, 11> small{};
  EXPECT_EQ(pd::encode_records(pulse, small), 0U);  // does not fit
  std::vector<pd::ParamWrite> many(pd::kMaxRecords + 1);
  std::vector<std::uint8_t> big(many.size() * pd::kRecordBytes);
  EXPECT_EQ(pd::encode_records(many, big), 0U);  // more than one 512-byte request
  EXPECT_EQ(pd::encode_records({}, big), 0U);
  EXPECT_EQ(pd::kMaxRecords * pd::kRecordBytes, 510U);
  EXPECT_EQ(pd::join_u64(0x1, 0x2), 0x100000002ULL);
}

TEST(DavisRegisters, bias_words_follow_the_bit_layout) {
  // DiffBn N(4,39): enabled | N | normal | normal current | fine 39 << 4 | coarse 4 << 12
  EXPECT_EQ(pd::coarse_fine_bias(4, 39, true), 0x1 | 0x2 | 0x4 | 0x8 | (39 << 4) | (4 << 12));
  EXPECT_EQ(pd::coarse_fine_bias(4, 39, true), 0x427F);
  EXPECT_EQ(pd::coarse_fine_bias(2, 58, false) & 0x2, 0);         // P-type
  EXPECT_EQ(pd::coarse_fine_bias(5, 185, true, false) & 0x4, 0);  // cascode
  EXPECT_EQ(pd::shifted_source_bias(1, 33), (1 << 4) | (33 << 10));
}

TEST(DavisRegisters, early_packet_delay_is_the_rounded_usb_clock_cycle_count) {
  // 1 slice = 125 µs at 30 MHz (deviation 1.000) = 3750 cycles; libcaer's 8 slices = 1 ms.
  EXPECT_EQ(pd::early_packet_cycles(1, 30, 1000), 3750U);
  EXPECT_EQ(pd::early_packet_cycles(8, 30, 1000), 30000U);
  EXPECT_EQ(pd::early_packet_cycles(1, 30, 1001), 3754U);
  EXPECT_EQ(pd::early_packet_cycles(1, 80, 1008), 10080U);
  // Exactly llround of the double-precision product, halves included (4 × 125 × 1.001 is
  // 500.4999… in double, so 500).
  EXPECT_EQ(pd::early_packet_cycles(4, 1, 1001), 500U);
  for (std::uint32_t usb : {1U, 7U, 24U, 30U, 48U, 80U, 100U, 104U})
    for (std::uint32_t dev = 950; dev <= 1050; dev += 3)
      for (int slices : {1, 2, 3, 4, 7, 8, 12, 100, 8000}) {
        const double ua = static_cast<double>(usb) * static_cast<double>(dev) / 1000.0;
        ASSERT_EQ(pd::early_packet_cycles(slices, usb, dev),
                  static_cast<std::uint32_t>(std::llround(static_cast<double>(slices) * 125.0 * ua)))
            << usb << " " << dev << " " << slices;
      }
}

TEST(DavisRegisters, probe_statistics_and_sequence_tables) {
  EXPECT_EQ(pd::kProbeParams[pd::probe_index::kLogicVersion], (pd::ParamAddress{6, 0}));
  EXPECT_EQ(pd::kProbeParams[pd::probe_index::kLogicPatch], (pd::ParamAddress{6, 7}));
  EXPECT_EQ(pd::kProbeParams[pd::probe_index::kOrientation], (pd::ParamAddress{1, 2}));
  EXPECT_EQ(pd::kProbeParams[pd::probe_index::kDvsHasBackgroundActivityFilter], (pd::ParamAddress{1, 30}));
  EXPECT_EQ(pd::kStatisticsParams[1], (pd::ParamAddress{0, 84}));
  EXPECT_EQ(pd::kStatisticsParams[3], (pd::ParamAddress{1, 86}));
  EXPECT_EQ(pd::kAllOff.front(), (pd::ParamWrite{pd::kModDvs, 3, 0}));
  EXPECT_EQ(pd::kAllOff.back(), (pd::ParamWrite{pd::kModMux, 3, 0}));
  for (const auto& w : pd::kAllOff) EXPECT_EQ(w.value, 0U);
  EXPECT_EQ(pd::kRunUsbTimestampMux[0], (pd::ParamWrite{pd::kModUsb, 0, 1}));
  EXPECT_EQ(pd::kRunDvs, (pd::ParamWrite{pd::kModDvs, 3, 1}));
}

TEST(Davis240c, tables_hold_the_22_biases_and_the_chip_configuration_in_order) {
  const pd::DavisModel& m = pd::kDavis240c;
  EXPECT_EQ(std::string(m.name), "DAVIS240C");
  EXPECT_EQ(m.chip_id, 2U);
  EXPECT_EQ(m.width, 240);
  EXPECT_EQ(m.height, 180);
  ASSERT_EQ(m.biases.size(), 22U);
  std::set<std::string> names;
  for (std::size_t i = 0; i < m.biases.size(); ++i) {
    EXPECT_EQ(m.biases[i].param, i);
    names.insert(m.biases[i].name);
  }
  EXPECT_EQ(m.biases[0].value, pd::coarse_fine_bias(4, 39, true));
  EXPECT_EQ(m.biases[3].value, pd::coarse_fine_bias(5, 185, true, false));  // ApsCasEpc, a cascode
  EXPECT_EQ(m.biases[8].value, pd::coarse_fine_bias(2, 58, false));         // PrBp, P-type
  EXPECT_EQ(m.biases[21].value, pd::shifted_source_bias(1, 33));
  ASSERT_EQ(m.chip_config.size(), 13U);
  for (const auto& r : m.chip_config) {
    EXPECT_GE(r.param, 128);
    EXPECT_NE(r.param, 139);  // SpecialPixelControl: DAVIS240A/B only
    names.insert(r.name);
  }
  EXPECT_EQ(names.size(), 35U);  // unique names (they key the capture header)
  EXPECT_EQ(m.chip_config[8].param, 136);
  EXPECT_EQ(m.chip_config[8].value, 1U);  // ResetCalibNeuron
}

namespace {
// Events with time jumps beyond a wrap and, now and then, backwards (the encoder emits a reset).
std::vector<Ev> stream(std::mt19937_64& rng, std::size_t n) {
  std::vector<Ev> ev(n);
  std::int64_t t = 10;
  for (auto& e : ev) {
    const auto r = rng() % 100;
    t += r < 2 ? 40'000 + static_cast<std::int64_t>(rng() % 200'000) : static_cast<std::int64_t>(rng() % 30);
    if (r == 99) t = static_cast<std::int64_t>(rng() % 1000);  // backwards: a reset
    e = Ev{t, static_cast<std::int16_t>(rng() % 240), static_cast<std::int16_t>(rng() % 180),
           static_cast<std::uint8_t>(rng() & 1)};
    if (rng() % 4 == 0 && &e != &ev.front()) e.y = (&e - 1)->y;  // several columns on one row
  }
  return ev;
}

std::vector<Ev> decode(DavisWireDecoder& d, std::span<const std::byte> b) {
  std::vector<Ev> out(b.size() / 2 + 2);
  const auto r = d.decode(b, std::span<Ev>(out));
  out.resize(r.events);
  return out;
}
}  // namespace

TEST(DavisWireScan, state_words_leave_the_decoder_as_decoding_the_skipped_run_would) {
  std::size_t runs_with_reset = 0, runs_with_wraps = 0, runs_with_column_on_old_row = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    std::mt19937_64 rng(seed);
    const std::vector<Ev> ev = stream(rng, 400);
    std::vector<std::byte> bytes(ev.size() * 2 * DavisWireEncoder::kMaxFixedWordsPerEvent + 4096);
    DavisWireEncoder enc;
    const auto er = enc.encode(std::span<const Ev>(ev), std::span<std::byte>(bytes));
    bytes.resize(er.bytes_written);
    const std::size_t words = bytes.size() / 2;
    const std::size_t a = 2 * (rng() % words), b = std::max(a, 2 * (rng() % words));
    const std::span<const std::byte> all(bytes), head = all.subspan(0, a), skipped = all.subspan(a, b - a),
                                                 tail = all.subspan(b);
    DavisWireDecoder full(240, 180), skipping(240, 180);
    (void)decode(full, head);
    (void)decode(full, skipped);
    const std::int64_t full_after_skipped_us = full.current_time_us();
    const std::vector<Ev> want = decode(full, tail);
    (void)decode(skipping, head);
    const horizon::protocol::WireSkip k = horizon::protocol::scan_wire_state(skipped, 240, 180);
    std::array<std::byte, horizon::protocol::kMaxStateBytes> synth{};
    const std::size_t n = horizon::protocol::state_words(k, synth);
    (void)decode(skipping, std::span<const std::byte>(synth.data(), n));
    EXPECT_EQ(skipping.current_time_us(), full_after_skipped_us) << seed;
    ASSERT_EQ(decode(skipping, tail), want) << "seed " << seed << ", skipped words " << a / 2 << ".." << b / 2;
    if (const auto t = horizon::protocol::newest_time_us(k, 0); t && !skipped.empty() && k.have_ts) {
      EXPECT_EQ(*t & 0x7FFF, k.ts);
    }
    runs_with_reset += k.reset ? 1 : 0;
    runs_with_wraps += k.wraps > 0 ? 1 : 0;
    runs_with_column_on_old_row += k.x_before_y ? 1 : 0;
  }
  // The runs covered every kind of state change.
  EXPECT_GT(runs_with_reset, 20U);
  EXPECT_GT(runs_with_wraps, 20U);
  EXPECT_GT(runs_with_column_on_old_row, 20U);
}

TEST(DavisWireScan, newest_time_is_known_only_without_a_time_base_change) {
  horizon::protocol::WireSkip k;
  EXPECT_FALSE(horizon::protocol::newest_time_us(k, 5).has_value());
  k.have_ts = true;
  k.ts = 0x10;
  EXPECT_EQ(horizon::protocol::newest_time_us(k, 3 * 0x8000 + 5), 3 * 0x8000 + 0x10);
  EXPECT_EQ(horizon::protocol::newest_time_us(k, 3 * 0x8000 + 0x20), 3 * 0x8000 + 0x20);  // never backwards
  k.wraps = 1;
  EXPECT_FALSE(horizon::protocol::newest_time_us(k, 5).has_value());
}
