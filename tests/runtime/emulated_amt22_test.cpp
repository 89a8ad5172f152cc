// tests/runtime/emulated_amt22_test.cpp — the emulated AMT22 itself (no umockdev):
// the words it sends, the timing rules it checks, garbage when they are broken,
// the extended commands and the injected faults; and the rig it reads from.
#include <gtest/gtest.h>
#include <linux/spi/spidev.h>

#include <array>
#include <cmath>
#include <vector>

#include "emulated_amt22.hpp"
#include "horizon/protocol/amt22.hpp"
#include "horizon/units.hpp"

namespace horizon::test {
namespace {
namespace hp = horizon::protocol;

constexpr std::int64_t kMs = 1'000'000;

// A message as horizon's reader sends it: lead-in delay, two one-byte transfers with 3 µs after each.
struct Message {
  std::array<std::uint8_t, 4> tx{}, rx{};
  std::vector<SpiTransfer> x;
  explicit Message(std::uint32_t hz = 1'000'000, std::uint8_t command = 0) {
    tx[1] = command;
    x.resize(3);
    x[0].delay_usecs = 3;
    for (int i = 1; i < 3; ++i) {
      x[i].len = 1;
      x[i].delay_usecs = 3;
    }
    for (auto& t : x) t.speed_hz = hz;
    rebind();
  }
  Message(const Message&) = delete;
  Message& operator=(const Message&) = delete;
  void rebind() {  // after changing lengths: point the spans at this object's buffers
    std::size_t k = 0;
    for (auto& t : x) {
      if (t.len == 0) continue;
      t.tx = std::span<const std::uint8_t>(&tx[k], t.len);
      t.rx = std::span<std::uint8_t>(&rx[k], t.len);
      k += t.len;
    }
  }
  [[nodiscard]] std::uint16_t word() const { return hp::amt22_word(rx[0], rx[1]); }
};

struct Bench {
  double angle = 0.0;
  std::int64_t t = 1000 * kMs;  // well after power-up
  EmulatedAmt22 chip;
  explicit Bench(Amt22Emulation e = {}) : chip([this](std::int64_t) { return angle; }, e) {}
  std::uint16_t send(Message& m, SpiSettings s = {0, 8, 1'000'000}) {
    t += kMs;
    chip.message(s, m.x, t);
    return m.word();
  }
  std::uint16_t read() {
    Message m;
    return send(m);
  }
};

TEST(EmulatedAmt22, a_read_that_keeps_every_rule_gets_the_true_position_word) {
  Bench b;
  for (const double deg : {0.0, 0.01, 45.0, 90.0, 179.99, 180.0, 270.5, 359.99, -10.0, 725.0}) {
    b.angle = deg * units::kRadPerDeg;
    const auto counts = static_cast<std::uint32_t>(
        ((static_cast<std::int64_t>(std::floor(b.angle / (2 * units::kPi) * 16384)) % 16384) + 16384) % 16384);
    EXPECT_EQ(b.read(), hp::amt22_position_word(counts, 14)) << deg;
  }
  for (const Amt22Message& m : b.chip.log()) {
    EXPECT_EQ(m.violations, 0U) << amt22_violation_names(m.violations);
    EXPECT_EQ(m.sent, m.truth);
    EXPECT_TRUE(hp::amt22_check(m.sent));
  }
  // 2 MHz is the limit, still fine.
  Message fast(2'000'000);
  b.send(fast);
  EXPECT_EQ(b.chip.log().back().violations, 0U);
}

TEST(EmulatedAmt22, twelve_bit_model_sends_position_in_bits_13_to_2) {
  Amt22Emulation e;
  e.resolution_bits = 12;
  Bench b(e);
  b.angle = 90.0 * units::kRadPerDeg;
  const std::uint16_t w = b.read();
  EXPECT_EQ(w & 0x3U, 0U);
  EXPECT_EQ(hp::amt22_position(w, 12).status, hp::Amt22Status::kOk);
  EXPECT_EQ(hp::amt22_position(w, 12).value, 1024);
}

// Each rule broken on its own: the violation is named and the bytes are garbage.
TEST(EmulatedAmt22, each_broken_timing_rule_is_detected_and_answered_with_garbage) {
  struct Case {
    const char* what;
    std::uint32_t expect;
    std::function<void(Message&, SpiSettings&)> breakit;
  };
  const std::vector<Case> cases = {
      {"4 MHz clock", kViolationSpeed,
       [](Message& m, SpiSettings&) {
         for (auto& t : m.x) t.speed_hz = 4'000'000;
       }},
      {"mode 1", kViolationMode, [](Message&, SpiSettings& s) { s.mode = SPI_CPHA; }},
      {"mode 3", kViolationMode, [](Message&, SpiSettings& s) { s.mode = SPI_CPHA | SPI_CPOL; }},
      {"CS active high", kViolationMode, [](Message&, SpiSettings& s) { s.mode = SPI_CS_HIGH; }},
      {"LSB first", kViolationLsbFirst, [](Message&, SpiSettings& s) { s.mode = SPI_LSB_FIRST; }},
      {"16-bit words", kViolationBitsPerWord,
       [](Message& m, SpiSettings&) {
         for (auto& t : m.x) t.bits_per_word = 16;
       }},
      {"no CS set-up", kViolationCsSetup, [](Message& m, SpiSettings&) { m.x[0].delay_usecs = 2; }},
      {"byte gap 2 µs", kViolationByteGap, [](Message& m, SpiSettings&) { m.x[1].delay_usecs = 2; }},
      {"CS released 2 µs after the clock", kViolationCsHold, [](Message& m, SpiSettings&) { m.x[2].delay_usecs = 2; }},
      {"cs_change between the bytes", kViolationCsChange, [](Message& m, SpiSettings&) { m.x[1].cs_change = true; }},
      {"CS left low after the read", kViolationCsChange, [](Message& m, SpiSettings&) { m.x[2].cs_change = true; }},
      {"one two-byte transfer", kViolationByteGap,
       [](Message& m, SpiSettings&) {
         m.x.erase(m.x.begin() + 2);
         m.x[1].len = 2;
         m.rebind();
       }},
      {"three bytes", kViolationLength,
       [](Message& m, SpiSettings&) {
         m.x[2].len = 2;
         m.rebind();
       }},
      {"dual SPI", kViolationWidth, [](Message& m, SpiSettings&) { m.x[1].rx_nbits = 2; }},
  };
  for (const Case& c : cases) {
    Bench b;
    b.angle = 1.0;
    int passing_check = 0, equal_truth = 0;
    constexpr int kN = 400;
    for (int i = 0; i < kN; ++i) {
      Message m;
      SpiSettings s{0, 8, 1'000'000};
      c.breakit(m, s);
      b.send(m, s);
      const Amt22Message& l = b.chip.log().back();
      ASSERT_EQ(l.violations & c.expect, c.expect) << c.what << ": " << amt22_violation_names(l.violations);
      if (hp::amt22_check(l.sent)) ++passing_check;
      if (l.sent == l.truth) ++equal_truth;
    }
    // Random bytes: ~1/4 pass the check bits by chance, almost none equal the truth.
    EXPECT_GT(passing_check, kN / 8) << c.what;
    EXPECT_LT(passing_check, kN * 3 / 8) << c.what;
    EXPECT_LE(equal_truth, 2) << c.what;
  }
}

TEST(EmulatedAmt22, reads_closer_than_40_us_break_the_cs_high_rule) {
  Bench b;
  Message m1, m2;
  b.chip.message({0, 8, 1'000'000}, m1.x, b.t);
  const std::int64_t bus = spi_message_bus_ns({0, 8, 1'000'000}, m1.x);
  EXPECT_EQ(bus, 9'000 + 16'000);  // three 3 µs delays + 16 bits at 1 MHz
  b.chip.message({0, 8, 1'000'000}, m2.x, b.t + bus + 39'000);
  EXPECT_EQ(b.chip.log().back().violations, static_cast<std::uint32_t>(kViolationCsHigh));
  b.chip.message({0, 8, 1'000'000}, m2.x, b.t + 2 * bus + 39'000 + 40'000);
  EXPECT_EQ(b.chip.log().back().violations, 0U);
}

TEST(EmulatedAmt22, controller_cs_setup_and_word_delay_are_accepted_when_the_controller_has_them) {
  Amt22Emulation e;
  e.controller_cs_setup_ns = 3000;
  e.controller_word_delay = true;
  Bench b(e);
  Message m;
  m.x.erase(m.x.begin());  // no lead-in transfer
  m.x.erase(m.x.begin() + 1);
  m.x[0].len = 2;
  m.x[0].word_delay_usecs = 3;
  m.rebind();
  b.send(m);
  EXPECT_EQ(b.chip.log().back().violations, 0U) << amt22_violation_names(b.chip.log().back().violations);
  EXPECT_EQ(b.chip.log().back().sent, b.chip.log().back().truth);
}

TEST(EmulatedAmt22, injected_faults_change_the_word) {
  Bench b;
  b.angle = 0.5;
  const std::uint16_t good = b.read();
  b.chip.set_fault(Amt22Fault::kBadCheckBits);
  EXPECT_FALSE(hp::amt22_check(b.read()));
  b.chip.set_fault(Amt22Fault::kAllOnes);
  EXPECT_EQ(b.read(), 0xFFFF);
  b.chip.set_fault(Amt22Fault::kAllZeros);
  EXPECT_EQ(b.read(), 0x0000);
  b.chip.set_fault(Amt22Fault::kNone);
  EXPECT_EQ(b.read(), good);
  b.chip.set_fault(Amt22Fault::kStuck);
  b.angle = 2.0;  // the shaft moves on, the word does not
  EXPECT_EQ(b.read(), good);
  EXPECT_EQ(b.read(), good);
  b.chip.set_fault(Amt22Fault::kNone);
  EXPECT_NE(b.read(), good);
}

TEST(EmulatedAmt22, set_zero_and_reset_restart_the_part) {
  Bench b;
  b.angle = 100.0 * units::kRadPerDeg;
  Message zero(1'000'000, hp::kAmt22SetZero);
  const std::uint16_t before = b.send(zero);
  EXPECT_EQ(hp::amt22_position(before, 14).value, static_cast<std::int32_t>(b.chip.raw_counts(b.angle)));
  // Starting up: MISO not driven for 200 ms.
  EXPECT_EQ(b.read(), 0xFFFF);
  EXPECT_TRUE(b.chip.log().back().busy);
  b.t += 200 * kMs;
  EXPECT_EQ(hp::amt22_position(b.read(), 14).value, 0);  // the current position is the new zero
  b.angle += 90.0 * units::kRadPerDeg;
  EXPECT_EQ(hp::amt22_position(b.read(), 14).value, 4096);
  Message reset(1'000'000, hp::kAmt22Reset);
  b.send(reset);
  EXPECT_EQ(b.read(), 0xFFFF);
  b.t += 200 * kMs;
  EXPECT_EQ(hp::amt22_position(b.read(), 14).value, 4096);  // the zero survives a reset
  // A command in a read that breaks the rules is not taken.
  Message bad(4'000'000, hp::kAmt22SetZero);
  b.send(bad);
  EXPECT_EQ(hp::amt22_position(b.read(), 14).value, 4096);
}

TEST(EmulatedAmt22, power_up_takes_the_start_up_time) {
  Amt22Emulation e;
  e.power_on_ns = 5 * kMs;
  double angle = 1.0;
  EmulatedAmt22 chip([&](std::int64_t) { return angle; }, e);
  Message m;
  chip.message({0, 8, 1'000'000}, m.x, 100 * kMs);
  EXPECT_EQ(m.word(), 0xFFFF);
  chip.message({0, 8, 1'000'000}, m.x, 206 * kMs);
  EXPECT_EQ(m.word(), chip.log().back().truth);
}

TEST(EncoderRig, motor_commands_move_the_body_and_the_disk_follows_its_profile) {
  runtime::DaemonConfig c;
  c.scene.profile = "spin";
  c.scene.rate_dps = 90.0;
  c.plant.imbalance_torque_nm = 0.0;
  EncoderRig rig(c);
  const std::int64_t t0 = 10 * kMs;
  rig.start(t0);
  EXPECT_NEAR(rig.truth(t0).disk_rad, 0.0, 1e-12);
  protocol::MotorCommand cmd;
  cmd.armed = true;
  cmd.duty[0] = 0.2F;
  cmd.duty[1] = 0.4F;  // more thrust on the right: positive roll
  rig.command(cmd, t0);
  const runtime::WorldTruth t = rig.truth(t0 + 200 * kMs);
  EXPECT_GT(t.body_rad, 0.01);
  EXPECT_NEAR(t.disk_rad, 90.0 * units::kRadPerDeg * 0.2, 1e-6);
}

}  // namespace
}  // namespace horizon::test
