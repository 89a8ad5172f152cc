// tests/io/test_util.hpp — helpers shared by the io tests: temp files, readers to vectors,
// recordings written in batches and read back.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "byte_builder.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/writer.hpp"

namespace iotest {

namespace fs = std::filesystem;
using horizon::events::Event;

inline fs::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path d = fs::temp_directory_path() / ("horizon_io_test_" + std::to_string(::getpid())) /
               (std::string(info->test_suite_name()) + "." + info->name());
  fs::create_directories(d);
  return d;
}

inline void write_file(const fs::path& p, const std::vector<std::byte>& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
inline void write_file(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}
inline std::vector<std::byte> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::byte> b(c.size());
  std::memcpy(b.data(), c.data(), c.size());
  return b;
}

struct ReadAll {
  std::vector<Event> events;
  std::vector<horizon::io::ImuSample> imu;
  std::vector<horizon::io::TriggerEvent> triggers;
  std::vector<std::int64_t> arrivals;
  horizon::io::ReadStatus last = horizon::io::ReadStatus::kEnd;
};

inline ReadAll read_all(horizon::io::EventReader& r) {
  ReadAll a;
  horizon::io::Batch b;
  for (;;) {
    a.last = r.next(b);
    if (a.last != horizon::io::ReadStatus::kOk) break;
    a.events.insert(a.events.end(), b.events.begin(), b.events.end());
    a.imu.insert(a.imu.end(), b.imu.begin(), b.imu.end());
    a.triggers.insert(a.triggers.end(), b.triggers.begin(), b.triggers.end());
    a.arrivals.push_back(b.arrival_ns);
  }
  return a;
}

inline std::vector<Event> random_events(std::size_t n, int w, int h, std::uint64_t seed, std::int64_t t0 = 1000) {
  std::mt19937_64 rng(seed);
  std::vector<Event> v;
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = rng();
    if (r % 3 == 0) t += static_cast<std::int64_t>(r % 50);
    v.push_back({t, static_cast<std::int16_t>((r >> 8) % static_cast<unsigned>(w)),
                 static_cast<std::int16_t>((r >> 24) % static_cast<unsigned>(h)),
                 static_cast<std::uint8_t>((r >> 40) & 1)});
  }
  return v;
}

/// A whole recording in memory.
struct Recording {
  horizon::events::SensorGeometry geometry{240, 180};
  std::vector<Event> events;
  std::vector<horizon::io::ImuSample> imu;
  std::vector<horizon::io::TriggerEvent> triggers;
};

/// IMU samples from `from` (every `step_us`, before `to`) with values on jAER's AEDAT 2.0 grid
/// (k/8192 g, k/65.5 °/s, k/340 + 35 °C), so that every format, AEDAT 2.0's int16 words
/// included, holds them exactly.
inline std::vector<horizon::io::ImuSample> grid_imu(std::int64_t from, std::int64_t to, std::int64_t step_us,
                                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<horizon::io::ImuSample> v;
  for (std::int64_t t = from; t < to; t += step_us) {
    horizon::io::ImuSample s;
    s.t_us = t;
    for (std::size_t k = 0; k < 3; ++k) {
      s.accel_g[k] = static_cast<float>(static_cast<int>(rng() % 60000) - 30000) / 8192.0f;
      s.gyro_dps[k] = static_cast<float>(static_cast<double>(static_cast<int>(rng() % 60000) - 30000) / 65.5);
    }
    s.temperature_c = static_cast<float>(static_cast<double>(static_cast<int>(rng() % 2000) - 1000) / 340.0 + 35.0);
    v.push_back(s);
  }
  return v;
}

/// Feeds a recording to a writer in batches of `batch` events, each with the IMU samples and
/// triggers of its time span, and closes it.
inline void write_batches(horizon::io::RecordingWriter& w, const Recording& r, std::size_t batch) {
  std::size_t j = 0, k = 0;
  for (std::size_t i = 0; i < r.events.size(); i += batch) {
    const std::size_t e = std::min(r.events.size(), i + batch);
    const std::int64_t until = e == r.events.size() ? INT64_MAX : r.events[e].t_us;
    std::size_t j1 = j, k1 = k;
    while (j1 < r.imu.size() && r.imu[j1].t_us < until) ++j1;
    while (k1 < r.triggers.size() && r.triggers[k1].t_us < until) ++k1;
    w.write(std::span(r.events).subspan(i, e - i), std::span(r.imu).subspan(j, j1 - j),
            std::span(r.triggers).subspan(k, k1 - k), horizon::events::kUnknownHostTime);
    j = j1;
    k = k1;
  }
  w.close();
}

/// Everything a reader gives, which must read to its end without an error.
inline Recording read_recording(horizon::io::EventReader& r) {
  auto a = read_all(r);
  EXPECT_EQ(a.last, horizon::io::ReadStatus::kEnd) << r.info().file;
  EXPECT_TRUE(r.errors().empty()) << r.info().file << ": " << (r.errors().empty() ? "" : r.errors()[0].message());
  Recording out;
  out.geometry = r.info().geometry;
  out.events = std::move(a.events);
  out.imu = std::move(a.imu);
  out.triggers = std::move(a.triggers);
  return out;
}

using Bytes = horizon::test::ByteBuilder;

/// Writes `transfers` to a capture at p, transfer i arriving at t0 + step·i [ns].
inline void write_capture(const fs::path& p, const std::vector<std::vector<std::byte>>& transfers,
                          const horizon::io::CaptureWriterOptions& o, const horizon::io::CaptureHeader& header = {},
                          std::int64_t t0 = 0, std::int64_t step = 1) {
  horizon::io::CaptureWriter w(p, header, o);
  for (std::size_t i = 0; i < transfers.size(); ++i)
    w.write_transfer(t0 + step * static_cast<std::int64_t>(i), transfers[i]);
  w.close();
}

}  // namespace iotest
