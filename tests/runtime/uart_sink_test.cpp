// UartSink against a pseudo-terminal standing in for the flight controller:
// frames on the wire, drop-older queue, telemetry read-back, reopen after EIO.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/protocol/telemetry_frame.hpp"
#include "horizon/runtime/serial_error.hpp"
#include "horizon/runtime/uart_sink.hpp"

namespace hp = horizon::protocol;
namespace fs = std::filesystem;
using horizon::runtime::UartSink;
using horizon::runtime::UartSinkConfig;

namespace {

// A pty master; the slave path is exposed through a stable symlink so the sink
// can reopen "the same device" after the pty is replaced.
class FakeFc {
 public:
  explicit FakeFc(const fs::path& link) : link_(link) {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
      ADD_FAILURE() << "posix_openpt failed";
      return;
    }
    const char* name = ::ptsname(master_);
    fs::remove(link_);
    fs::create_symlink(name, link_);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~FakeFc() { close(); }
  void close() {
    if (master_ >= 0) {
      ::close(master_);
      master_ = -1;
    }
  }
  std::vector<std::uint8_t> read_all() {
    std::vector<std::uint8_t> out;
    std::uint8_t buf[4096];
    for (;;) {
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) {
        break;
      }
      out.insert(out.end(), buf, buf + n);
    }
    return out;
  }
  void write(const std::uint8_t* p, std::size_t n) { ASSERT_EQ(::write(master_, p, n), static_cast<ssize_t>(n)); }

 private:
  fs::path link_;
  int master_ = -1;
};

fs::path temp_link(const char* tag) {
  return fs::temp_directory_path() / (std::string("horizon_uart_") + tag + "_" + std::to_string(::getpid()));
}

template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred,
               std::chrono::milliseconds limit = std::chrono::milliseconds(3000)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    io.restart();
    io.run_for(std::chrono::milliseconds(2));
  }
  return true;
}

std::vector<hp::MotorFrame> parse_motor(const std::vector<std::uint8_t>& bytes) {
  hp::FrameParser<hp::MotorFrameCodec> p;
  std::vector<hp::MotorFrame> out;
  p.feed(bytes, [&](const hp::MotorFrame& f) { out.push_back(f); });
  return out;
}

// A UartSink on a fresh pty whose master end (fc) plays the flight controller; the sink is
// stopped and the link removed after each test.
class UartSinkPty : public ::testing::Test {
 protected:
  UartSink& open(const char* tag, UartSinkConfig config = {}) {
    link = temp_link(tag);
    fc = std::make_unique<FakeFc>(link);
    config.device = link.string();
    return sink_.emplace(io, config);
  }
  void TearDown() override {
    if (sink_) sink_->stop();
    if (!link.empty()) fs::remove(link);
  }
  fs::path link;
  std::unique_ptr<FakeFc> fc;
  boost::asio::io_context io;

 private:
  std::optional<UartSink> sink_;
};

}  // namespace

TEST_F(UartSinkPty, frames_written_match_the_commands) {
  UartSink& sink = open("match");
  sink.start();
  ASSERT_TRUE(sink.is_open());
  const auto command = [](int i) {
    hp::MotorCommand c;
    c.armed = true;
    c.duty[0] = static_cast<float>(i) / 50.0F;
    c.duty[1] = 1.0F - static_cast<float>(i) / 50.0F;
    return c;
  };
  std::vector<hp::MotorFrame> got;
  for (int i = 0; i < 50; ++i) {
    sink.send(command(i));
    ASSERT_TRUE(run_until(io, [&] { return !sink.write_in_flight(); }));
    const auto f = parse_motor(fc->read_all());
    got.insert(got.end(), f.begin(), f.end());
  }
  ASSERT_EQ(got.size(), 50U);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(got[i], hp::make_motor_frame(command(i), static_cast<std::uint8_t>(i))) << i;
  EXPECT_EQ(sink.counters().frames_sent, 50U);
  EXPECT_EQ(sink.counters().writes_completed, 50U);
  EXPECT_EQ(sink.counters().bytes_written, 500U);
  EXPECT_EQ(sink.counters().dropped_older, 0U);
}

TEST_F(UartSinkPty, full_queue_drops_the_older_command_not_the_newer) {
  UartSink& sink = open("drop");
  sink.start();
  ASSERT_TRUE(sink.is_open());
  // Without running the loop, A is in flight, B waits, C replaces B, D replaces C.
  hp::MotorFrame f;
  f.arm = true;
  for (const std::uint16_t v : std::initializer_list<std::uint16_t>{100, 200, 300, 400}) {
    f.seq = static_cast<std::uint8_t>(v / 100);
    f.value[0] = v;
    f.value[1] = v;
    sink.send_frame(f);
  }
  EXPECT_EQ(sink.counters().dropped_older, 2U);
  ASSERT_TRUE(run_until(io, [&] { return sink.counters().writes_completed == 2; }));
  const auto got = parse_motor(fc->read_all());
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].value[0], 100);  // the one already in flight
  EXPECT_EQ(got[1].value[0], 400);  // the newest
  EXPECT_EQ(sink.next_seq(), 5);
}

TEST_F(UartSinkPty, telemetry_is_parsed_and_garbage_counted) {
  UartSink& sink = open("telem");
  std::vector<hp::TelemetryFrame> seen;
  sink.on_telemetry([&](const horizon::runtime::TelemetrySample& s) { seen.push_back(s.frame); });
  sink.start();
  hp::TelemetryFrame t;
  t.state = hp::FcState::kArmed;
  t.dshot[0] = 1046;
  t.last_seq = 9;
  const auto b = hp::encode_telemetry_frame(t);
  const std::uint8_t junk[] = {0x00, 0xA5, 0x11, 0xA5, 0x5B, 0x01};
  fc->write(junk, sizeof junk);
  fc->write(b.bytes, b.size());
  fc->write(b.bytes, 7);  // split frame
  ASSERT_TRUE(run_until(io, [&] { return sink.counters().bytes_read >= sizeof junk + b.size() + 7; }));
  fc->write(b.bytes + 7, b.size() - 7);
  ASSERT_TRUE(run_until(io, [&] { return seen.size() == 2; }));
  EXPECT_EQ(seen[0], t);
  EXPECT_EQ(seen[1], t);
  ASSERT_TRUE(sink.last_telemetry().has_value());
  EXPECT_GT(sink.last_telemetry()->host_ns, 0);
  EXPECT_GT(sink.telemetry_parser_counters().garbage_bytes, 0U);
}

TEST_F(UartSinkPty, reopens_after_the_pty_closes) {
  UartSink& sink = open("reopen", UartSinkConfig{.device = {},
                                                 .reopen_initial = std::chrono::milliseconds(5),
                                                 .reopen_max = std::chrono::milliseconds(40)});
  std::vector<bool> link_events;
  sink.on_link([&](bool up, std::error_code) { link_events.push_back(up); });
  sink.start();
  ASSERT_TRUE(sink.is_open());
  fc->close();  // the FC end disappears → EIO on the slave
  ASSERT_TRUE(run_until(io, [&] { return sink.counters().disconnects == 1; }));
  EXPECT_FALSE(sink.is_open());
  // Sends while down are dropped and counted, never queued for later.
  sink.send(hp::MotorCommand{});
  EXPECT_EQ(sink.counters().dropped_closed, 1U);
  EXPECT_EQ(sink.send_raw(std::vector<std::uint8_t>{1, 2, 3}), horizon::runtime::SerialError::kNotOpen);
  // Let a few reopen attempts fail against the dangling link, then bring a new pty up.
  ASSERT_TRUE(run_until(io, [&] { return sink.counters().open_failures >= 2; }));
  fc = std::make_unique<FakeFc>(link);
  ASSERT_TRUE(run_until(io, [&] { return sink.is_open(); }));
  EXPECT_EQ(sink.counters().opens, 2U);
  hp::MotorCommand c;
  c.armed = true;
  c.duty[0] = 0.5F;
  sink.send(c);
  std::vector<hp::MotorFrame> got;
  ASSERT_TRUE(run_until(io, [&] {
    const auto f = parse_motor(fc->read_all());
    got.insert(got.end(), f.begin(), f.end());
    return !got.empty();
  }));
  EXPECT_EQ(got[0].value[0], 1048);
  ASSERT_GE(link_events.size(), 3U);
  EXPECT_TRUE(link_events.front());
  EXPECT_FALSE(link_events[1]);
  EXPECT_TRUE(link_events.back());
}

TEST_F(UartSinkPty, oversized_raw_payload_is_refused) {
  UartSink& sink = open("big", UartSinkConfig{.device = {}, .max_raw_bytes = 16});
  sink.start();
  std::vector<std::uint8_t> big(17, 0x55);
  EXPECT_EQ(sink.send_raw(big), horizon::runtime::SerialError::kFrameTooLarge);
  EXPECT_EQ(sink.counters().dropped_too_large, 1U);
  EXPECT_FALSE(sink.send_raw(std::span<const std::uint8_t>(big.data(), 16)));
}

TEST(UartSink, missing_device_retries_without_throwing) {
  boost::asio::io_context io;
  UartSink sink(io, UartSinkConfig{.device = "/nonexistent/horizon-tty",
                                   .reopen_initial = std::chrono::milliseconds(1),
                                   .reopen_max = std::chrono::milliseconds(4)});
  std::error_code last;
  sink.on_link([&](bool, std::error_code ec) { last = ec; });
  sink.start();
  ASSERT_TRUE(run_until(io, [&] { return sink.counters().open_failures >= 3; }));
  EXPECT_FALSE(sink.is_open());
  EXPECT_EQ(last, std::errc::no_such_file_or_directory);
  sink.stop();
}
