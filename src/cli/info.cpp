// src/cli/info.cpp — `horizon info PATH... [--json] [--format F] [--keep-going]`.
//
// For each recording (a file, a ROS 2 bag folder, an ECD folder; a folder of recordings is
// searched recursively): format, camera, resolution, polarity events (ON/OFF), IMU samples,
// triggers, first/last timestamp, duration, mean and peak event rate per ms, violations,
// skipped items, and every stream or topic with its type, encoding, count and time span. One
// file: the detail and its stream table; several: one stream table for all. --json: one JSON
// object per line per recording. Exit code 0 when every recording decoded completely, 2 when
// one did not (a fault, skipped event data, or records that yield nothing), 1 when one could
// not be opened.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "guarded.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"
#include "io_common.hpp"
#include "json_out.hpp"

namespace {

namespace fs = std::filesystem;

struct InfoOptions {
  std::vector<std::string> paths;
  std::string format;
  std::string json;  ///< --json FILE|- (json_out.hpp): one JSON object per recording per line
  bool keep_going = false;
};

struct Row {
  std::string file, format;
  horizon::io::StreamInfo s;
};

std::string span_s(const horizon::io::StreamInfo& s) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6f", s.items ? static_cast<double>(s.last_t_us - s.first_t_us) * 1e-6 : 0.0);
  return b;
}

nlohmann::json stream_json(const horizon::io::StreamInfo& s) {
  nlohmann::json j{{"name", s.name},         {"type", s.type},   {"encoding", s.encoding},
                   {"messages", s.messages}, {"count", s.items}, {"decoded", s.decoded}};
  if (s.items) {
    j["first_t_us"] = s.first_t_us;
    j["last_t_us"] = s.last_t_us;
    j["span_s"] = static_cast<double>(s.last_t_us - s.first_t_us) * 1e-6;
  }
  return j;
}

void print_table(const std::vector<Row>& rows, bool with_file) {
  std::vector<std::vector<std::string>> t;
  t.push_back(
      {"file", "format", "stream", "type", "encoding", "messages", "count", "first_t_us", "last_t_us", "span_s"});
  for (const auto& r : rows)
    t.push_back({r.file, r.format, r.s.name + (r.s.decoded ? "" : " (skipped)"), r.s.type,
                 r.s.encoding.empty() ? "-" : r.s.encoding, r.s.messages ? std::to_string(r.s.messages) : "-",
                 std::to_string(r.s.items), r.s.items ? std::to_string(r.s.first_t_us) : "-",
                 r.s.items ? std::to_string(r.s.last_t_us) : "-", span_s(r.s)});
  const std::size_t first = with_file ? 0 : 2;
  std::vector<std::size_t> w(t.front().size(), 0);
  for (const auto& row : t)
    for (std::size_t c = first; c < row.size(); ++c) w[c] = std::max(w[c], row[c].size());
  for (const auto& row : t) {
    std::string line;
    for (std::size_t c = first; c < row.size(); ++c) {
      std::string cell = row[c];
      if (c + 1 < row.size()) cell.resize(w[c] + 2, ' ');
      line += cell;
    }
    std::printf("%s%s\n", with_file ? "" : "  ", line.c_str());
  }
}

// Returns 0 complete, 2 incomplete; throws when the file cannot be opened.
int info_one(const fs::path& path, const InfoOptions& o, std::vector<Row>& rows, bool detail, std::string& json_lines) {
  using namespace horizon;
  auto reader = io::open_reader(path, cli::reader_options(o.format, o.keep_going));
  const auto s = io::summarize(*reader);
  const auto& info = reader->info();
  const std::string fmt(io::to_string(info.format));
  const auto layout = info.attributes.find("layout");
  const bool inferred = info.attributes.count("layout_inferred") != 0;
  if (!o.json.empty()) {
    nlohmann::json j;
    j["file"] = info.file;
    j["format"] = fmt;
    j["camera"] = info.camera;
    j["serial"] = info.serial;
    j["width"] = info.geometry.width;
    j["height"] = info.geometry.height;
    j["resolution_known"] = info.geometry_known;
    if (layout != info.attributes.end()) {
      j["layout"] = layout->second;
      j["layout_inferred"] = inferred;
    }
    j["events"] = s.events;
    j["on_events"] = s.on_events;
    j["off_events"] = s.off_events;
    j["imu_samples"] = s.imu_samples;
    j["triggers"] = s.triggers;
    if (s.events) {
      j["first_t_us"] = s.first_t_us;
      j["last_t_us"] = s.last_t_us;
    }
    j["duration_s"] = static_cast<double>(s.duration_us()) * 1e-6;
    j["mean_events_per_ms"] = s.mean_events_per_ms();
    j["peak_events_per_ms"] = s.peak_events_per_ms;
    j["violations"] = reader->violations();
    j["skipped"] = reader->skipped();
    j["warnings"] = reader->warnings();
    j["problems"] = s.problems;
    j["attributes"] = info.attributes;
    j["complete"] = s.complete;
    auto& st = j["streams"] = nlohmann::json::array();
    for (const auto& x : s.streams) st.push_back(stream_json(x));
    auto& errs = j["errors"] = nlohmann::json::array();
    for (const auto& e : reader->errors())
      errs.push_back({{"offset", e.offset}, {"expected", e.expected}, {"message", e.message()}});
    json_lines += j.dump() + "\n";
  }
  if (horizon::cli::json_to_stdout(o.json)) {
    // the JSON replaces the text
  } else if (detail) {
    std::printf("file:        %s\n", info.file.c_str());
    std::printf("format:      %s\n", fmt.c_str());
    std::printf("camera:      %s%s%s\n", info.camera.empty() ? "unknown" : info.camera.c_str(),
                info.serial.empty() ? "" : " serial ", info.serial.c_str());
    if (layout != info.attributes.end())
      std::printf("layout:      %s%s\n", layout->second.c_str(), inferred ? " (inferred)" : "");
    std::printf("resolution:  %ux%u%s\n", info.geometry.width, info.geometry.height,
                info.geometry_known ? "" : " (assumed)");
    std::printf("events:      %llu (ON %llu / OFF %llu)\n", static_cast<unsigned long long>(s.events),
                static_cast<unsigned long long>(s.on_events), static_cast<unsigned long long>(s.off_events));
    std::printf("imu samples: %llu\n", static_cast<unsigned long long>(s.imu_samples));
    std::printf("triggers:    %llu\n", static_cast<unsigned long long>(s.triggers));
    if (s.events) {
      std::printf("first t:     %lld us\n", static_cast<long long>(s.first_t_us));
      std::printf("last t:      %lld us\n", static_cast<long long>(s.last_t_us));
    }
    std::printf("duration:    %.6f s\n", static_cast<double>(s.duration_us()) * 1e-6);
    std::printf("event rate:  mean %.1f / ms, peak %llu / ms\n", s.mean_events_per_ms(),
                static_cast<unsigned long long>(s.peak_events_per_ms));
    std::printf("violations:  %s\n", reader->violations().empty() ? "none" : "");
    for (const auto& [k, v] : reader->violations())
      std::printf("  %s: %llu\n", k.c_str(), static_cast<unsigned long long>(v));
    for (const auto& [k, v] : reader->skipped())
      std::printf("skipped:     %s: %llu\n", k.c_str(), static_cast<unsigned long long>(v));
    std::printf("complete:    %s\n", s.complete ? "yes" : "no");
    std::printf("streams:\n");
    std::vector<Row> mine;
    for (const auto& x : s.streams) mine.push_back({info.file, fmt, x});
    print_table(mine, false);
  }
  for (const auto& x : s.streams) rows.push_back({info.file, fmt, x});
  for (const auto& w : reader->warnings())
    std::fprintf(stderr, "horizon info: warning: %s: %s\n", info.file.c_str(), w.c_str());
  for (const auto& p : s.problems) std::fprintf(stderr, "horizon info: error: %s: %s\n", info.file.c_str(), p.c_str());
  for (const auto& e : reader->errors()) std::fprintf(stderr, "horizon info: error: %s\n", e.message().c_str());
  return s.complete ? 0 : 2;
}

bool is_recording_dir(const fs::path& d) {
  std::error_code ec;
  if (fs::exists(d / "events.txt", ec) || fs::exists(d / "metadata.yaml", ec)) return true;
  for (const auto& e : fs::directory_iterator(d, ec)) {
    const auto x = e.path().extension();
    if (x == ".db3" || x == ".mcap") return true;
  }
  return false;
}

void expand(const fs::path& p, std::vector<fs::path>& out, bool top) {
  std::error_code ec;
  if (!fs::is_directory(p, ec) || is_recording_dir(p)) {
    out.push_back(p);
    return;
  }
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(p, ec)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const auto& e : entries) {
    if (fs::is_directory(e, ec)) {
      expand(e, out, false);
      continue;
    }
    try {
      if (horizon::io::detect_format(e) != horizon::io::Format::kUnknown) out.push_back(e);
    } catch (const std::exception&) {
      // unreadable side file: not a recording
    }
  }
  if (top && out.empty()) throw horizon::InputError(p.string() + ": directory holds no recording horizon can read");
}

/// The exit code of a failure on one path: the kind of a horizon::Error, else 1 (unclassified).
int code_of(const std::exception& e) {
  const auto* he = dynamic_cast<const horizon::Error*>(&e);
  return he != nullptr ? static_cast<int>(he->kind()) : 1;
}

int run_info(const InfoOptions& o) {
  std::vector<fs::path> files;
  int rc = 0;
  for (const auto& p : o.paths) {
    try {
      std::vector<fs::path> found;
      expand(p, found, true);
      files.insert(files.end(), found.begin(), found.end());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "horizon info: error: %s\n", e.what());
      rc = std::max(rc, code_of(e));
    }
  }
  std::vector<Row> rows;
  std::string json_lines;
  const bool detail = files.size() == 1;
  for (const auto& f : files) {
    try {
      rc = std::max(rc, info_one(f, o, rows, detail, json_lines));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "horizon info: error: %s\n", e.what());
      rc = std::max(rc, code_of(e));
    }
  }
  if (!horizon::cli::json_to_stdout(o.json) && !detail && !rows.empty()) print_table(rows, true);
  if (!o.json.empty()) horizon::cli::write_json(o.json, json_lines);
  return rc;
}

void setup_info(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* c = app.add_subcommand("info", "summarise event recordings and list their streams (any supported format)");
  c->add_option("path", o->paths,
                "recordings or folders (AEDAT 2/3.1/4, ECD text, ROS 1/2 bags incl. MCAP, Prophesee RAW/DAT, HDF5, "
                "horizon capture)")
      ->required()
      ->each(horizon::cli::input_path);
  horizon::cli::add_json_option(c, o->json, "one object per recording per line");
  c->add_option(
      "--format", o->format,
      "override content detection: aedat2|aedat3|aedat4|text|rosbag1|rosbag2|mcap|evt2|evt3|dat|hdf5|capture (default: "
      "detected)");
  c->add_flag("--keep-going", o->keep_going, "resume after a corrupt record instead of stopping");
  // Unclassified failures keep exit code 1 until the io code throws horizon::Error (guarded.hpp).
  horizon::cli::on_run(
      c, exit_code, [o] { return run_info(*o); }, horizon::ErrorKind::kUsage);
}

HORIZON_REGISTER_COMMAND(setup_info);

}  // namespace
