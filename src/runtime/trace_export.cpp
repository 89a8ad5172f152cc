// src/runtime/trace_export.cpp — Chrome Trace JSON writer/reader and latency budget.
#include "horizon/runtime/trace_export.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <unordered_map>

#include "horizon/error.hpp"
#include "horizon/io/safe_output.hpp"
#include "horizon/runtime/clock_mapping.hpp"

namespace horizon::runtime {
namespace {

constexpr int kCounterTid = 100;

std::error_code& ec_ignored() {
  thread_local std::error_code ec;
  return ec;
}

std::string json_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

void check_trace_output(const std::filesystem::path& path, std::span<const std::filesystem::path> inputs) {
  for (const auto& in : inputs)
    if (io::same_file(path, in))
      throw UsageError(fmt::format("trace file '{}': is the input '{}' (same file); refusing to write over an input",
                                   path.string(), in.string()));
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(st))
    throw UsageError(fmt::format("trace file '{}': is a directory, expected a file name", path.string()));
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw UsageError(
        fmt::format("trace file '{}': is not a regular file (a FIFO, socket or device); the trace is "
                    "written beside it and renamed over it, which only a regular file allows",
                    path.string()));
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  if (!std::filesystem::is_directory(dir, ec))
    throw UsageError(fmt::format("trace file '{}': directory '{}' does not exist", path.string(), dir.string()));
}

std::error_code write_chrome_trace(const std::filesystem::path& path, const std::vector<Span>& spans,
                                   const TraceMeta& meta, std::string& error) {
  // Only a regular file (or a new name) is replaced: renaming over a device or FIFO would
  // replace the node itself.
  {
    std::error_code sec;
    const auto st = std::filesystem::status(path, sec);
    if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) {
      error = fmt::format("trace file '{}' is not a regular file; not replaced", path.string());
      return std::make_error_code(std::errc::invalid_argument);
    }
  }
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict overlap for "." + string.
  std::string name(1, '.');
  name.append(path.filename().string()).append(".horizon-tmp-XXXXXX");
  std::string tmpl = (dir / name).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    const std::error_code ec(errno, std::generic_category());
    error = fmt::format("cannot write trace file '{}': cannot create a temporary beside it: {}", path.string(),
                        ec.message());
    return ec;
  }
  ::fchmod(fd, 0644);  // mkstemp makes 0600; umask() cannot be read without changing it (dump thread)
  const std::filesystem::path tmp = tmpl;
  std::FILE* f = ::fdopen(fd, "w");
  if (f == nullptr) {
    const std::error_code ec(errno, std::generic_category());
    ::close(fd);
    std::filesystem::remove(tmp, ec_ignored());
    error = fmt::format("cannot write trace file '{}': {}", tmp.string(), ec.message());
    return ec;
  }
  std::int64_t base_ns = std::numeric_limits<std::int64_t>::max();
  for (const Span& s : spans) base_ns = std::min(base_ns, s.begin_ns);
  if (spans.empty()) base_ns = 0;

  fmt::print(f,
             "{{\"displayTimeUnit\":\"ns\",\"otherData\":{{\"format\":\"horizon-trace\",\"version\":1,"
             "\"base_ns\":{},\"backend\":\"{}\",\"trigger\":\"{}\",\"camera\":\"{}\",\"overwritten\":{}}},\n"
             "\"traceEvents\":[\n",
             base_ns, json_escape(meta.backend), json_escape(meta.trigger), json_escape(meta.camera), meta.overwritten);
  fmt::print(f, "{{\"ph\":\"M\",\"pid\":1,\"name\":\"process_name\",\"args\":{{\"name\":\"horizon daemon\"}}}}");
  for (std::size_t i = 0; i < kStageCount; ++i) {
    fmt::print(f, ",\n{{\"ph\":\"M\",\"pid\":1,\"tid\":{},\"name\":\"thread_name\",\"args\":{{\"name\":\"{}\"}}}}",
               i + 1, stage_name(static_cast<Stage>(i)));
    fmt::print(f,
               ",\n{{\"ph\":\"M\",\"pid\":1,\"tid\":{},\"name\":\"thread_sort_index\",\"args\":{{\"sort_index\":{}}}}}",
               i + 1, i);
  }
  for (const Span& s : spans) {
    const std::int64_t rel = s.begin_ns - base_ns;
    // µs with ns precision: Chrome's unit is µs.
    if (s.kind == 0) {
      fmt::print(f,
                 ",\n{{\"ph\":\"X\",\"pid\":1,\"tid\":{},\"name\":\"{}\",\"ts\":{}.{:03},\"dur\":{}.{:03},"
                 "\"args\":{{\"packet\":{},\"payload\":{}}}}}",
                 s.id + 1, stage_name(static_cast<Stage>(s.id)), rel / 1000, rel % 1000, s.duration_ns / 1000,
                 s.duration_ns % 1000, s.packet_id, s.payload);
    } else {
      fmt::print(f,
                 ",\n{{\"ph\":\"C\",\"pid\":1,\"tid\":{},\"name\":\"{}\",\"ts\":{}.{:03},\"args\":{{\"value\":{}}}}}",
                 kCounterTid, counter_name(static_cast<Counter>(s.id)), rel / 1000, rel % 1000, s.payload);
    }
  }
  fmt::print(f, "\n]}}\n");
  const bool ok = std::fflush(f) == 0 && std::ferror(f) == 0;
  const int write_errno = errno;
  if (std::fclose(f) != 0 || !ok) {
    const std::error_code ec(ok ? errno : write_errno, std::generic_category());
    std::filesystem::remove(tmp, ec_ignored());
    error = fmt::format("error writing trace file '{}': {}", tmp.string(), ec.message());
    return ec;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) error = fmt::format("cannot rename '{}' to '{}': {}", tmp.string(), path.string(), ec.message());
  return ec;
}

std::vector<Span> read_chrome_trace(const std::filesystem::path& path, TraceMeta* meta) {
  // Checked before opening: opening a FIFO blocks until a writer comes, a directory or a
  // device (/dev/zero never ends) is no trace.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st))
    throw InputError(
        fmt::format("cannot open trace file '{}': {}", path.string(), ec ? ec.message() : std::string("no such file")));
  if (std::filesystem::is_directory(st))
    throw InputError(
        fmt::format("trace file '{}' is a directory, expected a file written by horizon run --trace", path.string()));
  if (!std::filesystem::is_regular_file(st))
    throw InputError(fmt::format("trace file '{}' is not a regular file (a FIFO, socket or device)", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot open trace file '{}'", path.string()));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(fmt::format("cannot read trace file '{}'", path.string()));
  return parse_chrome_trace(text, path.string(), meta);
}

std::vector<Span> parse_chrome_trace(std::string_view text, const std::string& source, TraceMeta* meta) {
  const std::filesystem::path path(source);  // names the input in messages
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("'{}' is not valid JSON: {}", path.string(), e.what()));
  }
  const nlohmann::json* events = nullptr;
  if (j.is_object() && j.contains("traceEvents") && j["traceEvents"].is_array()) {
    events = &j["traceEvents"];
  } else if (j.is_array()) {
    events = &j;
  } else {
    throw InputError(fmt::format("'{}': no traceEvents array (not a Chrome trace)", path.string()));
  }
  // Every field is checked before use: a wrong type, a non-finite or negative
  // duration, or a time beyond ±2^60 ns (±36 years, so that no sum or
  // difference of two times can overflow) is an error naming the event.
  constexpr double kMaxAbsNs = 1152921504606846976.0;  // 2^60
  const auto fail = [&](const std::string& where, const std::string& what) -> void {
    throw InputError(fmt::format("'{}': {}: {}", path.string(), where, what));
  };
  const auto get_int = [&](const nlohmann::json& v, const std::string& where, const char* key) -> std::int64_t {
    if (!v.is_number_integer() ||
        (v.is_number_unsigned() &&
         v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())))
      fail(where, fmt::format("'{}' is not an integer", key));
    return v.get<std::int64_t>();
  };
  const auto get_uint = [&](const nlohmann::json& v, const std::string& where, const char* key) -> std::uint64_t {
    if (!v.is_number_unsigned()) fail(where, fmt::format("'{}' is not a non-negative integer", key));
    return v.get<std::uint64_t>();
  };
  const auto get_string = [&](const nlohmann::json& v, const std::string& where, const char* key) -> std::string {
    if (!v.is_string()) fail(where, fmt::format("'{}' is not a string", key));
    return v.get<std::string>();
  };
  // A time in µs (Chrome's unit) → ns, finite and within ±2^60 ns.
  const auto get_ns = [&](const nlohmann::json& v, const std::string& where, const char* key) -> std::int64_t {
    if (!v.is_number()) fail(where, fmt::format("'{}' is not a number", key));
    const double ns = v.get<double>() * 1000.0;
    if (!std::isfinite(ns) || std::abs(ns) > kMaxAbsNs)
      fail(where, fmt::format("'{}' = {} µs is out of range (±2^60 ns)", key, v.dump()));
    return static_cast<std::int64_t>(std::llround(ns));
  };

  std::int64_t base_ns = 0;
  if (j.is_object() && j.contains("otherData") && j["otherData"].is_object()) {
    const auto& od = j["otherData"];
    if (od.contains("base_ns")) {
      base_ns = get_int(od["base_ns"], "otherData", "base_ns");
      if (std::abs(static_cast<double>(base_ns)) > kMaxAbsNs) fail("otherData", "'base_ns' is out of range (±2^60 ns)");
    }
    TraceMeta m;
    if (od.contains("backend")) m.backend = get_string(od["backend"], "otherData", "backend");
    if (od.contains("trigger")) m.trigger = get_string(od["trigger"], "otherData", "trigger");
    if (od.contains("camera")) m.camera = get_string(od["camera"], "otherData", "camera");
    if (od.contains("overwritten")) m.overwritten = get_uint(od["overwritten"], "otherData", "overwritten");
    if (meta != nullptr) *meta = m;
  }
  std::vector<Span> spans;
  spans.reserve(events->size());
  std::size_t index = 0;
  for (const auto& e : *events) {
    std::string where = fmt::format("traceEvents[{}]", index++);
    if (!e.is_object()) fail(where, "not an object");
    if (!e.contains("ph")) fail(where, "no 'ph' (event type)");
    const std::string ph = get_string(e["ph"], where, "ph");
    if (ph != "X" && ph != "C") continue;  // metadata, instant, flow ... events: not horizon spans
    if (!e.contains("name")) fail(where, "no 'name'");
    const std::string name = get_string(e["name"], where, "name");
    where += fmt::format(" ('{}')", name);
    const auto st = stage_from_name(name);
    const auto c = counter_from_name(name);
    if (ph == "X" ? !st : !c) continue;  // another program's event
    if (!e.contains("ts")) fail(where, "has no numeric ts");
    Span s;
    s.begin_ns = base_ns + get_ns(e["ts"], where, "ts");
    const nlohmann::json* args = nullptr;
    if (e.contains("args")) {
      args = &e["args"];
      if (!args->is_object()) fail(where, "'args' is not an object");
    }
    if (ph == "X") {
      s.kind = 0;
      s.id = static_cast<std::uint8_t>(*st);
      if (e.contains("dur")) {
        const std::int64_t d = get_ns(e["dur"], where, "dur");
        if (d < 0) fail(where, fmt::format("negative 'dur' {}", e["dur"].dump()));
        s.duration_ns = static_cast<std::uint32_t>(std::min<std::int64_t>(d, 0xFFFFFFFFLL));  // saturated
      }
      if (args != nullptr && args->contains("packet")) s.packet_id = get_uint((*args)["packet"], where, "packet");
      if (args != nullptr && args->contains("payload")) s.payload = get_int((*args)["payload"], where, "payload");
    } else {
      s.kind = 1;
      s.id = static_cast<std::uint8_t>(*c);
      if (args != nullptr && args->contains("value")) s.payload = get_int((*args)["value"], where, "value");
    }
    spans.push_back(s);
  }
  std::stable_sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.begin_ns < b.begin_ns; });
  return spans;
}

LatencyStats make_stats(std::string name, std::vector<double>& v) {
  LatencyStats s;
  s.name = std::move(name);
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto q = [&](double p) {
    const double pos = p * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    const double frac = pos - static_cast<double>(lo);
    return v[lo] + (v[hi] - v[lo]) * frac;
  };
  s.p50_ns = q(0.5);
  s.p90_ns = q(0.9);
  s.p99_ns = q(0.99);
  s.p999_ns = q(0.999);
  s.max_ns = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean_ns = sum / static_cast<double>(v.size());
  return s;
}

LatencyBudget compute_budget(const std::vector<Span>& spans) {
  LatencyBudget b;
  std::vector<std::vector<double>> per_stage(kStageCount);
  struct Packet {
    std::int64_t arrival_ns = 0;
    std::int64_t t_us = events::kUnknownHostTime;
    bool submitted = false;
    bool completed = false;
    bool commanded = false;
  };
  std::unordered_map<std::uint64_t, Packet> packets;
  // A camera time beyond ±2^50 µs (35 years) cannot come from a camera: treated
  // as unknown, so that the mapping's sums and differences stay in range.
  const auto camera_us = [](std::int64_t payload) {
    constexpr std::int64_t kMaxAbsUs = std::int64_t{1} << 50;
    return payload >= -kMaxAbsUs && payload <= kMaxAbsUs ? payload : events::kUnknownHostTime;
  };
  std::int64_t t_min = std::numeric_limits<std::int64_t>::max(), t_max = std::numeric_limits<std::int64_t>::min();
  for (const Span& s : spans) {
    if (s.kind != 0 || s.id >= kStageCount) continue;
    per_stage[s.id].push_back(static_cast<double>(s.duration_ns));
    if (static_cast<Stage>(s.id) == Stage::kUsbComplete && s.packet_id != 0) {
      auto [it, inserted] = packets.try_emplace(s.packet_id);
      if (inserted) {
        it->second.arrival_ns = s.begin_ns;
        it->second.t_us = camera_us(s.payload);
        if (it->second.t_us != events::kUnknownHostTime) {
          t_min = std::min(t_min, it->second.t_us);
          t_max = std::max(t_max, it->second.t_us);
        }
      }
    }
  }
  for (std::size_t i = 0; i < kStageCount; ++i)
    b.stages.push_back(make_stats(std::string(stage_name(static_cast<Stage>(i))), per_stage[i]));
  b.packets = packets.size();

  // Camera → host mapping over the whole trace: ~60 min-filter buckets.
  const std::int64_t range = t_max > t_min ? t_max - t_min : 1;
  ClockMapping mapping(std::max<std::int64_t>(1000, range / 60 + 1), ClockMapping::kMaxBuckets);
  for (const Span& s : spans)
    if (s.kind == 0 && static_cast<Stage>(s.id) == Stage::kUsbComplete && s.packet_id != 0 &&
        camera_us(s.payload) != events::kUnknownHostTime)
      mapping.add(s.payload, s.begin_ns);
  b.mapping_valid = mapping.valid();
  b.drift_ppm = mapping.drift_ppm();

  std::vector<double> usb_submit, usb_complete, cam_usb, cam_uart, usb_command, cam_command;
  for (const auto& [id, p] : packets)
    if (b.mapping_valid && p.t_us != events::kUnknownHostTime)
      cam_usb.push_back(static_cast<double>(p.arrival_ns) - static_cast<double>(mapping.to_host_ns(p.t_us)));
  for (const Span& s : spans) {
    if (s.kind != 0) continue;
    const auto st = static_cast<Stage>(s.id);
    if (st != Stage::kUartSubmit && st != Stage::kUartComplete && st != Stage::kCommand) continue;
    if (st == Stage::kUartSubmit) ++b.uart_submits;
    if (st == Stage::kCommand) ++b.command_spans;
    if (s.packet_id == 0) continue;
    auto it = packets.find(s.packet_id);
    if (it == packets.end()) continue;
    Packet& p = it->second;
    const std::int64_t end = s.begin_ns + static_cast<std::int64_t>(s.duration_ns);
    if (st == Stage::kCommand) {
      if (!p.commanded) {  // the first command that depends on the packet, as the run's summary counts it
        p.commanded = true;
        usb_command.push_back(static_cast<double>(end - p.arrival_ns));
        if (b.mapping_valid && p.t_us != events::kUnknownHostTime)
          cam_command.push_back(static_cast<double>(end) - static_cast<double>(mapping.to_host_ns(p.t_us)));
      }
    } else if (st == Stage::kUartSubmit && !p.submitted) {
      p.submitted = true;
      usb_submit.push_back(static_cast<double>(end - p.arrival_ns));
      if (b.mapping_valid && p.t_us != events::kUnknownHostTime)
        cam_uart.push_back(static_cast<double>(end) - static_cast<double>(mapping.to_host_ns(p.t_us)));
    } else if (st == Stage::kUartComplete && !p.completed) {
      p.completed = true;
      usb_complete.push_back(static_cast<double>(end - p.arrival_ns));
    }
  }
  b.end_to_end.push_back(make_stats("usb_arrival->uart_submit", usb_submit));
  b.end_to_end.push_back(make_stats("usb_arrival->uart_complete", usb_complete));
  b.end_to_end.push_back(make_stats("camera->usb_arrival (excess over min)", cam_usb));
  b.end_to_end.push_back(make_stats("camera->uart_submit (excess over min)", cam_uart));
  b.end_to_end.push_back(make_stats("usb_arrival->command", usb_command));
  b.end_to_end.push_back(make_stats("camera->command (excess over min)", cam_command));
  // Traces written before the command stage existed: their UART frames are the commands.
  b.commands = b.command_spans > 0 ? b.command_spans : b.uart_submits;
  return b;
}

std::string format_budget(const LatencyBudget& b) {
  std::string out;
  const auto row = [&](const LatencyStats& s) {
    if (s.count == 0) {
      out += fmt::format("  {:<40} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10}\n", s.name, 0, "-", "-", "-", "-", "-");
      return;
    }
    out += fmt::format("  {:<40} {:>9} {:>10.2f} {:>10.2f} {:>10.2f} {:>10.2f} {:>10.2f}\n", s.name, s.count,
                       s.p50_ns / 1e3, s.p90_ns / 1e3, s.p99_ns / 1e3, s.p999_ns / 1e3, s.max_ns / 1e3);
  };
  out += fmt::format("  {:<40} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "stage (span duration, us)", "count", "p50",
                     "p90", "p99", "p99.9", "max");
  for (const auto& s : b.stages) row(s);
  out += fmt::format("\n  {:<40} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "end to end (us)", "count", "p50", "p90",
                     "p99", "p99.9", "max");
  for (const auto& s : b.end_to_end) row(s);
  out += fmt::format("\n  packets {}, motor commands {}{}, UART frames {}, camera->host mapping {}", b.packets,
                     b.commands, b.command_spans > 0 ? "" : " (no command stage: UART frames counted)", b.uart_submits,
                     b.mapping_valid ? fmt::format("valid, drift {:+.1f} ppm", b.drift_ppm) : std::string("n/a"));
  out += "\n  (camera->* latencies are relative to the minimum observed transport delay: the floor is unobservable)\n";
  return out;
}

std::string budget_json(const LatencyBudget& b) {
  nlohmann::json j;
  const auto put = [](const LatencyStats& s) {
    return nlohmann::json{{"name", s.name},           {"count", s.count},          {"p50_us", s.p50_ns / 1e3},
                          {"p90_us", s.p90_ns / 1e3}, {"p99_us", s.p99_ns / 1e3},  {"p999_us", s.p999_ns / 1e3},
                          {"max_us", s.max_ns / 1e3}, {"mean_us", s.mean_ns / 1e3}};
  };
  j["stages"] = nlohmann::json::array();
  for (const auto& s : b.stages) j["stages"].push_back(put(s));
  j["end_to_end"] = nlohmann::json::array();
  for (const auto& s : b.end_to_end) j["end_to_end"].push_back(put(s));
  j["packets"] = b.packets;
  j["commands"] = b.commands;
  j["command_spans"] = b.command_spans;
  j["uart_submits"] = b.uart_submits;
  j["mapping_valid"] = b.mapping_valid;
  j["drift_ppm"] = b.drift_ppm;
  return j.dump(2);
}

}  // namespace horizon::runtime
