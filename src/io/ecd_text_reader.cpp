// src/io/ecd_text_reader.cpp — Event Camera Dataset text: events.txt "t x y p" [s],
// plus calib.txt, imu.txt (m/s², rad/s) and groundtruth.txt next to it when present.
//
// Times are parsed as exact decimals and rounded to the nearest µs. The
// resolution is not stored; the dataset's DAVIS240C (240x180) is assumed.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "horizon/units.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

// Parses a decimal seconds field to ns exactly (up to 9 fractional digits).
bool parse_seconds_ns(std::string_view s, std::int64_t& ns) {
  bool neg = false;
  if (!s.empty() && s[0] == '-') {
    neg = true;
    s.remove_prefix(1);
  }
  const auto dot = s.find('.');
  const std::string_view ip = s.substr(0, dot);
  std::int64_t sec = 0;
  if (ip.empty() && dot == std::string_view::npos) return false;
  if (!ip.empty()) {
    auto r = std::from_chars(ip.data(), ip.data() + ip.size(), sec);
    if (r.ec != std::errc{} || r.ptr != ip.data() + ip.size() || sec > 9'000'000'000LL) return false;
  }
  std::int64_t frac = 0;
  int digits = 0;
  if (dot != std::string_view::npos) {
    for (char c : s.substr(dot + 1)) {
      if (c < '0' || c > '9') return false;
      if (digits < 9) {
        frac = frac * 10 + (c - '0');
        ++digits;
      } else if (digits == 9 && c >= '5') {  // round beyond ns
        ++frac;
        ++digits;
      }
    }
    for (int d = std::min(digits, 9); d < 9; ++d) frac *= 10;
  }
  ns = sec * 1'000'000'000LL + frac;
  if (neg) ns = -ns;
  return true;
}

std::int64_t ns_to_us_round(std::int64_t ns) { return ns >= 0 ? (ns + 500) / 1000 : -((-ns + 500) / 1000); }

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> f;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',')) ++i;
    const std::size_t s = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != ',') ++i;
    if (i > s) f.push_back(line.substr(s, i - s));
  }
  return f;
}

template <class T>
bool parse_num(std::string_view s, T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    // from_chars for double is available in libstdc++ 11+.
    auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc{} && r.ptr == s.data() + s.size();
  } else {
    auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc{} && r.ptr == s.data() + s.size();
  }
}

// Reads one line of events.txt or imu.txt (without CR LF); false at end of input.
bool next_line(BufferedInput& in, std::string& line) {
  if (in.at_end()) return false;
  read_line(in, line, 1u << 20);
  return true;
}

class EcdReader final : public StreamReader {
 public:
  EcdReader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : StreamReader(std::move(src), o, Format::kEcdText) {
    info_.camera = "DAVIS240C";
    info_.geometry = events::kDavis240;
    info_.geometry_known = true;
    info_.attributes["geometry"] = "assumed (DAVIS240C; not stored in the file)";
    const auto dir = src_->path().parent_path();
    if (!src_->path().empty()) load_side_files(dir);
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (failed_) return ReadStatus::kError;
    const std::size_t want = std::max<std::size_t>(1, options_.batch_events);
    while (out.events.size() < want) {
      const std::uint64_t at = in_.offset();
      if (!next_line(in_, line_)) break;
      if (line_.empty()) continue;
      if (line_[0] == '#') {
        // "# geometry WxH" (written by `horizon convert --to text`) replaces the assumed size.
        unsigned w = 0, h = 0;
        if (std::sscanf(line_.c_str(), "# geometry %ux%u", &w, &h) == 2 && w > 0 && h > 0 && w < 65536 && h < 65536) {
          info_.geometry = {static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
          info_.camera.clear();
          assumed_ = false;
          info_.attributes.erase("geometry");
        }
        continue;
      }
      const auto f = split_ws(line_);
      std::int64_t ns = 0;
      int x = 0, y = 0, p = 0;
      if (f.size() != 4 || !parse_seconds_ns(f[0], ns) || !parse_num(f[1], x) || !parse_num(f[2], y) ||
          !parse_num(f[3], p) || (p != 0 && p != 1 && p != -1)) {
        if (!fault(at, "a 't x y p' line (seconds, integer x, integer y, polarity 0/1)")) {
          failed_ = true;
          break;
        }
        continue;
      }
      if (!info_.geometry.contains(x, y)) {
        if (x < 0 || y < 0 || x > 32767 || y > 32767 || !assumed_) {
          count("address_out_of_range");
          continue;
        }
        count("outside_assumed_geometry");  // kept: the 240x180 size was only assumed
      }
      emit(out, ns_to_us_round(ns), x, y, p == 1 ? 1 : 0);
    }
    const bool end = in_.at_end();
    drain_imu(out, end ? INT64_MAX : (out.events.empty() ? INT64_MIN : out.events.back().t_us));
    if (out.events.empty() && out.imu.empty()) return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
    return ReadStatus::kOk;
  }

 private:
  void load_side_files(const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    std::string line;
    if (std::ifstream c(dir / "calib.txt"); c && std::getline(c, line)) {
      std::istringstream ss(line);
      std::array<double, 9> k{};
      int n = 0;
      while (n < 9 && ss >> k[static_cast<std::size_t>(n)]) ++n;
      if (n >= 4) {
        info_.calibration = k;
        info_.attributes["calib"] = (dir / "calib.txt").string();
      }
    }
    if (std::ifstream g(dir / "groundtruth.txt"); g) {
      while (std::getline(g, line)) {
        const auto f = split_ws(line);
        std::int64_t ns = 0;
        if (f.size() < 8 || !parse_seconds_ns(f[0], ns)) continue;
        PoseSample p;
        p.t_us = ns_to_us_round(ns);
        bool ok = true;
        for (std::size_t i = 0; i < 3; ++i) ok &= parse_num(f[1 + i], p.position_m[i]);
        for (std::size_t i = 0; i < 4; ++i) ok &= parse_num(f[4 + i], p.quat_xyzw[i]);
        if (ok) ground_truth_.push_back(p);
      }
      info_.attributes["groundtruth_poses"] = std::to_string(ground_truth_.size());
    }
    if (fs::exists(dir / "imu.txt")) {
      imu_src_ = open_file_source(dir / "imu.txt");
      imu_in_ = std::make_unique<BufferedInput>(*imu_src_, 1 << 16);
      info_.attributes["imu"] = (dir / "imu.txt").string();
    }
  }

  // Emits imu.txt samples with t ≤ until (one look-ahead sample kept).
  void drain_imu(Batch& out, std::int64_t until) {
    if (!imu_in_) return;
    for (;;) {
      if (!have_imu_) {
        std::string line;
        if (!next_line(*imu_in_, line)) return;
        const auto f = split_ws(line);
        std::int64_t ns = 0;
        if (f.size() < 7 || !parse_seconds_ns(f[0], ns)) {
          count("imu_malformed");
          continue;
        }
        double v[6];
        bool ok = true;
        for (std::size_t i = 0; i < 6; ++i) ok &= parse_num(f[1 + i], v[i]);
        if (!ok) {
          count("imu_malformed");
          continue;
        }
        pending_imu_.t_us = ns_to_us_round(ns);
        for (std::size_t i = 0; i < 3; ++i) {
          pending_imu_.accel_g[i] = static_cast<float>(v[i] / 9.80665);
          pending_imu_.gyro_dps[i] = static_cast<float>(v[3 + i] * 180.0 / units::kPi);
        }
        have_imu_ = true;
      }
      if (pending_imu_.t_us > until) return;
      out.imu.push_back(pending_imu_);
      have_imu_ = false;
    }
  }

  std::string line_;
  bool failed_ = false;
  bool assumed_ = true;
  std::unique_ptr<ByteSource> imu_src_;
  std::unique_ptr<BufferedInput> imu_in_;
  ImuSample pending_imu_;
  bool have_imu_ = false;
};

}  // namespace

std::unique_ptr<EventReader> make_ecd_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<EcdReader>(std::move(src), o);
}

}  // namespace horizon::io::detail
