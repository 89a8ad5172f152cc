// src/io/event_reader.cpp — format names, content detection, reader factory.
#include "horizon/io/event_reader.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <stdexcept>

#include "horizon/error.hpp"
#include "readers.hpp"

namespace horizon::io {

std::string_view to_string(Format f) noexcept {
  switch (f) {
    case Format::kAedat2: return "aedat2";
    case Format::kAedat31: return "aedat3";
    case Format::kAedat4: return "aedat4";
    case Format::kEcdText: return "text";
    case Format::kRosBag1: return "rosbag1";
    case Format::kRosBag2: return "rosbag2";
    case Format::kEvt2: return "evt2";
    case Format::kEvt3: return "evt3";
    case Format::kCapture: return "capture";
    case Format::kMcap: return "mcap";
    case Format::kDat: return "dat";
    case Format::kHdf5: return "hdf5";
    case Format::kUnknown: break;
  }
  return "unknown";
}

std::optional<Format> parse_format(std::string_view n) noexcept {
  if (n == "aedat2" || n == "aedat") return Format::kAedat2;
  if (n == "aedat3" || n == "aedat31") return Format::kAedat31;
  if (n == "aedat4") return Format::kAedat4;
  if (n == "text" || n == "ecd" || n == "txt") return Format::kEcdText;
  if (n == "rosbag1" || n == "bag") return Format::kRosBag1;
  if (n == "rosbag2" || n == "db3") return Format::kRosBag2;
  if (n == "evt2") return Format::kEvt2;
  if (n == "evt3") return Format::kEvt3;
  if (n == "capture" || n == "hcap") return Format::kCapture;
  if (n == "mcap") return Format::kMcap;
  if (n == "dat") return Format::kDat;
  if (n == "hdf5" || n == "h5") return Format::kHdf5;
  return std::nullopt;
}

std::string ReadError::message() const {
  return file + ": at byte " + std::to_string(offset) + ": expected " + expected;
}

bool EventReader::fault(std::uint64_t offset, std::string expected) {
  errors_.push_back(ReadError{info_.file, offset, std::move(expected)});
  return options_.keep_going;
}

void EventReader::skip_event_data(const std::string& kind, std::uint64_t n, const std::string& warning) {
  auto& k = skipped_[kind];
  if (k == 0 && !warning.empty()) warnings_.push_back(warning);
  k += n;
  skipped_event_data_ = true;
}

StreamInfo& EventReader::stream(const std::string& name, const std::string& type, const std::string& encoding) {
  for (auto& s : streams_)
    if (s.name == name && s.type == type && s.encoding == encoding) return s;
  streams_.emplace_back(name, type, encoding);
  return streams_.back();
}

ReadStatus EventReader::next_view(BatchView& out) {
  const auto st = next(view_batch_);
  out.events = view_batch_.events;
  out.imu = view_batch_.imu;
  out.triggers = view_batch_.triggers;
  out.arrival_ns = view_batch_.arrival_ns;
  return st;
}

namespace {

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

// "t x y p" with a decimal time: the Event Camera Dataset text layout.
bool looks_like_ecd_line(std::string_view s) {
  int fields = 0;
  std::size_t i = 0;
  while (i < s.size() && s[i] != '\n') {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size() || s[i] == '\n' || s[i] == '\r') break;
    const std::size_t start = i;
    while (i < s.size() &&
           (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.' || s[i] == '-' || s[i] == 'e' || s[i] == '+'))
      ++i;
    if (i == start) return false;
    ++fields;
  }
  return fields == 4;
}

}  // namespace

Format detect_format(ByteSource& src) {
  std::array<std::byte, 4096> head{};
  const std::size_t n = src.read_at(0, head);
  const std::string_view s(reinterpret_cast<const char*>(head.data()), n);
  if (starts_with(s, "#!AER-DAT2.0")) return Format::kAedat2;
  if (starts_with(s, "#!AER-DAT3")) return Format::kAedat31;
  if (starts_with(s, "#!AER-DAT4.0")) return Format::kAedat4;
  if (starts_with(s, "#ROSBAG V2.0\n")) return Format::kRosBag1;
  if (starts_with(s, std::string_view("SQLite format 3\0", 16))) return Format::kRosBag2;
  if (starts_with(s, "HZNCAP01")) return Format::kCapture;
  if (starts_with(s, std::string_view("\x89MCAP0\r\n", 8))) return Format::kMcap;
  // HDF5: the superblock signature at 0 or at a user-block offset of 512, 1024 or 2048 bytes.
  for (std::size_t at : {0, 512, 1024, 2048})
    if (s.size() >= at + 8 && s.substr(at, 8) == std::string_view("\x89HDF\r\n\x1a\n", 8)) return Format::kHdf5;
  if (starts_with(s, "%")) {
    // Prophesee RAW: "% evt 2.0", "% evt 3.0" or "% format EVT3;..." in the header.
    std::string lower;
    for (char c : s) lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    if (lower.find("% evt 3.0") != std::string::npos || lower.find("format evt3") != std::string::npos)
      return Format::kEvt3;
    if (lower.find("% evt 2.0") != std::string::npos || lower.find("format evt2") != std::string::npos)
      return Format::kEvt2;
    // Prophesee DAT: "% Data file containing CD events" / "% Version N", binary records after.
    if (lower.find("% data file containing") != std::string::npos || lower.find("% version ") != std::string::npos)
      return Format::kDat;
    return Format::kUnknown;
  }
  // ECD text written by `horizon convert --to text` starts with "# geometry WxH".
  if (starts_with(s, "# geometry ")) {
    const auto nl = s.find('\n');
    if (nl != std::string_view::npos && looks_like_ecd_line(s.substr(nl + 1))) return Format::kEcdText;
  }
  // jAER files without a version line but with a '#' header: AEDAT 2.0 layout.
  if (starts_with(s, "#") && s.find("AEDAT") == std::string_view::npos && s.find("\r\n") != std::string_view::npos)
    return Format::kAedat2;
  if (looks_like_ecd_line(s)) return Format::kEcdText;
  return Format::kUnknown;
}

namespace {

std::filesystem::path resolve_dir(const std::filesystem::path& p) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(p)) return p;
  if (fs::exists(p / "events.txt")) return p / "events.txt";
  std::vector<fs::path> bags;
  for (const auto& e : fs::directory_iterator(p))
    if (e.path().extension() == ".db3" || e.path().extension() == ".mcap") bags.push_back(e.path());
  std::sort(bags.begin(), bags.end());
  if (bags.size() > 1)
    throw InputError(p.string() + ": bag folder holds " + std::to_string(bags.size()) +
                     " storage files (split bag); name one of them, e.g. " + bags.front().string());
  if (!bags.empty()) return bags.front();
  throw InputError(p.string() + ": directory holds neither events.txt nor a *.db3 / *.mcap bag");
}

}  // namespace

Format detect_format(const std::filesystem::path& path) {
  auto src = open_file_source(resolve_dir(path));
  return detect_format(*src);
}

namespace {

/// True when `detected` came from a signature the file itself carries (a magic number or a
/// format line), not from a guess: ECD text (a line of numbers) and a jAER '#' header without
/// "#!AER-DAT2.0" are guesses that --format may overrule.
bool has_signature(ByteSource& src, Format detected) {
  if (detected == Format::kUnknown || detected == Format::kEcdText) return false;
  if (detected != Format::kAedat2) return true;
  std::array<std::byte, 12> head{};
  const std::size_t n = src.read_at(0, head);
  return n == head.size() && std::memcmp(head.data(), "#!AER-DAT2.0", head.size()) == 0;
}

}  // namespace

std::unique_ptr<EventReader> open_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& options) {
  const Format detected = detect_format(*src);
  // --format overrides detection where the content names no format; a file whose own
  // signature says it is another format is refused, not decoded as garbage.
  if (options.format && detected != *options.format && has_signature(*src, detected))
    throw InputError(src->name() + ": at byte 0: the content is " + std::string(to_string(detected)) + ", not " +
                     std::string(to_string(*options.format)) + " (--format); drop --format to read it as " +
                     std::string(to_string(detected)));
  const Format f = options.format ? *options.format : detected;
  switch (f) {
    case Format::kAedat2: return detail::make_aedat2_reader(std::move(src), options);
    case Format::kAedat31: return detail::make_aedat31_reader(std::move(src), options);
    case Format::kAedat4: return detail::make_aedat4_reader(std::move(src), options);
    case Format::kEcdText: return detail::make_ecd_reader(std::move(src), options);
    case Format::kRosBag1: return detail::make_rosbag1_reader(std::move(src), options);
    case Format::kRosBag2: return detail::make_rosbag2_reader(std::move(src), options);
    case Format::kEvt2: return detail::make_evt_reader(std::move(src), options, 2);
    case Format::kEvt3: return detail::make_evt_reader(std::move(src), options, 3);
    case Format::kCapture: return detail::make_capture_reader(std::move(src), options);
    case Format::kMcap: return detail::make_mcap_reader(std::move(src), options);
    case Format::kDat: return detail::make_dat_reader(std::move(src), options);
    case Format::kHdf5: return detail::make_hdf5_reader(std::move(src), options);
    case Format::kUnknown: break;
  }
  throw InputError(src->name() +
                   ": at byte 0: expected a known event-file header (AEDAT 2/3.1/4, ROS 1/2 bag, MCAP, "
                   "Prophesee RAW/DAT, HDF5, horizon capture or 't x y p' text); use --format to override");
}

std::unique_ptr<EventReader> open_reader(const std::filesystem::path& path, const ReaderOptions& options) {
  return open_reader(open_file_source(resolve_dir(path)), options);
}

namespace detail {

bool geometry_for_camera(std::string_view m, events::SensorGeometry& g) {
  auto has = [&](std::string_view k) { return m.find(k) != std::string_view::npos; };
  if (has("DAVIS346") || has("Davis346"))
    g = events::kDavis346;
  else if (has("DAVIS240") || has("Davis240") || has("SBret21"))
    g = events::kDavis240;
  else if (has("DVS128") || has("Dvs128"))
    g = events::kDvs128;
  else if (has("DAVIS128"))
    g = {128, 128};
  else if (has("DAVIS208"))
    g = {208, 192};
  else if (has("DAVIS640") || has("DAVISHet640"))
    g = {640, 480};
  else if (has("DVXplorer") || has("DVXPLORER"))
    g = {640, 480};
  else
    return false;
  return true;
}

bool read_line(BufferedInput& in, std::string& line, std::size_t max) {
  line.clear();
  bool feed = false;
  while (line.size() < max) {
    auto chunk = in.peek(std::min<std::size_t>(4096, max - line.size()));
    if (chunk.empty()) break;
    const auto* p = reinterpret_cast<const char*>(chunk.data());
    if (const void* nl = std::memchr(p, '\n', chunk.size())) {
      const auto n = static_cast<std::size_t>(static_cast<const char*>(nl) - p);
      line.append(p, n);
      in.skip(n + 1);
      feed = true;
      break;
    }
    line.append(p, chunk.size());
    in.skip(chunk.size());
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return feed;
}

}  // namespace detail
}  // namespace horizon::io
