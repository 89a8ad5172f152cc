// tests/fuzz/fuzz_trace.cpp — libFuzzer target: the trace reader behind `horizon trace`.
//
// parse_chrome_trace() (what read_chrome_trace() does after reading the file),
// then compute_budget(), format_budget() and budget_json(), exactly the path of
// `horizon trace FILE`. Checks: the reader returns or throws
// std::runtime_error naming the input (any other exception escapes and is a
// finding); every percentile row is ordered (p50 ≤ p90 ≤ p99 ≤ p99.9 ≤ max);
// an accepted trace of up to 256 spans over less than 2^40 ns, written back by
// write_chrome_trace() and read again, gives the same spans and metadata.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "horizon/runtime/trace_export.hpp"

namespace {

using namespace horizon::runtime;

constexpr const char* kSource = "fuzz-trace.json";

bool same(const Span& a, const Span& b) {
  return a.begin_ns == b.begin_ns && a.duration_ns == b.duration_ns && a.kind == b.kind && a.id == b.id &&
         a.packet_id == b.packet_id && a.payload == b.payload;
}

void check_rows(const std::vector<LatencyStats>& rows) {
  for (const LatencyStats& s : rows) {
    if (s.count == 0) continue;
    if (!(s.p50_ns <= s.p90_ns && s.p90_ns <= s.p99_ns && s.p99_ns <= s.p999_ns && s.p999_ns <= s.max_ns))
      __builtin_trap();
  }
}

void round_trip(const std::vector<Span>& spans, const TraceMeta& meta) {
  if (spans.empty() || spans.size() > 256) return;
  std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = std::numeric_limits<std::int64_t>::min();
  for (const Span& s : spans) {
    lo = std::min(lo, s.begin_ns);
    hi = std::max(hi, s.begin_ns);
  }
  if (static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) >= (std::uint64_t{1} << 40)) return;
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("horizon-fuzz-trace-" + std::to_string(::getpid()) + ".json");
  std::string error;
  if (write_chrome_trace(path, spans, meta, error)) return;  // the temp directory is not ours to test
  TraceMeta meta2;
  const std::vector<Span> back = read_chrome_trace(path, &meta2);  // must not throw: we wrote it
  std::filesystem::remove(path);
  if (back.size() != spans.size()) __builtin_trap();
  for (std::size_t i = 0; i < back.size(); ++i)
    if (!same(back[i], spans[i])) __builtin_trap();
  if (meta2.backend != meta.backend || meta2.trigger != meta.trigger || meta2.camera != meta.camera ||
      meta2.overwritten != meta.overwritten)
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<Span> spans;
  TraceMeta meta;
  try {
    spans = parse_chrome_trace(text, kSource, &meta);
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).find(kSource) == std::string_view::npos) __builtin_trap();  // names the file
    return 0;
  }
  const LatencyBudget b = compute_budget(spans);
  check_rows(b.stages);
  check_rows(b.end_to_end);
  (void)format_budget(b);
  (void)budget_json(b);
  round_trip(spans, meta);
  return 0;
}
