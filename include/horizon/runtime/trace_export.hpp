// horizon/runtime/trace_export.hpp — Chrome Trace Event JSON dump, reload, latency budget.
//
// write_chrome_trace() turns a TraceRing snapshot into Chrome Trace Event JSON
// (one track per stage, "X" complete events with packet id and payload in args,
// "C" counter events) that Perfetto and chrome://tracing open. read_chrome_trace()
// reads such a file back; compute_budget() turns spans into the per-stage and
// end-to-end latency table that `horizon trace` prints. Off the hot path: these
// allocate and do file IO.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

struct TraceMeta {
  std::string backend;  ///< reactor backend (epoll / io_uring)
  std::string trigger;  ///< control trigger (tick / packet)
  std::string camera;   ///< camera kind
  std::uint64_t overwritten = 0;
};

/// Throws UsageError when `path` cannot take a trace: a directory, an existing file that is
/// not a regular file (FIFO, device), a name in a folder that does not exist, or one of
/// `inputs` under any spelling (same device and inode: ./x, a symlink, a hard link). Start-up.
void check_trace_output(const std::filesystem::path& path, std::span<const std::filesystem::path> inputs = {});

/// Writes spans as Chrome Trace JSON to `path` (atomically: a temporary beside it, renamed
/// over it; an existing path that is not a regular file is refused, never replaced).
/// Returns an error naming the path on failure.
[[nodiscard]] std::error_code write_chrome_trace(const std::filesystem::path& path, const std::vector<Span>& spans,
                                                 const TraceMeta& meta, std::string& error);

/// Reads a file written by write_chrome_trace (other Chrome traces: only events
/// whose names are horizon stages/counters are kept). Throws InputError (a
/// std::runtime_error) naming the file on unreadable or malformed input.
std::vector<Span> read_chrome_trace(const std::filesystem::path& path, TraceMeta* meta = nullptr);
/// The same on JSON text already in memory; `source` names it in messages.
std::vector<Span> parse_chrome_trace(std::string_view json, const std::string& source, TraceMeta* meta = nullptr);

/// Percentiles of one latency series [ns].
struct LatencyStats {
  std::string name;
  std::size_t count = 0;
  double p50_ns = 0, p90_ns = 0, p99_ns = 0, p999_ns = 0, max_ns = 0, mean_ns = 0;
};

/// Fills stats from `values` (sorted in place). count = 0 when empty.
LatencyStats make_stats(std::string name, std::vector<double>& values);

struct LatencyBudget {
  std::vector<LatencyStats> stages;  ///< span durations per stage, in Stage order (count 0 if absent)
  std::vector<LatencyStats>
      end_to_end;  ///< usb→uart submit, usb→uart complete, camera→usb, camera→uart, usb→command, camera→command
  double drift_ppm = 0.0;  ///< camera clock drift from the camera→host mapping
  bool mapping_valid = false;
  std::size_t packets = 0;        ///< distinct packets with a usb_complete span
  std::size_t commands = 0;       ///< command spans (traces without that stage: uart_submit spans)
  std::size_t command_spans = 0;  ///< command spans: one per control command, whatever the motor sink
  std::size_t uart_submits = 0;   ///< uart_submit spans (frames handed to the UART, the safe zero frames too)
};

/// Per-stage durations and end-to-end latencies. End to end follows packet ids:
/// usb_complete(begin) of packet P → command(end) / uart_submit(end) /
/// uart_complete(end) of the first command carrying P (usb→command is what the
/// run's summary reports as "USB arrival -> command", for every motor sink). camera→* uses the min-envelope
/// ClockMapping of (usb_complete payload = newest event t_us, usb_complete begin).
LatencyBudget compute_budget(const std::vector<Span>& spans);

/// Human-readable table.
std::string format_budget(const LatencyBudget& b);
/// JSON object (as text).
std::string budget_json(const LatencyBudget& b);

}  // namespace horizon::runtime
