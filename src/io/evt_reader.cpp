// src/io/evt_reader.cpp — Prophesee RAW files, EVT 2.0 (32-bit words) and EVT 3.0 (16-bit words).
//
// Header: the run of '%' lines at the start (optionally closed by "% end").
// The geometry comes from "% geometry WxH", "% format ...;width=W;height=H", or
// the sensor generation in plugin_name (gen3 → 640x480, gen4x → 1280x720).
// EVT 3.0 time: TIME_LOW replaces bits 11..0 (as OpenEB does), TIME_HIGH bits
// 23..12; a TIME_HIGH drop of ≥ 2048 is a 2^24 µs counter wrap.
#include <algorithm>
#include <charconv>
#include <cstring>
#include <string>

#include "horizon/error.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

class EvtReader final : public StreamReader {
 public:
  EvtReader(std::unique_ptr<ByteSource> src, const ReaderOptions& o, int version)
      : StreamReader(std::move(src), o, version == 2 ? Format::kEvt2 : Format::kEvt3), version_(version) {
    parse_header();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (failed_) return ReadStatus::kError;
    const std::size_t want = std::max<std::size_t>(1, options_.batch_events);
    const std::size_t word = version_ == 2 ? 4 : 2;
    while (out.events.size() < want && !in_.at_end()) {
      const std::uint64_t at = in_.offset();
      auto span = in_.take(1 << 16);
      const std::size_t whole = span.size() / word * word;
      if (whole == 0) {
        if (!fault(at, std::to_string(word) + "-byte EVT " + std::to_string(version_) + ".0 word, found " +
                           std::to_string(span.size()) + " trailing bytes"))
          failed_ = true;
        break;
      }
      if (whole != span.size()) in_.seek(at + whole);
      if (version_ == 2)
        for (std::size_t i = 0; i < whole; i += 4) evt2(load_le<std::uint32_t>(span.data() + i), out);
      else
        for (std::size_t i = 0; i < whole; i += 2) evt3(load_le<std::uint16_t>(span.data() + i), out);
    }
    if (out.events.empty()) return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
    return ReadStatus::kOk;
  }

 private:
  // A '%' line cut by the end of the file, and a file that ends after its '%' lines without a
  // "% end" line and without a single data byte, were cut short: errors, not empty recordings.
  void parse_header() {
    std::string line;
    bool closed = false;
    for (;;) {
      auto first = in_.peek(1);
      if (first.empty() || first[0] != std::byte{'%'}) break;
      const std::uint64_t start = in_.offset();
      if (!read_line(in_, line, 4096)) {
        if (in_.at_end())
          header_error(start, "a header line ended by a line feed (the file ends inside it: cut short)");
        in_.seek(start);
        break;
      }
      if (line == "% end") {
        closed = true;
        break;
      }
      const auto sp = line.find(' ', 2);
      if (line.size() > 2 && sp != std::string::npos) info_.attributes[line.substr(2, sp - 2)] = line.substr(sp + 1);
    }
    if (!closed && in_.offset() > 0 && in_.peek(1).empty())
      header_error(in_.offset(),
                   "a \"% end\" header line or event data after the header lines (the file ends inside its header: "
                   "cut short)");
    auto& a = info_.attributes;
    auto dims = [&](int w, int h) {
      if (w > 0 && h > 0 && w < 65536 && h < 65536) {
        info_.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
        info_.geometry_known = true;
      }
    };
    if (a.count("geometry")) {
      int w = 0, h = 0;
      const auto& g = a["geometry"];
      const auto x = g.find('x');
      if (x != std::string::npos) {
        std::from_chars(g.data(), g.data() + x, w);
        std::from_chars(g.data() + x + 1, g.data() + g.size(), h);
        dims(w, h);
      }
    }
    if (!info_.geometry_known && a.count("format")) {
      const auto& f = a["format"];
      auto num = [&](const char* k) {
        int v = 0;
        const auto p = f.find(k);
        if (p != std::string::npos) std::from_chars(f.data() + p + std::strlen(k), f.data() + f.size(), v);
        return v;
      };
      dims(num("width="), num("height="));
    }
    if (a.count("plugin_name")) {
      const auto& p = a["plugin_name"];
      info_.camera = p;
      if (!info_.geometry_known) {
        if (p.find("gen3") != std::string::npos)
          dims(640, 480);
        else if (p.find("gen4") != std::string::npos || p.find("imx636") != std::string::npos)
          dims(1280, 720);
      }
    }
    if (a.count("serial_number")) info_.serial = a["serial_number"];
    data_start_ = in_.offset();
  }

  void evt2(std::uint32_t w, Batch& out) {
    switch (w >> 28) {
      case 0x0:
      case 0x1: {
        const std::int64_t t = (time_high_ << 6) | ((w >> 22) & 0x3F);
        emit_inside(out, t, static_cast<int>((w >> 11) & 0x7FF), static_cast<int>(w & 0x7FF),
                    static_cast<std::uint8_t>(w >> 28));
        return;
      }
      case 0x8: time_high_ = w & 0x0FFFFFFF; return;
      case 0xA: skip("external_triggers"); return;
      case 0xD: skip("imu_words"); return;
      case 0xE:
      case 0xF: skip("other_words"); return;
      default: count("unknown_word_type"); return;
    }
  }

  void evt3(std::uint16_t w, Batch& out) {
    const std::uint16_t payload = w & 0xFFF;
    switch (w >> 12) {
      case 0x0: y_ = payload & 0x7FF; return;
      case 0x2: emit_inside(out, time(), payload & 0x7FF, y_, static_cast<std::uint8_t>((payload >> 11) & 1)); return;
      case 0x3:
        base_x_ = payload & 0x7FF;
        pol_ = static_cast<std::uint8_t>((payload >> 11) & 1);
        return;
      case 0x4:
      case 0x5: {
        const int bits = (w >> 12) == 0x4 ? 12 : 8;
        for (int i = 0; i < bits; ++i)
          if (payload & (1u << i)) emit_inside(out, time(), base_x_ + i, y_, pol_);
        base_x_ += bits;
        return;
      }
      case 0x6: time_low_ = payload; return;
      case 0x8:
        if (have_high_ && static_cast<int>(payload) + 2048 <= static_cast<int>(time_high12_))
          wrap_ += std::int64_t{1} << 24;
        time_high12_ = payload;
        have_high_ = true;
        return;
      case 0xA: skip("external_triggers"); return;
      case 0xD: skip("imu_words"); return;
      case 0x7:
      case 0xE:
      case 0xF: skip("other_words"); return;
      default: count("unknown_word_type"); return;
    }
  }

  [[nodiscard]] std::int64_t time() const noexcept {
    return wrap_ + ((static_cast<std::int64_t>(time_high12_) << 12) | time_low_);
  }

  int version_;
  std::uint64_t data_start_ = 0;
  bool failed_ = false;
  std::int64_t time_high_ = 0;  // EVT 2.0
  int y_ = 0, base_x_ = 0;      // EVT 3.0 state
  std::uint8_t pol_ = 0;
  std::uint16_t time_low_ = 0, time_high12_ = 0;
  bool have_high_ = false;
  std::int64_t wrap_ = 0;
};

}  // namespace

std::unique_ptr<EventReader> make_evt_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o, int version) {
  return std::make_unique<EvtReader>(std::move(src), o, version);
}

}  // namespace horizon::io::detail
