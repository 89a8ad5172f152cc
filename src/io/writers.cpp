// src/io/writers.cpp — output format names, the writer factory, and the AEDAT 4.0,
// text and capture writers behind RecordingWriter.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "horizon/error.hpp"
#include "horizon/io/aedat4_writer.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/file_sink.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "writers.hpp"

namespace horizon::io {

std::string_view to_string(OutputFormat f) noexcept {
  switch (f) {
    case OutputFormat::kAedat2: return "aedat2";
    case OutputFormat::kAedat4: return "aedat4";
    case OutputFormat::kText: return "text";
    case OutputFormat::kCapture: return "capture";
    case OutputFormat::kRosBag2Sqlite: return "db3";
    case OutputFormat::kRosBag2Mcap: return "mcap";
    case OutputFormat::kHdf5: return "hdf5";
  }
  return "unknown";
}

std::optional<OutputFormat> parse_output_format(std::string_view n) noexcept {
  if (n == "aedat2" || n == "aedat") return OutputFormat::kAedat2;
  if (n == "aedat4") return OutputFormat::kAedat4;
  if (n == "text" || n == "txt") return OutputFormat::kText;
  if (n == "capture" || n == "hcap") return OutputFormat::kCapture;
  if (n == "db3" || n == "rosbag2" || n == "sqlite3") return OutputFormat::kRosBag2Sqlite;
  if (n == "mcap") return OutputFormat::kRosBag2Mcap;
  if (n == "hdf5" || n == "h5") return OutputFormat::kHdf5;
  return std::nullopt;
}

std::optional<OutputFormat> output_format_for_extension(const std::filesystem::path& p) noexcept {
  std::string e = p.extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (e == ".aedat" || e == ".aedat2" || e == ".dat2") return OutputFormat::kAedat2;
  if (e == ".aedat4") return OutputFormat::kAedat4;
  if (e == ".txt") return OutputFormat::kText;
  if (e == ".hcap") return OutputFormat::kCapture;
  if (e == ".db3") return OutputFormat::kRosBag2Sqlite;
  if (e == ".mcap") return OutputFormat::kRosBag2Mcap;
  if (e == ".h5" || e == ".hdf5") return OutputFormat::kHdf5;
  return std::nullopt;
}

namespace {

class Aedat4Out final : public RecordingWriter {
 public:
  Aedat4Out(const std::filesystem::path& path, const WriterOptions& o) : w_(path, options(o)) {}
  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs) override {
    w_.write(ev);
    w_.write_imu(imu);
    w_.write_triggers(tr);
    for (const auto& t : tr)
      if (t.channel != 0) drop("trigger_channels", 1, "AEDAT 4.0 triggers carry no channel id (written as 0)");
  }
  void close() override { w_.close(); }

 private:
  static Aedat4WriterOptions options(const WriterOptions& o) {
    Aedat4WriterOptions w;
    w.geometry = o.geometry;
    w.source = (o.camera.empty() ? std::string("unknown") : o.camera) + (o.serial.empty() ? "" : "_" + o.serial);
    if (o.codec.empty() || o.codec == "lz4")
      w.codec = Aedat4Codec::kLz4;
    else if (o.codec == "zstd")
      w.codec = Aedat4Codec::kZstd;
    else if (o.codec == "none")
      w.codec = Aedat4Codec::kNone;
    else
      throw UsageError("--codec " + o.codec + ": expected lz4, zstd or none for AEDAT 4.0");
    return w;
  }
  Aedat4Writer w_;
};

// "t x y p" per line, t in seconds with 9 decimals; a "# geometry WxH" first line.
class TextOut final : public RecordingWriter {
 public:
  TextOut(const std::filesystem::path& path, const WriterOptions& o) : f_(path.string()) {
    std::fprintf(f_.stream(), "# geometry %ux%u\n", o.geometry.width, o.geometry.height);
  }
  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs) override {
    if (!f_.is_open()) throw RuntimeFailure(f_.path() + ": write after close");
    for (const auto& e : ev) {
      const auto a = static_cast<unsigned long long>(e.t_us < 0 ? -e.t_us : e.t_us);
      std::fprintf(f_.stream(), "%s%llu.%06llu000 %d %d %d\n", e.t_us < 0 ? "-" : "", a / 1000000, a % 1000000, e.x,
                   e.y, e.polarity);
    }
    drop("imu_samples", imu.size(), "an events.txt file holds events only (IMU samples live in imu.txt)");
    drop("triggers", tr.size(), "an events.txt file holds events only");
  }
  void close() override {
    if (f_.is_open() && !f_.close()) throw RuntimeFailure(f_.path() + ": write failed");
  }

 private:
  FileSink f_;
};

// Events encoded as a DAVIS USB word stream in 8 KiB transfers (arrival times: the input's
// when it has them, else camera time in ns) — exercises the USB replay path.
class CaptureOut final : public RecordingWriter {
 public:
  CaptureOut(const std::filesystem::path& path, const WriterOptions& o)
      : w_(path, header(o), {true, 3, std::size_t{1} << 20}) {
    if (!o.codec.empty() && o.codec != "zstd")
      throw UsageError("--codec " + o.codec + ": captures are written with zstd chunks");
  }
  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs arrival_ns) override {
    std::span<const events::Event> rest(ev);
    while (!rest.empty()) {
      const auto r = enc_.encode(rest, std::span<std::byte>(buf_));
      const auto arrival = arrival_ns != events::kUnknownHostTime ? arrival_ns : rest.front().t_us * 1000;
      w_.write_transfer(arrival, std::span<const std::byte>(buf_.data(), r.bytes_written));
      rest = rest.subspan(r.items_consumed);
    }
    drop("imu_samples", imu.size(), "converted captures carry encoded events only");
    drop("triggers", tr.size(), "converted captures carry encoded events only");
  }
  void close() override { w_.close(); }

 private:
  static CaptureHeader header(const WriterOptions& o) {
    CaptureHeader h;
    h.camera_model = o.camera.empty() ? "unknown" : o.camera;
    h.serial = o.serial;
    h.width = o.geometry.width;
    h.height = o.geometry.height;
    if (!o.source_file.empty()) h.config.emplace_back("converted_from", o.source_file);
    return h;
  }
  CaptureWriter w_;
  protocol::DavisWireEncoder enc_;
  std::vector<std::byte> buf_ = std::vector<std::byte>(8192);
};

}  // namespace

std::unique_ptr<RecordingWriter> open_writer(OutputFormat f, const std::filesystem::path& path,
                                             const WriterOptions& o) {
  switch (f) {
    case OutputFormat::kAedat2: return detail::make_aedat2_writer(path, o);
    case OutputFormat::kAedat4: return std::make_unique<Aedat4Out>(path, o);
    case OutputFormat::kText: return std::make_unique<TextOut>(path, o);
    case OutputFormat::kCapture: return std::make_unique<CaptureOut>(path, o);
    case OutputFormat::kRosBag2Sqlite: return detail::make_rosbag2_writer(path, o, false);
    case OutputFormat::kRosBag2Mcap: return detail::make_rosbag2_writer(path, o, true);
    case OutputFormat::kHdf5: return detail::make_hdf5_writer(path, o);
  }
  throw UsageError(path.string() + ": writing " + std::string(to_string(f)) + " is not supported yet");
}

}  // namespace horizon::io
