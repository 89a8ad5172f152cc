// src/cli/convert.cpp — `horizon convert IN OUT [--to F] [--force] [--start S] [--duration S]
//                        [--crop X,Y,W,H] [--polarity on|off] ...`.
//
// The output format is the one OUT's extension names (.aedat → AEDAT 2.0, .aedat4, .txt, .hcap,
// .db3 / .mcap → ROS 2 bag, .h5 / .hdf5); --to must agree with it, or name the format when the
// extension names none. The output is written to a temporary beside OUT and renamed over it only
// when complete (io/safe_output.hpp): OUT is never one of the inputs, and an existing OUT is
// replaced only with --force. IMU samples and triggers are kept when the output format holds
// them; what it cannot hold is reported. Conventions: docs/recordings.md.
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/safe_output.hpp"
#include "horizon/io/writer.hpp"
#include "io_common.hpp"

namespace {

struct ConvertOptions {
  std::string in, out, to, format, codec, layout, topic;
  bool keep_going = false, force = false;
  double start_s = 0;
  std::optional<double> duration_s;
  std::string crop, polarity;
};

struct Crop {
  int x = 0, y = 0, w = -1, h = -1;
};

Crop parse_crop(const std::string& s) {
  Crop c;
  char tail = 0;
  if (s.empty()) return c;
  if (std::sscanf(s.c_str(), "%d,%d,%d,%d%c", &c.x, &c.y, &c.w, &c.h, &tail) != 4 || c.x < 0 || c.y < 0 || c.w <= 0 ||
      c.h <= 0 || c.x > 65535 || c.y > 65535 || c.w > 65535 || c.h > 65535)
    throw std::runtime_error("--crop " + s + ": expected X,Y,W,H (pixels, X,Y >= 0, W,H > 0)");
  return c;
}

int run_convert(const ConvertOptions& o) {
  using namespace horizon;
  if (!std::isfinite(o.start_s) || o.start_s < 0)
    throw std::runtime_error("--start: expected a finite number of seconds >= 0, got " + std::to_string(o.start_s));
  if (o.duration_s && (!std::isfinite(*o.duration_s) || *o.duration_s < 0))
    throw std::runtime_error("--duration: expected a finite number of seconds >= 0, got " +
                             std::to_string(*o.duration_s));
  if (!o.polarity.empty() && o.polarity != "on" && o.polarity != "off")
    throw std::runtime_error("--polarity " + o.polarity + ": expected on or off");
  const Crop crop = parse_crop(o.crop);

  const auto by_name = io::output_format_for_extension(o.out);
  std::optional<io::OutputFormat> fmt = by_name;
  if (!o.to.empty()) {
    const auto t = io::parse_output_format(o.to);
    if (!t) throw std::runtime_error("--to " + o.to + ": expected aedat2, aedat4, text, capture, db3, mcap or hdf5");
    if (by_name && *by_name != *t)
      throw std::runtime_error(o.out + ": the extension names " + std::string(io::to_string(*by_name)) +
                               " but --to is " + o.to + "; rename the output or drop --to");
    fmt = t;
  }
  if (!fmt) {
    const auto ext = std::filesystem::path(o.out).extension().string();
    if (ext == ".bag")
      throw std::runtime_error(o.out + ": horizon does not write ROS 1 bags; write a ROS 2 bag (.db3 or .mcap)");
    throw std::runtime_error(o.out +
                             ": cannot tell the output format from the name; use a known extension (.aedat "
                             ".aedat4 .txt .hcap .db3 .mcap .h5) or --to");
  }

  const std::vector<std::filesystem::path> inputs{o.in};
  io::OutputFile out(o.out, inputs, o.force);  // checks same-file / exists before any work
  auto reader = io::open_reader(o.in, cli::reader_options(o.format, o.keep_going));
  const auto& info = reader->info();
  io::WriterOptions w;
  w.geometry = info.geometry;
  w.camera = info.camera;
  w.serial = info.serial;
  w.source_file = std::filesystem::path(o.in).filename().string();
  w.codec = o.codec;
  w.layout = o.layout;
  if (!o.topic.empty()) w.topic = o.topic;
  auto writer = io::open_writer(*fmt, out.temp_path(), w);

  const bool cut = o.start_s > 0 || o.duration_s.has_value();
  std::int64_t t_begin = std::numeric_limits<std::int64_t>::min(), t_end = std::numeric_limits<std::int64_t>::max();
  bool have_t0 = false;
  io::Batch b, f;
  std::uint64_t n_ev = 0, n_imu = 0, n_trig = 0;
  io::ReadStatus st{};
  while ((st = reader->next(b)) == io::ReadStatus::kOk) {
    if (cut && !have_t0) {
      std::int64_t t0 = std::numeric_limits<std::int64_t>::max();
      if (!b.events.empty()) t0 = std::min(t0, b.events.front().t_us);
      if (!b.imu.empty()) t0 = std::min(t0, b.imu.front().t_us);
      if (!b.triggers.empty()) t0 = std::min(t0, b.triggers.front().t_us);
      have_t0 = true;
      t_begin = t0 + static_cast<std::int64_t>(std::llround(o.start_s * 1e6));
      if (o.duration_s) t_end = t_begin + static_cast<std::int64_t>(std::llround(*o.duration_s * 1e6));
    }
    f.clear();
    f.arrival_ns = b.arrival_ns;
    auto in_time = [&](std::int64_t t) { return t >= t_begin && t < t_end; };
    for (const auto& e : b.events) {
      if (!in_time(e.t_us)) continue;
      if (crop.w > 0 && (e.x < crop.x || e.y < crop.y || e.x >= crop.x + crop.w || e.y >= crop.y + crop.h)) continue;
      if (!o.polarity.empty() && (e.polarity != 0) != (o.polarity == "on")) continue;
      f.events.push_back(e);
    }
    for (const auto& s : b.imu)
      if (in_time(s.t_us)) f.imu.push_back(s);
    for (const auto& t : b.triggers)
      if (in_time(t.t_us)) f.triggers.push_back(t);
    if (f.empty()) continue;
    writer->write(f);
    n_ev += f.events.size();
    n_imu += f.imu.size();
    n_trig += f.triggers.size();
  }
  for (const auto& e : reader->errors()) std::fprintf(stderr, "horizon convert: error: %s\n", e.message().c_str());
  for (const auto& wmsg : reader->warnings()) std::fprintf(stderr, "horizon convert: warning: %s\n", wmsg.c_str());
  if (st == io::ReadStatus::kError) {
    std::fprintf(stderr,
                 "horizon convert: %s not written (the input stopped at a fault; --keep-going converts what can be "
                 "read)\n",
                 o.out.c_str());
    return 2;
  }
  writer->close();
  out.commit();
  for (const auto& [kind, n] : writer->dropped())
    std::fprintf(stderr, "horizon convert: warning: dropped %llu %s: %s\n", static_cast<unsigned long long>(n),
                 kind.c_str(), writer->notes().at(kind).c_str());
  std::fprintf(stderr, "horizon convert: %llu events, %llu IMU samples, %llu triggers %s -> %s (%s)\n",
               static_cast<unsigned long long>(n_ev), static_cast<unsigned long long>(n_imu),
               static_cast<unsigned long long>(n_trig), o.in.c_str(), o.out.c_str(),
               std::string(io::to_string(*fmt)).c_str());
  const bool incomplete = !reader->errors().empty() || reader->skipped_event_data();
  return incomplete ? 2 : 0;
}

void setup_convert(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ConvertOptions>();
  CLI::App* c =
      app.add_subcommand("convert", "convert an event recording (AEDAT 2.0/4.0, ROS 2 bag, HDF5, text, capture)");
  c->add_option("in", o->in, "input recording (any supported format)")->required()->each(horizon::cli::input_path);
  c->add_option("out", o->out,
                "output file; its extension names the format: .aedat (AEDAT 2.0) .aedat4 .txt .hcap .db3 .mcap .h5")
      ->required();
  c->add_option(
      "--to", o->to,
      "output format when the extension names none: aedat2|aedat4|text|capture|db3|mcap|hdf5 (default: from the "
      "extension)");
  c->add_flag("--force", o->force, "replace an existing output file (never an input)");
  c->add_option("--codec", o->codec,
                "compression: AEDAT 4.0 lz4 (default)|zstd|none; MCAP chunks zstd (default)|lz4|none");
  c->add_option("--layout", o->layout,
                "AEDAT 2.0 address layout davis|dvs128 (default: dvs128 for 128x128); ROS 2 EventPacket encoding "
                "libcaer (default)|evt3");
  c->add_option("--topic", o->topic, "ROS 2 event topic (default /event_camera/events)");
  // 1e9 s (32 years) bounds the µs arithmetic of the cut far below overflow.
  c->add_option("--start", o->start_s, "skip the first SECONDS after the first timestamp (default 0)")
      ->check(horizon::cli::number({"seconds", 0.0, 1e9, false, "32 years of recording"}));
  c->add_option("--duration", o->duration_s, "keep SECONDS from the start (default: to the end)")
      ->check(horizon::cli::number({"seconds", 0.0, 1e9, false, "32 years of recording"}));
  c->add_option("--crop", o->crop,
                "keep events with X <= x < X+W, Y <= y < Y+H (coordinates unchanged): X,Y,W,H (default: all)");
  c->add_option("--polarity", o->polarity, "keep only ON or OFF events: on|off (default: both)");
  c->add_option("--format", o->format, "override input format detection (default: detected)");
  c->add_flag("--keep-going", o->keep_going, "resume after a corrupt record instead of stopping");
  // Unclassified failures keep exit code 1 until the io code throws horizon::Error (guarded.hpp).
  horizon::cli::on_run(
      c, exit_code, [o] { return run_convert(*o); }, horizon::ErrorKind::kUsage);
}

HORIZON_REGISTER_COMMAND(setup_convert);

}  // namespace
