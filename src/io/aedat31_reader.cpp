// src/io/aedat31_reader.cpp — AEDAT 3.1: '#' header to "#!END-HEADER", then 28-byte
// packet headers + events. Polarity (type 1) and IMU6 (type 3) are decoded;
// special (type 0) and other packet types are skipped by size. Full time =
// eventTSOverflow << 31 | timestamp.
#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <string>

#include "readers.hpp"

#include "horizon/error.hpp"

namespace horizon::io::detail {
namespace {

class Aedat31Reader final : public StreamReader {
 public:
  Aedat31Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : StreamReader(std::move(src), o, Format::kAedat31) {
    parse_header();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    while (out.events.empty() && out.imu.empty()) {
      if (failed_) return ReadStatus::kError;
      if (in_.at_end()) return ReadStatus::kEnd;
      packet(out);
    }
    return ReadStatus::kOk;
  }

 private:
  void parse_header() {
    std::string line;
    bool ended = false;
    while (!in_.at_end()) {
      if (!read_line(in_, line, 1u << 20) && line.size() >= (1u << 20)) break;  // too long for a header line
      if (line.empty() || line[0] != '#') break;
      if (line == "#!END-HEADER") {
        ended = true;
        break;
      }
      if (line.rfind("#Source ", 0) == 0) {
        const auto colon = line.find(':');
        if (colon != std::string::npos) {
          std::string d = line.substr(colon + 1);
          d.erase(0, d.find_first_not_of(' '));
          info_.camera = d;
          info_.geometry_known = geometry_for_camera(d, info_.geometry);
        }
      }
    }
    if (!ended) header_error(in_.offset(), "the \"#!END-HEADER\" line of an AEDAT 3.1 header");
  }

  void packet(Batch& out) {
    const std::uint64_t at = in_.offset();
    std::byte h[28];
    if (!in_.read(h, 28)) {
      if (!fault(at, "a 28-byte AEDAT 3.1 packet header, found " + std::to_string(in_.remaining()) + " trailing bytes"))
        failed_ = true;
      in_.skip(in_.remaining());
      return;
    }
    const auto type = load_le<std::int16_t>(h);
    const auto size = load_le<std::int32_t>(h + 4);
    const auto overflow = load_le<std::int32_t>(h + 12);
    const auto capacity = load_le<std::int32_t>(h + 16);
    const auto number = load_le<std::int32_t>(h + 20);
    const std::uint64_t bytes =
        static_cast<std::uint64_t>(std::max(capacity, 0)) * static_cast<std::uint64_t>(std::max(size, 0));
    if (size <= 0 || capacity < 0 || number < 0 || number > capacity || bytes > in_.remaining()) {
      if (!fault(at, "a valid packet header (eventSize > 0, eventNumber ≤ eventCapacity, payload of " +
                         std::to_string(bytes) + " bytes within the file)"))
        failed_ = true;
      in_.skip(in_.remaining());  // no way to find the next header
      return;
    }
    const bool polarity = type == 1 && size >= 8;
    const bool imu = type == 3 && size >= 36;
    if (!polarity && !imu) {
      skip(type == 0 ? "special_packets" : "other_packets");
      in_.skip(bytes);
      return;
    }
    const std::int64_t hi = static_cast<std::int64_t>(overflow) << 31;
    // Only the first 8 (polarity) or 36 (IMU6) bytes of a record are used; the rest is
    // skipped, so a hostile eventSize (up to 2 GiB, legal when eventCapacity is 0) costs no
    // allocation. The whole payload was checked to lie within the file above.
    std::array<std::byte, 36> rec{};
    const std::size_t used = polarity ? 8 : 36;
    const std::uint64_t rest = static_cast<std::uint64_t>(size) - used;
    for (std::int32_t i = 0; i < number; ++i) {
      in_.read(rec.data(), used);
      in_.skip(rest);
      const auto data = load_le<std::uint32_t>(rec.data());
      const auto ts = load_le<std::int32_t>(rec.data() + 4);
      if (!(data & 1u)) continue;  // invalid (filtered) event
      const std::int64_t t = hi | static_cast<std::uint32_t>(ts);
      if (polarity) {
        const int x = static_cast<int>((data >> 17) & 0x7FFF), y = static_cast<int>((data >> 2) & 0x7FFF);
        emit_inside(out, t, x, y, static_cast<std::uint8_t>((data >> 1) & 1));
      } else {
        ImuSample s;
        s.t_us = t;
        for (std::size_t k = 0; k < 3; ++k) {
          s.accel_g[k] = load_le<float>(rec.data() + 8 + 4 * k);
          s.gyro_dps[k] = load_le<float>(rec.data() + 20 + 4 * k);
        }
        s.temperature_c = load_le<float>(rec.data() + 32);
        out.imu.push_back(s);
      }
    }
    in_.skip(static_cast<std::uint64_t>(capacity - number) * static_cast<std::uint64_t>(size));  // unused slots
  }

  bool failed_ = false;
};

}  // namespace

std::unique_ptr<EventReader> make_aedat31_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Aedat31Reader>(std::move(src), o);
}

}  // namespace horizon::io::detail
