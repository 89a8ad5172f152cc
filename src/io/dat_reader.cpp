// src/io/dat_reader.cpp — Prophesee DAT (decoded CD events, the N-CARS / N-Caltech / ATIS format).
//
// Header: lines starting with "%" ("% Version 2", "% Width W", "% Height H", ...), then two
// bytes: event type (0 Event2d, 12 EventCd) and event size (8). Records, little-endian: u32
// timestamp [µs] (a wrapping counter: a drop by more than 2^31 adds 2^32) and u32 data. Version 2
// packs x in bits 0..13, y in bits 14..27 and the polarity in bits 28..31; version 1 (older
// ATIS recordings) x in bits 0..8, y in bits 9..16 and the polarity in bit 17.
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "readers.hpp"

#include "horizon/error.hpp"

namespace horizon::io::detail {
namespace {

class DatReader final : public StreamReader {
 public:
  DatReader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) : StreamReader(std::move(src), o, Format::kDat) {
    parse_header();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (failed_) return ReadStatus::kError;
    const std::size_t want = std::max<std::size_t>(1, options_.batch_events);
    while (out.events.size() < want && !in_.at_end()) {
      const std::uint64_t at = in_.offset();
      const std::size_t n = std::min<std::size_t>((want - out.events.size()) * 8, 1 << 16);
      auto span = in_.take(std::max<std::size_t>(n & ~std::size_t{7}, 8));
      if (span.size() < 8) {
        if (!fault(at, "an 8-byte event record, found " + std::to_string(span.size()) + " trailing bytes"))
          failed_ = true;
        break;
      }
      const std::size_t whole = span.size() & ~std::size_t{7};
      if (whole != span.size()) in_.seek(at + whole);
      for (std::size_t i = 0; i < whole; i += 8) {
        const auto ts = load_le<std::uint32_t>(span.data() + i);
        const auto d = load_le<std::uint32_t>(span.data() + i + 4);
        if (have_ts_ && ts < last_raw_ && last_raw_ - ts > 0x80000000u) wrap_ += std::int64_t{1} << 32;
        have_ts_ = true;
        last_raw_ = ts;
        const std::int64_t t = wrap_ + ts;
        int x, y, p;
        if (version_ >= 2) {
          x = static_cast<int>(d & 0x3FFF);
          y = static_cast<int>((d >> 14) & 0x3FFF);
          p = ((d >> 28) & 0xF) ? 1 : 0;
        } else {
          x = static_cast<int>(d & 0x1FF);
          y = static_cast<int>((d >> 9) & 0xFF);
          p = static_cast<int>((d >> 17) & 1);
        }
        emit_inside(out, t, x, y, static_cast<std::uint8_t>(p));
      }
    }
    if (out.empty()) return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
    return ReadStatus::kOk;
  }

 private:
  void parse_header() {
    unsigned w = 0, h = 0;
    bool any = false;
    for (;;) {
      auto first = in_.peek(1);
      if (first.empty() || first[0] != std::byte{'%'}) break;
      const std::uint64_t start = in_.offset();
      std::string line;
      if (!read_line(in_, line, 4096))
        header_error(start, "a complete \"%\" header line (the file ends inside the header: cut short?)");
      any = true;
      unsigned v = 0;
      if (std::sscanf(line.c_str(), "%% Version %u", &v) == 1) version_ = static_cast<int>(v);
      if (std::sscanf(line.c_str(), "%% Width %u", &v) == 1) w = v;
      if (std::sscanf(line.c_str(), "%% Height %u", &v) == 1) h = v;
      // "% Data file containing CD events": what follows the phrase (possibly nothing).
      if (const auto k = line.find("Data file containing"); k != std::string::npos) {
        const auto rest = line.find_first_not_of(' ', k + 20);
        info_.attributes["contents"] = rest == std::string::npos ? std::string() : line.substr(rest);
      }
    }
    if (!any) header_error(0, "a Prophesee DAT header (lines starting with \"%\")");
    const std::uint64_t at = in_.offset();
    std::uint8_t ts[2];
    if (!in_.read(ts, 2)) header_error(at, "the event type and size bytes after the header");
    if (ts[0] == 14)
      header_error(at, "a DAT file of CD events (type 0 or 12); external-trigger DAT files (type 14) are not read");
    if (ts[0] != 0 && ts[0] != 12)
      header_error(at, "event type 0 (Event2d) or 12 (EventCd), got " + std::to_string(ts[0]));
    if (ts[1] != 8) header_error(at + 1, "event size 8, got " + std::to_string(ts[1]));
    if (version_ < 1 || version_ > 2) header_error(0, "% Version 1 or 2, got " + std::to_string(version_));
    info_.attributes["version"] = std::to_string(version_);
    info_.attributes["event_type"] = ts[0] == 12 ? "EventCd" : "Event2d";
    info_.attributes["header_bytes"] = std::to_string(in_.offset());
    const unsigned max_w = version_ >= 2 ? 16384 : 512, max_h = version_ >= 2 ? 16384 : 256;
    if (w > 0 && h > 0 && w <= max_w && h <= max_h) {
      info_.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
      info_.geometry_known = true;
    } else {
      info_.geometry = version_ >= 2 ? events::SensorGeometry{640, 480} : events::SensorGeometry{304, 240};
    }
  }

  int version_ = 2;
  bool failed_ = false, have_ts_ = false;
  std::uint32_t last_raw_ = 0;
  std::int64_t wrap_ = 0;
};

}  // namespace

std::unique_ptr<EventReader> make_dat_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<DatReader>(std::move(src), o);
}

}  // namespace horizon::io::detail
