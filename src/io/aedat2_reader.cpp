// src/io/aedat2_reader.cpp — jAER AEDAT 2.0 (DAVIS and DVS128 address layouts).
//
// Header: '#' lines (CR LF), ended by "#End Of ASCII Header" when present.
// Records: big-endian u32 address + i32 timestamp [µs]. DAVIS DVS events get
// both axis flips to a top-left origin (x = W-1-X, y = H-1-Y); DVS128 events
// x = 127-X, y = 127-Y, ON = raw bit 0 clear (jAER). IMU: 7 consecutive words.
// External (trigger) events: DAVIS bit 10, DVS128 bit 15. Without an
// "# AEChip:" line the layout is inferred from the addresses (docs/recordings.md).
#include <algorithm>
#include <array>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include "readers.hpp"

#include "horizon/error.hpp"

namespace horizon::io::detail {
namespace {

class Aedat2Reader final : public StreamReader {
 public:
  Aedat2Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : StreamReader(std::move(src), o, Format::kAedat2) {
    parse_header();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (failed_) return ReadStatus::kError;
    const std::size_t want = std::max<std::size_t>(1, options_.batch_events);
    std::size_t records = 0;
    while (records < want && !in_.at_end()) {
      const std::size_t n = std::min<std::size_t>((want - records) * 8, 1 << 16) & ~std::size_t{7};
      const std::uint64_t at = in_.offset();
      auto span = in_.take(std::max<std::size_t>(n, 8));
      if (span.size() < 8) {
        if (!fault(at, "8-byte record (address, timestamp), found " + std::to_string(span.size()) + " trailing bytes"))
          failed_ = true;
        break;
      }
      const std::size_t whole = span.size() & ~std::size_t{7};
      if (whole != span.size()) in_.seek(at + whole);  // leave a partial record for the next round
      for (std::size_t i = 0; i < whole; i += 8) {
        const auto addr = load_be<std::uint32_t>(span.data() + i);
        const auto ts = load_be<std::uint32_t>(span.data() + i + 4);
        handle(addr, unwrap(ts), out);
      }
      records += whole / 8;
    }
    if (in_.at_end() && imu_next_ != 0 && !tail_counted_) {
      count("imu_incomplete");
      tail_counted_ = true;
    }
    if (out.empty()) return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
    return ReadStatus::kOk;
  }

 private:
  void parse_header() {
    std::string line;
    bool ended = false, version_line = false;
    while (!ended && !in_.at_end()) {
      auto first = in_.peek(1);
      if (first.empty() || first[0] != std::byte{'#'}) break;
      const std::uint64_t start = in_.offset();
      const bool good = read_line(in_, line, 1u << 20);
      const bool printable = std::all_of(line.begin(), line.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return (u >= 0x20 && u < 0x7F) || c == '\r' || c == '\t' || u >= 0x80;
      });
      if (!printable) {
        // Not a header line: the data starts at `start` (a 0x23 first byte).
        in_.seek(start);
        break;
      }
      if (!good) header_error(start, "a complete header line (the file ends inside the ASCII header: cut short?)");
      if (header_lines_ == 0 && line.rfind("#!AER-DAT", 0) == 0) version_line = true;
      ++header_lines_;
      if (line.rfind("#End Of ASCII Header", 0) == 0) ended = true;
      if (line.rfind("# horizon_geometry: ", 0) == 0) {
        unsigned w = 0, h = 0;
        if (std::sscanf(line.c_str() + 20, "%ux%u", &w, &h) == 2 && w > 0 && h > 0 && w <= 1024 && h <= 512)
          horizon_geometry_ = events::SensorGeometry{static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
      }
      if (line.rfind("# horizon_time_offset_us: ", 0) == 0) {
        long long v = 0;
        if (std::sscanf(line.c_str() + 26, "%lld", &v) == 1) wrap_ = v;
      }
      const auto k = line.find("AEChip:");
      if (k != std::string::npos) {
        chip_ = line.substr(k + 7);
        chip_.erase(0, chip_.find_first_not_of(' '));
      }
    }
    data_start_ = in_.offset();
    if (in_.at_end() && !ended && version_line)
      header_error(data_start_,
                   "\"#End Of ASCII Header\" or data records after the header (the file ends inside its header: "
                   "cut short?)");
    info_.attributes["header_lines"] = std::to_string(header_lines_);
    info_.attributes["header_bytes"] = std::to_string(data_start_);
    if (!chip_.empty()) info_.attributes["chip"] = chip_;
    dvs128_ = chip_.find("DVS128") != std::string::npos || chip_.find("Tmpdiff128") != std::string::npos;
    if (chip_.empty()) infer_layout();
    const auto dot = chip_.rfind('.');
    info_.camera = dot == std::string::npos ? chip_ : chip_.substr(dot + 1);
    if (dvs128_) {
      info_.geometry = events::kDvs128;
      info_.geometry_known = true;
      info_.attributes["layout"] = "dvs128";
    } else {
      info_.geometry_known = geometry_for_camera(chip_, info_.geometry);
      if (horizon_geometry_) {
        info_.geometry = *horizon_geometry_;
        info_.geometry_known = true;
      }
      if (!info_.geometry_known) info_.geometry = events::kDavis240;  // assumed: the DAVIS default
      info_.attributes["layout"] = "davis";
    }
  }

  // No chip line: a DVS128 address uses bits 0..15 only, while every DAVIS DVS event has its
  // x (bits 12..21) or y (22..30) and every IMU/APS word its bit 31 — so a single address
  // >= 2^16 among the first records means DAVIS, and none means DVS128.
  void infer_layout() {
    std::array<std::byte, 8 * 4096> buf;
    std::uint64_t at = data_start_, records = 0, wide = 0;
    const std::uint64_t limit = data_start_ + (std::uint64_t{8} << 20);  // first 1 Mi records
    while (at < limit) {
      const std::size_t n = src_->read_at(at, buf) & ~std::size_t{7};
      if (n == 0) break;
      for (std::size_t i = 0; i < n; i += 8)
        if (load_be<std::uint32_t>(buf.data() + i) >= 0x10000u) ++wide;
      records += n / 8;
      at += n;
      if (wide) break;
    }
    if (records == 0) return;  // nothing to infer from: DAVIS assumed
    dvs128_ = wide == 0;
    info_.attributes["layout_inferred"] = "true";
    warn(std::string("no \"# AEChip:\" line: address layout inferred as ") + (dvs128_ ? "DVS128" : "DAVIS") +
         " from the first " + std::to_string(records) + " records" +
         (dvs128_ ? " (every address < 2^16)" : " (an address >= 2^16)"));
  }

  std::int64_t unwrap(std::uint32_t ts) {
    // 32-bit counter: a drop by more than half the range is a wrap, anything
    // else backwards is a (counted) timestamp disorder.
    if (have_ts_ && ts < last_raw_ && last_raw_ - ts > 0x80000000u) wrap_ += std::int64_t{1} << 32;
    have_ts_ = true;
    last_raw_ = ts;
    return wrap_ + ts;
  }

  void handle(std::uint32_t a, std::int64_t t, Batch& out) {
    const int W = info_.geometry.width, H = info_.geometry.height;
    if (dvs128_) {
      if (a & 0x8000u) {
        out.triggers.push_back({t, 0, static_cast<std::uint8_t>((a & 1u) ? 0 : 1)});
        return;
      }
      const int x = 127 - static_cast<int>((a >> 1) & 0x7F);
      const int y = 127 - static_cast<int>((a >> 8) & 0x7F);
      emit(out, t, x, y, (a & 1u) ? 0 : 1);
      return;
    }
    if ((a & 0x80000000u) == 0) {
      if (a & 0x400u) {
        out.triggers.push_back({t, 0, static_cast<std::uint8_t>(((a >> 11) & 1u) ? 0 : 1)});
        return;
      }
      const int xf = static_cast<int>((a >> 12) & 0x3FF);
      const int yf = static_cast<int>((a >> 22) & 0x1FF);
      const int x = W - 1 - xf, y = H - 1 - yf;
      if (x < 0 || y < 0) {
        count(x < 0 ? "x_out_of_range" : "y_out_of_range");
        return;
      }
      emit(out, t, x, y, static_cast<std::uint8_t>((a >> 11) & 1));
      return;
    }
    if ((a & 0x80000C00u) == 0x80000C00u) {
      imu_word(static_cast<int>((a >> 28) & 7), static_cast<std::int16_t>((a >> 12) & 0xFFFF), t, out);
      return;
    }
    skip("aps_samples");
  }

  void imu_word(int code, std::int16_t v, std::int64_t t, Batch& out) {
    if (code == 0) {
      if (imu_next_ != 0) count("imu_incomplete");
      imu_t_ = t;
      imu_next_ = 0;
    } else if (code != imu_next_) {
      count("imu_incomplete");
      imu_next_ = 0;
      return;
    }
    if (code > 6) {
      count("imu_incomplete");
      imu_next_ = 0;
      return;
    }
    imu_raw_[static_cast<std::size_t>(code)] = v;
    imu_next_ = code + 1;
    if (code == 6) {
      // jAER IMUSample defaults: ±4 g (8192 LSB/g), ±500 °/s (65.5 LSB/(°/s)), MPU-6050 temperature.
      ImuSample s;
      s.t_us = imu_t_;
      for (std::size_t i = 0; i < 3; ++i) {
        s.accel_g[i] = static_cast<float>(imu_raw_[i] / 8192.0);
        s.gyro_dps[i] = static_cast<float>(imu_raw_[4 + i] / 65.5);
      }
      s.temperature_c = static_cast<float>(imu_raw_[3] / 340.0 + 35.0);
      out.imu.push_back(s);
      imu_next_ = 0;
    }
  }

  std::string chip_;
  std::optional<events::SensorGeometry> horizon_geometry_;
  bool dvs128_ = false;
  std::size_t header_lines_ = 0;
  std::uint64_t data_start_ = 0;
  bool failed_ = false;
  bool tail_counted_ = false;
  bool have_ts_ = false;
  std::uint32_t last_raw_ = 0;
  std::int64_t wrap_ = 0;
  int imu_next_ = 0;
  std::int64_t imu_t_ = 0;
  std::array<std::int16_t, 7> imu_raw_{};
};

}  // namespace

std::unique_ptr<EventReader> make_aedat2_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Aedat2Reader>(std::move(src), o);
}

}  // namespace horizon::io::detail
