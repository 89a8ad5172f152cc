// tests/io/reader_process_test.cpp — readers decoded in a helper process (src/io/reader_process.hpp):
// what the child reports reaches the caller as if it read in process, and a child that crashes,
// hangs or refuses the file costs the caller that file only: a clear error, no crash, no zombie,
// no leaked descriptor.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <set>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include "horizon/io/event_reader.hpp"
#include "io/reader_process.hpp"
#include "io/readers.hpp"

namespace {

namespace io = horizon::io;
using io::detail::HelperProcessOptions;
using io::detail::make_reader_in_helper;

/// What a scripted in-process reader does on its third batch: the source's first byte says (a
/// helper forked earlier does not see this process's later globals, only what a request carries).
enum class Third : std::uint8_t { kEnd, kCrash, kHang, kFault, kThrow };

/// Two batches of 3 events (with an IMU sample, a trigger, a violation, a stream), then its Third.
class Scripted final : public io::detail::ReaderBase {
 public:
  Scripted(io::ByteSource& src, const io::ReaderOptions& o) : ReaderBase(o, io::Format::kDat, "scripted") {
    std::byte b[1] = {};
    src.read_at(0, b);
    third_ = static_cast<Third>(b[0]);
    info_.camera = "DAVIS240C";
    info_.geometry = {240, 180};
    info_.geometry_known = true;
    info_.calibration = std::array<double, 9>{1, 2, 3, 4, 5, 6, 7, 8, 9};
    info_.attributes["layout"] = "scripted";
    info_.attributes["pid"] = std::to_string(::getpid());  // which process decodes
    warn("a warning at open");
    io::PoseSample p;
    p.t_us = 7;
    p.position_m = {1, 2, 3};
    ground_truth_.push_back(p);
  }
  io::ReadStatus next(io::Batch& out) override {
    out.clear();
    const int k = calls_++;
    if (k < 2) {
      io::detail::helper_step("making batch", std::to_string(k).c_str());
      for (int i = 0; i < 3; ++i) emit(out, 10 * k + i, i, k, static_cast<std::uint8_t>(i & 1));
      out.imu.push_back(io::ImuSample{10 * k, {1, 2, 3}, {4, 5, 6}, 25.f});
      out.triggers.push_back({10 * k + 1, 2, 0});
      count("address_out_of_range");
      skip("aps_samples", 2);
      stream("events", "scripted").add(10 * k);
      return io::ReadStatus::kOk;
    }
    io::detail::helper_step("the third batch");
    switch (third_) {
      case Third::kCrash: std::raise(SIGSEGV); break;
      case Third::kHang: std::this_thread::sleep_for(std::chrono::hours(1)); break;
      case Third::kFault:
        fault(1234, "a scripted record");
        warn("a warning at the fault");
        return io::ReadStatus::kError;
      case Third::kThrow: throw std::bad_alloc();
      case Third::kEnd: break;
    }
    return io::ReadStatus::kEnd;
  }

 private:
  int calls_ = 0;
  Third third_ = Third::kEnd;
};

std::unique_ptr<io::EventReader> make_scripted(std::unique_ptr<io::ByteSource> src, const io::ReaderOptions& o) {
  return std::make_unique<Scripted>(*src, o);
}
std::unique_ptr<io::EventReader> refuse(std::unique_ptr<io::ByteSource> src, const io::ReaderOptions&) {
  throw horizon::InputError(src->name() + ": at byte 8: expected a scripted header");
}
std::unique_ptr<io::EventReader> crash_at_open(std::unique_ptr<io::ByteSource>, const io::ReaderOptions&) {
  io::detail::helper_step("opening group", "events");
  std::raise(SIGFPE);
  return nullptr;
}

std::unique_ptr<io::ByteSource> bytes(Third third = Third::kEnd) {
  static std::byte b[5][4] = {};
  auto& mine = b[static_cast<int>(third)];
  mine[0] = static_cast<std::byte>(third);
  return std::make_unique<io::MemorySource>(std::span<const std::byte>(mine, 4), "in-memory.bin");
}

HelperProcessOptions options(int stall_ms = 60'000) {
  HelperProcessOptions h;
  h.library = "libscripted";
  h.stall_timeout_ms = stall_ms;
  return h;
}

std::size_t open_fds() {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

/// No child of this process is left, running or a zombie (once the idle helpers are stopped).
void expect_no_children() {
  io::detail::stop_idle_helpers();
  errno = 0;
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

struct Read {
  std::vector<io::Batch> batches;
  io::ReadStatus last = io::ReadStatus::kOk;
};
Read read_all(io::EventReader& r) {
  Read out;
  io::Batch b;
  while ((out.last = r.next(b)) == io::ReadStatus::kOk) out.batches.push_back(b);
  return out;
}

TEST(HelperProcess, delivers_the_batches_and_every_report_the_reader_made) {
  const auto fds = open_fds();
  {
    io::ReaderOptions o;
    o.keep_going = false;
    auto direct = make_scripted(bytes(Third::kFault), o);
    auto helper = make_reader_in_helper(make_scripted, bytes(Third::kFault), o, io::Format::kDat, options());
    EXPECT_EQ(helper->info().camera, "DAVIS240C");
    ASSERT_TRUE(helper->info().calibration.has_value());
    EXPECT_EQ((*helper->info().calibration)[8], 9);
    ASSERT_EQ(helper->ground_truth().size(), 1U);
    EXPECT_EQ(helper->ground_truth()[0].position_m[2], 3);
    const auto a = read_all(*direct), b = read_all(*helper);
    EXPECT_EQ(b.last, io::ReadStatus::kError);
    EXPECT_EQ(a.last, b.last);
    ASSERT_EQ(a.batches.size(), b.batches.size());
    for (std::size_t i = 0; i < a.batches.size(); ++i) {
      EXPECT_EQ(a.batches[i].events, b.batches[i].events);
      EXPECT_EQ(a.batches[i].triggers, b.batches[i].triggers);
      ASSERT_EQ(b.batches[i].imu.size(), 1U);
      EXPECT_EQ(b.batches[i].imu[0].gyro_dps[2], 6.f);
      EXPECT_EQ(b.batches[i].imu[0].temperature_c, 25.f);
    }
    EXPECT_EQ(helper->violations(), direct->violations());
    EXPECT_EQ(helper->skipped(), direct->skipped());
    EXPECT_EQ(helper->warnings(), direct->warnings());
    ASSERT_EQ(helper->errors().size(), 1U);
    EXPECT_EQ(helper->errors()[0].message(), direct->errors()[0].message());
    ASSERT_EQ(helper->streams().size(), 1U);
    EXPECT_EQ(helper->streams()[0].items, 2U);
    EXPECT_EQ(helper->info().attributes.at("layout"), "scripted");
    // After the end: the same status again, no child left.
    io::Batch again;
    EXPECT_EQ(helper->next(again), io::ReadStatus::kError);
    expect_no_children();
  }
  EXPECT_EQ(open_fds(), fds);
}

TEST(HelperProcess, a_crash_while_reading_keeps_the_batches_before_it_and_names_the_signal_and_step) {
  auto r = make_reader_in_helper(make_scripted, bytes(Third::kCrash), {}, io::Format::kDat, options());
  const auto got = read_all(*r);
  EXPECT_EQ(got.batches.size(), 2U);
  EXPECT_EQ(got.last, io::ReadStatus::kError);
  ASSERT_EQ(r->errors().size(), 1U);
  const auto m = r->errors()[0].message();
  EXPECT_NE(m.find("scripted: at byte 0: expected a file libscripted can decode"), std::string::npos) << m;
  EXPECT_NE(m.find("crashed on it (SIGSEGV, signal 11) while the third batch"), std::string::npos) << m;
  expect_no_children();
}

TEST(HelperProcess, a_crash_at_open_is_an_input_error_naming_the_step) {
  const auto fds = open_fds();
  try {
    make_reader_in_helper(crash_at_open, bytes(), {}, io::Format::kDat, options());
    FAIL() << "expected an InputError";
  } catch (const horizon::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("libscripted crashed on it (SIGFPE, signal 8) while opening group events"),
              std::string::npos)
        << e.what();
  }
  expect_no_children();
  EXPECT_EQ(open_fds(), fds);
}

TEST(HelperProcess, the_readers_own_refusal_comes_through_unchanged) {
  EXPECT_THROW(
      {
        try {
          make_reader_in_helper(refuse, bytes(), {}, io::Format::kDat, options());
        } catch (const horizon::InputError& e) {
          EXPECT_STREQ(e.what(), "in-memory.bin: at byte 8: expected a scripted header");
          throw;
        }
      },
      horizon::InputError);
  expect_no_children();
}

TEST(HelperProcess, a_child_that_stops_making_progress_is_stopped_after_the_stall_timeout) {
  auto r = make_reader_in_helper(make_scripted, bytes(Third::kHang), {}, io::Format::kDat, options(300));
  const auto t0 = std::chrono::steady_clock::now();
  const auto got = read_all(*r);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(300));
  EXPECT_EQ(got.batches.size(), 2U);
  EXPECT_EQ(got.last, io::ReadStatus::kError);
  ASSERT_EQ(r->errors().size(), 1U);
  EXPECT_NE(r->errors()[0].expected.find("libscripted made no progress for 0.3 s while the third batch"),
            std::string::npos)
      << r->errors()[0].expected;
  expect_no_children();
}

TEST(HelperProcess, an_exception_in_the_child_is_an_error_saying_what_failed) {
  auto r = make_reader_in_helper(make_scripted, bytes(Third::kThrow), {}, io::Format::kDat, options());
  const auto got = read_all(*r);
  EXPECT_EQ(got.last, io::ReadStatus::kError);
  ASSERT_EQ(r->errors().size(), 1U);
  EXPECT_NE(r->errors()[0].expected.find("decoding it failed: std::bad_alloc"), std::string::npos)
      << r->errors()[0].expected;
}

TEST(HelperProcess, a_reader_closed_before_the_end_leaves_no_child_and_no_descriptor) {
  const auto fds = open_fds();
  for (int i = 0; i < 20; ++i) {  // the child would wait for an hour: closing must not wait for it
    auto r = make_reader_in_helper(make_scripted, bytes(Third::kHang), {}, io::Format::kDat, options());
    io::Batch b;
    EXPECT_EQ(r->next(b), io::ReadStatus::kOk);
  }
  expect_no_children();
  EXPECT_EQ(open_fds(), fds);
}

TEST(HelperProcess, a_helper_that_answered_a_file_serves_the_next_and_a_crashed_one_is_replaced) {
  io::detail::stop_idle_helpers();
  auto pid_of_a_read = [](Third third) {
    auto r = make_reader_in_helper(make_scripted, bytes(third), {}, io::Format::kDat, options());
    const auto pid = r->info().attributes.at("pid");
    read_all(*r);
    return pid;
  };
  const auto first = pid_of_a_read(Third::kEnd);
  EXPECT_NE(first, std::to_string(::getpid()));
  EXPECT_EQ(pid_of_a_read(Third::kFault), first);  // an error the reader reported: still fit
  EXPECT_EQ(pid_of_a_read(Third::kEnd), first);
  EXPECT_EQ(pid_of_a_read(Third::kCrash), first);  // it crashed on this one
  const auto second = pid_of_a_read(Third::kEnd);
  EXPECT_NE(second, first);
  // A refusal at open keeps it too; after 256 files it is replaced.
  EXPECT_THROW(make_reader_in_helper(refuse, bytes(), {}, io::Format::kDat, options()), horizon::InputError);
  EXPECT_EQ(pid_of_a_read(Third::kEnd), second);
  std::set<std::string> pids;
  for (int i = 0; i < 300; ++i) pids.insert(pid_of_a_read(Third::kEnd));
  EXPECT_EQ(pids.size(), 2U);
  expect_no_children();
}

}  // namespace
