// src/io/aedat2_writer.cpp — jAER AEDAT 2.0 in the DAVIS or DVS128 address layout.
//
// Header: "#!AER-DAT2.0", comment lines, "# AEChip: <class>", horizon's
// "# horizon_geometry: WxH" and "# horizon_time_offset_us: N" lines (other tools
// ignore comments; horizon's reader adds N back), "#End Of ASCII Header", all CR LF.
// Records: big-endian u32 address, u32 timestamp [µs] − N. Events, IMU words and
// external events are merged in time order. Address layouts: docs/recordings.md.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "readers.hpp"
#include "writers.hpp"

#include "horizon/error.hpp"
#include "horizon/io/file_sink.hpp"

namespace horizon::io::detail {
namespace {

std::string chip_class(bool dvs128, const events::SensorGeometry& g) {
  if (dvs128) return "ch.unizh.ini.jaer.chip.retina.DVS128";
  if (g.width == 240 && g.height == 180) return "eu.seebetter.ini.chips.davis.DAVIS240C";
  if (g.width == 346 && g.height == 260) return "eu.seebetter.ini.chips.davis.DAVIS346B";
  if (g.width == 640 && g.height == 480) return "eu.seebetter.ini.chips.davis.DAVIS640";
  if (g.width == 128 && g.height == 128) return "eu.seebetter.ini.chips.davis.DAVIS128";
  if (g.width == 208 && g.height == 192) return "eu.seebetter.ini.chips.davis.DAVIS208";
  return "horizon.DAVIS";
}

std::int16_t to_raw(double v, double scale, std::uint64_t& clipped) {
  const double r = std::nearbyint(v * scale);
  if (!(r >= -32768.0 && r <= 32767.0)) {
    ++clipped;
    return r < 0 ? std::int16_t{-32768} : std::int16_t{32767};
  }
  return static_cast<std::int16_t>(r);
}

class Aedat2Writer final : public RecordingWriter {
 public:
  Aedat2Writer(const std::filesystem::path& path, const WriterOptions& o) : path_(path.string()), o_(o) {
    if (o_.layout.empty()) o_.layout = (o_.geometry.width == 128 && o_.geometry.height == 128) ? "dvs128" : "davis";
    if (o_.layout != "davis" && o_.layout != "dvs128")
      throw UsageError("AEDAT 2.0 layout " + o_.layout + ": expected davis or dvs128");
    dvs128_ = o_.layout == "dvs128";
    if (dvs128_ && !(o_.geometry.width <= 128 && o_.geometry.height <= 128))
      throw UsageError(path_ + ": the DVS128 layout holds 128x128 pixels, not " + std::to_string(o_.geometry.width) +
                       "x" + std::to_string(o_.geometry.height));
    if (dvs128_) o_.geometry = events::kDvs128;
    if (!dvs128_ && (o_.geometry.width > 1024 || o_.geometry.height > 512))
      throw UsageError(path_ + ": AEDAT 2.0 DAVIS addresses hold at most 1024x512 pixels, not " +
                       std::to_string(o_.geometry.width) + "x" + std::to_string(o_.geometry.height));
    f_.emplace(path_);  // created only once the options are known to be good
    buf_.reserve(1 << 16);
  }

  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs) override {
    if (!f_->is_open()) throw RuntimeFailure(path_ + ": write after close");
    if (!header_done_) {
      std::int64_t t0 = INT64_MAX;
      if (!ev.empty()) t0 = std::min(t0, ev.front().t_us);
      if (!imu.empty()) t0 = std::min(t0, imu.front().t_us);
      if (!tr.empty()) t0 = std::min(t0, tr.front().t_us);
      if (t0 == INT64_MAX) return;  // nothing yet: the header waits for the first timestamp
      offset_ = (t0 >= 0 && t0 < (std::int64_t{1} << 31)) ? 0 : t0;
      header();
    }
    if (dvs128_) drop("imu_samples", imu.size(), "the AEDAT 2.0 DVS128 layout has no IMU words");
    std::size_t i = 0, j = dvs128_ ? imu.size() : 0, k = 0;
    while (i < ev.size() || j < imu.size() || k < tr.size()) {
      const std::int64_t te = i < ev.size() ? ev[i].t_us : INT64_MAX;
      const std::int64_t ti = j < imu.size() ? imu[j].t_us : INT64_MAX;
      const std::int64_t tt = k < tr.size() ? tr[k].t_us : INT64_MAX;
      if (te <= ti && te <= tt)
        event(ev[i++]);
      else if (ti <= tt)
        imu_sample(imu[j++]);
      else
        trigger(tr[k++]);
      if (buf_.size() >= (1 << 16)) flush();
    }
  }

  void close() override {
    if (!f_->is_open()) return;
    if (!header_done_) header();
    flush();
    if (clipped_)
      drop("imu_values_clipped", clipped_, "IMU values beyond the int16 range of jAER's scales were clipped");
    clipped_ = 0;
    if (!f_->close()) throw RuntimeFailure(path_ + ": write failed: " + std::strerror(errno));
  }

 private:
  void header() {
    std::string h = "#!AER-DAT2.0\r\n";
    h += "# This is a raw AE data file - do not edit\r\n";
    h += "# Data format is int32 address, int32 timestamp (8 bytes total), repeated for each event\r\n";
    h += "# Timestamps tick is 1 us\r\n";
    h += "# created by horizon" + (o_.source_file.empty() ? std::string() : " from " + o_.source_file) + "\r\n";
    h += "# AEChip: " + chip_class(dvs128_, o_.geometry) + "\r\n";
    h += "# horizon_geometry: " + std::to_string(o_.geometry.width) + "x" + std::to_string(o_.geometry.height) + "\r\n";
    h += "# horizon_time_offset_us: " + std::to_string(offset_) + "\r\n";
    h += "#End Of ASCII Header\r\n";
    put(h.data(), h.size());
    header_done_ = true;
  }

  void record(std::uint32_t addr, std::int64_t t) {
    const auto ts = static_cast<std::uint32_t>(static_cast<std::uint64_t>(t - offset_));
    const std::size_t at = buf_.size();
    buf_.resize(at + 8);
    const std::uint32_t a = __builtin_bswap32(addr), b = __builtin_bswap32(ts);
    std::memcpy(buf_.data() + at, &a, 4);
    std::memcpy(buf_.data() + at + 4, &b, 4);
  }

  void event(const events::Event& e) {
    const int W = o_.geometry.width, H = o_.geometry.height;
    if (e.x < 0 || e.y < 0 || e.x >= W || e.y >= H) {
      drop("events_outside_sensor", 1, "events outside the sensor cannot be addressed");
      return;
    }
    if (dvs128_) {
      record((static_cast<std::uint32_t>(127 - e.y) << 8) | (static_cast<std::uint32_t>(127 - e.x) << 1) |
                 (e.polarity ? 0u : 1u),
             e.t_us);
    } else {
      record((static_cast<std::uint32_t>(H - 1 - e.y) << 22) | (static_cast<std::uint32_t>(W - 1 - e.x) << 12) |
                 (e.polarity ? 0x800u : 0u),
             e.t_us);
    }
  }

  void imu_sample(const ImuSample& s) {
    const std::int16_t raw[7] = {
        to_raw(s.accel_g[0], 8192.0, clipped_),
        to_raw(s.accel_g[1], 8192.0, clipped_),
        to_raw(s.accel_g[2], 8192.0, clipped_),
        std::isnan(s.temperature_c) ? std::int16_t{0} : to_raw(s.temperature_c - 35.0, 340.0, clipped_),
        to_raw(s.gyro_dps[0], 65.5, clipped_),
        to_raw(s.gyro_dps[1], 65.5, clipped_),
        to_raw(s.gyro_dps[2], 65.5, clipped_)};
    if (std::isnan(s.temperature_c))
      drop("imu_temperature", 1, "an absent IMU temperature is written as raw 0 (35 °C)");
    for (std::uint32_t c = 0; c < 7; ++c)
      record(0x80000C00u | (c << 28) | (static_cast<std::uint32_t>(static_cast<std::uint16_t>(raw[c])) << 12), s.t_us);
  }

  void trigger(const TriggerEvent& t) {
    if (t.channel != 0) drop("trigger_channels", 1, "AEDAT 2.0 external events carry no channel id (written as 0)");
    if (dvs128_)
      record(0x8000u | (t.edge ? 0u : 1u), t.t_us);
    else
      record(0x400u | (t.edge ? 0u : 0x800u), t.t_us);
  }

  void flush() {
    put(buf_.data(), buf_.size());
    buf_.clear();
  }
  void put(const void* p, std::size_t n) { f_->write(p, n); }

  std::string path_;
  WriterOptions o_;
  std::optional<FileSink> f_;
  bool dvs128_ = false, header_done_ = false;
  std::int64_t offset_ = 0;
  std::uint64_t clipped_ = 0;
  std::vector<std::byte> buf_;
};

}  // namespace

std::unique_ptr<RecordingWriter> make_aedat2_writer(const std::filesystem::path& path, const WriterOptions& o) {
  return std::make_unique<Aedat2Writer>(path, o);
}

}  // namespace horizon::io::detail
