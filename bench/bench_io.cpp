// bench/bench_io.cpp — throughput of the DAVIS wire decoder, every file reader,
// the AEDAT 4.0 writer and `horizon replay --pace max` end to end.
//
// Counters: items_per_second = events/s, bytes_per_second = input bytes/s.
// Real recordings come from ../shared/data (benchmarks skip when absent).
// Targets (issue 3): wire decoder ≥ 50 M events/s, replay ≥ 20 M events/s.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <vector>

#include "cli/io_replay.hpp"
#include "horizon/estimate/horizon_estimator.hpp"
#include "horizon/io/aedat4_writer.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/writer.hpp"
#include "horizon/protocol/davis_wire.hpp"

namespace {

namespace fs = std::filesystem;
using horizon::events::Event;

std::vector<Event> synthetic(std::size_t n) {
  // A DAVIS-like stream: bursts on a few rows, time advancing ~1 µs per 10 events.
  std::mt19937_64 rng(42);
  std::vector<Event> v(n);
  std::int64_t t = 1'000'000;
  int y = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = rng();
    if (r % 10 == 0) ++t;
    if (r % 4 == 0) y = static_cast<int>((r >> 8) % 180);
    v[i] = {t, static_cast<std::int16_t>((r >> 20) % 240), static_cast<std::int16_t>(y),
            static_cast<std::uint8_t>((r >> 40) & 1)};
  }
  return v;
}

const std::vector<std::byte>& wire_stream() {
  static const std::vector<std::byte> s = [] {
    const auto ev = synthetic(2'000'000);
    horizon::protocol::DavisWireEncoder enc;
    std::vector<std::byte> out(ev.size() * 8 + 4096);
    const auto r = enc.encode(std::span<const Event>(ev), std::span<std::byte>(out));
    out.resize(r.bytes_written);
    return out;
  }();
  return s;
}

void BM_WireDecode(benchmark::State& state) {
  const auto& s = wire_stream();
  const auto transfer = static_cast<std::size_t>(state.range(0));
  std::vector<Event> out(transfer / 2 + 2);
  std::uint64_t events = 0;
  for (auto _ : state) {
    horizon::protocol::DavisWireDecoder dec(240, 180);
    for (std::size_t at = 0; at < s.size(); at += transfer) {
      const auto r = dec.decode(std::span<const std::byte>(s.data() + at, std::min(transfer, s.size() - at)),
                                std::span<Event>(out));
      events += r.events;
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * s.size()));
}
BENCHMARK(BM_WireDecode)->Arg(512)->Arg(8192)->Unit(benchmark::kMillisecond);

void BM_WireEncode(benchmark::State& state) {
  const auto ev = synthetic(1'000'000);
  std::vector<std::byte> out(ev.size() * 8 + 4096);
  for (auto _ : state) {
    horizon::protocol::DavisWireEncoder enc;
    const auto r = enc.encode(std::span<const Event>(ev), std::span<std::byte>(out));
    benchmark::DoNotOptimize(r.bytes_written);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ev.size()));
}
BENCHMARK(BM_WireEncode)->Unit(benchmark::kMillisecond);

// CRC-32 of capture chunks (slicing-by-16): bytes/s.
void BM_Crc32(benchmark::State& state) {
  std::vector<std::byte> buf(static_cast<std::size_t>(state.range(0)));
  std::mt19937_64 rng(1);
  for (auto& b : buf) b = static_cast<std::byte>(rng() & 0xFF);
  for (auto _ : state) benchmark::DoNotOptimize(horizon::io::crc32(buf));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * buf.size()));
}
BENCHMARK(BM_Crc32)->Arg(4096)->Arg(1 << 20);

fs::path data(const char* rel) { return fs::path(HORIZON_SHARED_DATA_DIR) / rel; }

// Every event of one file per iteration through `read(reader, batch)`: EventReader::next
// (a Batch copy) or EventReader::next_view (what the replay loop calls: no copy for captures).
template <typename BatchT, typename Read>
void read_bench(benchmark::State& state, const fs::path& p, Read read) {
  if (!fs::exists(p)) {
    state.SkipWithError("recording absent");
    return;
  }
  std::uint64_t events = 0;
  BatchT b;
  for (auto _ : state) {
    auto r = horizon::io::open_reader(p);
    while (read(*r, b) == horizon::io::ReadStatus::kOk) events += b.events.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
  const auto bytes = fs::is_directory(p) ? 0 : fs::file_size(p);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

void read_file_bench(benchmark::State& state, const fs::path& p) {
  read_bench<horizon::io::Batch>(state, p, [](auto& r, auto& b) { return r.next(b); });
}

void read_view_bench(benchmark::State& state, const fs::path& p) {
  read_bench<horizon::io::BatchView>(state, p, [](auto& r, auto& b) { return r.next_view(b); });
}

const fs::path& generated(const char* what) {
  // Files for formats without a real recording, written once into the temp dir.
  static const fs::path dir = [] {
    auto d = fs::temp_directory_path() / ("horizon_bench_io_" + std::to_string(::getpid()));
    fs::create_directories(d);
    const auto ev = synthetic(1'000'000);
    horizon::io::Aedat4WriterOptions o;
    o.packet_events = 8192;
    horizon::io::Aedat4Writer w(d / "synthetic.aedat4", o);
    w.write(ev);
    w.close();
    horizon::io::CaptureHeader h;
    horizon::io::CaptureWriter c(d / "synthetic.hcap", h, {false, 3, 1 << 20});
    horizon::io::CaptureWriter cz(d / "synthetic_zstd.hcap", h, {true, 3, 1 << 20});
    horizon::protocol::DavisWireEncoder enc;
    std::vector<std::byte> buf(8192);
    std::span<const Event> rest(ev);
    std::int64_t arrival = 0;
    while (!rest.empty()) {
      const auto r = enc.encode(rest, std::span<std::byte>(buf));
      c.write_transfer(arrival, std::span<const std::byte>(buf.data(), r.bytes_written));
      cz.write_transfer(arrival, std::span<const std::byte>(buf.data(), r.bytes_written));
      arrival += 125'000;
      rest = rest.subspan(r.items_consumed);
    }
    c.close();
    cz.close();
    // The new readers: ROS 2 bags (MCAP zstd / lz4 / none, sqlite3) in libcaer and evt3, HDF5,
    // AEDAT 2.0 from horizon's writer, and DAT (8-byte records written here).
    struct G {
      horizon::io::OutputFormat f;
      const char* name;
      const char* layout;
      const char* codec;
    };
    for (const G g : {G{horizon::io::OutputFormat::kRosBag2Mcap, "libcaer_zstd.mcap", "libcaer", "zstd"},
                      G{horizon::io::OutputFormat::kRosBag2Mcap, "libcaer_lz4.mcap", "libcaer", "lz4"},
                      G{horizon::io::OutputFormat::kRosBag2Mcap, "libcaer_none.mcap", "libcaer", "none"},
                      G{horizon::io::OutputFormat::kRosBag2Mcap, "evt3_zstd.mcap", "evt3", "zstd"},
                      G{horizon::io::OutputFormat::kRosBag2Sqlite, "libcaer.db3", "libcaer", ""},
                      G{horizon::io::OutputFormat::kHdf5, "events.h5", "", ""},
                      G{horizon::io::OutputFormat::kAedat2, "davis.aedat", "davis", ""}}) {
      horizon::io::WriterOptions wo;
      wo.geometry = {240, 180};
      wo.layout = g.layout;
      wo.codec = g.codec;
      auto out = horizon::io::open_writer(g.f, d / g.name, wo);
      for (std::size_t i = 0; i < ev.size(); i += 65536)
        out->write(std::span(ev).subspan(i, std::min<std::size_t>(65536, ev.size() - i)), {}, {},
                   horizon::events::kUnknownHostTime);
      out->close();
    }
    {
      std::vector<std::byte> dat;
      const std::string head = "% Data file containing CD events\n% Version 2\n% Width 240\n% Height 180\n";
      for (char ch : head) dat.push_back(static_cast<std::byte>(ch));
      dat.push_back(std::byte{12});
      dat.push_back(std::byte{8});
      for (const auto& e : ev) {
        const auto t = static_cast<std::uint32_t>(e.t_us);
        const std::uint32_t a = static_cast<std::uint32_t>(e.x) | (static_cast<std::uint32_t>(e.y) << 14) |
                                (static_cast<std::uint32_t>(e.polarity) << 28);
        const auto at = dat.size();
        dat.resize(at + 8);
        std::memcpy(dat.data() + at, &t, 4);
        std::memcpy(dat.data() + at + 4, &a, 4);
      }
      std::FILE* f = std::fopen((d / "events.dat").c_str(), "wb");
      std::fwrite(dat.data(), 1, dat.size(), f);
      std::fclose(f);
    }
    return d;
  }();
  static fs::path p;
  p = dir / what;
  return p;
}

void register_readers() {
  struct F {
    const char* name;
    fs::path path;
  };
  const F files[] = {
      {"aedat2_davis240c", data("davis240c/IMU_translBoxes.aedat")},
      {"aedat2_dvs128", data("dvs128/DVS128-2017-03-21T16-00-20-0700-0.aedat")},
      {"aedat4_dvxplorer_lz4", data("dvxplorer/sample.aedat4")},
      {"aedat4_davis346_lz4", data("davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4")},
      {"ecd_text", data("ecd-text/boxes_rotation/events.txt")},
      {"evt2", data("prophesee/evt2_sample.raw")},
      {"evt3", data("prophesee/evt3_sample.raw")},
      {"rosbag2_libcaer", data("ros2-bag/libcaer_rollover_0.db3")},
  };
  for (const auto& f : files)
    benchmark::RegisterBenchmark((std::string("BM_Read/") + f.name).c_str(), [p = f.path](benchmark::State& s) {
      read_file_bench(s, p);
    })->Unit(benchmark::kMillisecond);
  for (const char* g :
       {"synthetic.aedat4", "synthetic.hcap", "synthetic_zstd.hcap", "libcaer_zstd.mcap", "libcaer_lz4.mcap",
        "libcaer_none.mcap", "evt3_zstd.mcap", "libcaer.db3", "events.h5", "davis.aedat", "events.dat"}) {
    auto* b = benchmark::RegisterBenchmark((std::string("BM_Read/generated_") + g).c_str(),
                                           [g](benchmark::State& s) { read_file_bench(s, generated(g)); });
    b->Unit(benchmark::kMillisecond);
    // HDF5 decodes in a helper process, whose CPU time is not this process's: events per
    // wall-clock second (run under `taskset -c 0` for one core, parent and child on it).
    if (std::string_view(g).ends_with(".h5")) b->UseRealTime();
  }
  for (const char* g : {"synthetic.hcap", "synthetic_zstd.hcap"})
    benchmark::RegisterBenchmark((std::string("BM_ReadView/generated_") + g).c_str(), [g](benchmark::State& s) {
      read_view_bench(s, generated(g));
    })->Unit(benchmark::kMillisecond);
}

void BM_Aedat4Write(benchmark::State& state) {
  const auto ev = synthetic(1'000'000);
  const auto p = fs::temp_directory_path() / ("horizon_bench_write_" + std::to_string(::getpid()) + ".aedat4");
  for (auto _ : state) {
    horizon::io::Aedat4WriterOptions o;
    o.codec = static_cast<horizon::io::Aedat4Codec>(state.range(0));
    horizon::io::Aedat4Writer w(p, o);
    w.write(ev);
    w.close();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ev.size()));
}
BENCHMARK(BM_Aedat4Write)->Arg(0)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

// `horizon replay FILE --pace max` without the CSV/JSON output: read + estimator + 1 kHz ticks.
void replay_bench(benchmark::State& state, const fs::path& p, horizon::estimate::Mode mode) {
  if (!fs::exists(p)) {
    state.SkipWithError("recording absent");
    return;
  }
  std::uint64_t events = 0;
  for (auto _ : state) {
    auto r = horizon::io::open_reader(p);
    horizon::estimate::EstimatorConfig cfg;
    cfg.mode = mode;
    cfg.geometry = r->info().geometry;
    horizon::estimate::HorizonEstimator est(cfg);
    const auto s = horizon::cli::run_replay(*r, est, 1000, false);
    events += s.events;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
}

void register_replays() {
  using horizon::estimate::Mode;
  const auto wheel = data("davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4");
  benchmark::RegisterBenchmark("BM_ReplayMax/davis346_wheel_paper", [wheel](benchmark::State& s) {
    replay_bench(s, wheel, Mode::kPaper);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_ReplayMax/davis346_wheel_refined", [wheel](benchmark::State& s) {
    replay_bench(s, wheel, Mode::kRefined);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_ReplayMax/synthetic_capture_paper", [](benchmark::State& s) {
    replay_bench(s, generated("synthetic.hcap"), Mode::kPaper);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_ReplayMax/synthetic_zstd_capture_paper", [](benchmark::State& s) {
    replay_bench(s, generated("synthetic_zstd.hcap"), Mode::kPaper);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_ReplayMax/synthetic_aedat4_paper", [](benchmark::State& s) {
    replay_bench(s, generated("synthetic.aedat4"), Mode::kPaper);
  })->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  register_readers();
  register_replays();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
