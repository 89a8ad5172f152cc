// src/io/capture.cpp — horizon capture writer/reader (docs/capture-format.md).
#include "horizon/io/capture.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "compression.hpp"
#include "horizon/error.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "readers.hpp"

namespace horizon::io {
namespace {

constexpr char kMagic[8] = {'H', 'Z', 'N', 'C', 'A', 'P', '0', '1'};
constexpr char kEndMagic[8] = {'H', 'Z', 'N', 'E', 'N', 'D', '0', '1'};
constexpr char kChunkMagic[4] = {'H', 'C', 'H', 'K'};
constexpr char kIndexMagic[4] = {'H', 'I', 'D', 'X'};
constexpr std::size_t kChunkHeaderBytes = 40;
constexpr std::size_t kIndexEntryBytes = 32;
constexpr std::size_t kTransferHeaderBytes = 12;
constexpr std::uint32_t kFlagZstd = 1;
constexpr std::uint32_t kMaxHeaderBytes = 16u << 20;

using detail::load_le;
using detail::store_le;

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '\\')
      o += "\\\\";
    else if (c == '\n')
      o += "\\n";
    else
      o += c;
  }
  return o;
}
std::string unescape(std::string_view s) {
  std::string o;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      ++i;
      o += s[i] == 'n' ? '\n' : s[i];
    } else {
      o += s[i];
    }
  }
  return o;
}

std::string header_text(const CaptureHeader& h) {
  std::string t;
  auto kv = [&](const std::string& k, const std::string& v) { t += k + "=" + escape(v) + "\n"; };
  kv("format", "horizon-capture 1");
  kv("camera", h.camera_model);
  kv("serial", h.serial);
  kv("width", std::to_string(h.width));
  kv("height", std::to_string(h.height));
  kv("clock.arrival", "CLOCK_MONOTONIC ns");
  kv("clock.monotonic_start_ns", std::to_string(h.monotonic_start_ns));
  kv("clock.realtime_start_ns", std::to_string(h.realtime_start_ns));
  kv("host", h.host);
  for (const auto& [k, v] : h.config) kv("config." + k, v);
  return t;
}

/// Grows with 1/8 headroom: chunk sizes vary by a few bytes around chunk_bytes, and a
/// fresh 1 MiB buffer costs ~256 page faults on first touch, so it should happen once.
void reserve(ByteBuffer& b, std::size_t n, std::size_t keep = 0) {
  if (n > b.capacity()) b.grow(n + n / 8, keep);
}

}  // namespace

// ---------------------------------------------------------------- writer

CaptureWriter::CaptureWriter(const std::filesystem::path& path, const CaptureHeader& header,
                             CaptureWriterOptions options)
    : f_(path.string()), options_(options) {
  const std::string text = header_text(header);
  write_raw(kMagic, 8);
  const auto n = static_cast<std::uint32_t>(text.size());
  write_raw(&n, 4);
  write_raw(text.data(), text.size());
  const auto crc = crc32(std::as_bytes(std::span(text)));
  write_raw(&crc, 4);
}

CaptureWriter::~CaptureWriter() {
  if (!f_.is_open()) return;
  try {
    close();
  } catch (...) {
    // Destructors must not throw; close() explicitly to see errors.
  }
}

void CaptureWriter::write_raw(const void* p, std::size_t n) { f_.write(p, n); }

void CaptureWriter::write_transfer(events::HostTimeNs arrival_ns, std::span<const std::byte> bytes) {
  if (!f_.is_open()) throw RuntimeFailure(f_.path() + ": write after close");
  if (chunk_transfers_ == 0) chunk_first_ = arrival_ns;
  chunk_last_ = arrival_ns;
  const std::size_t at = chunk_.size();
  chunk_.resize(at + kTransferHeaderBytes + bytes.size());
  store_le<std::int64_t>(chunk_.data() + at, arrival_ns);
  store_le<std::uint32_t>(chunk_.data() + at + 8, static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::memcpy(chunk_.data() + at + kTransferHeaderBytes, bytes.data(), bytes.size());
  ++chunk_transfers_;
  ++transfers_;
  if (chunk_.size() >= options_.chunk_bytes) flush();
}

void CaptureWriter::flush() {
  if (!f_.is_open()) return;
  if (chunk_transfers_ > 0) {
    std::span<const std::byte> stored(chunk_);
    std::uint32_t flags = 0;
    if (options_.zstd) {
      detail::zstd_compress(chunk_, packed_, options_.zstd_level);
      stored = packed_;
      flags |= kFlagZstd;
    }
    std::array<std::byte, kChunkHeaderBytes> h{};
    std::memcpy(h.data(), kChunkMagic, 4);
    store_le<std::uint32_t>(h.data() + 4, flags);
    store_le<std::uint32_t>(h.data() + 8, static_cast<std::uint32_t>(stored.size()));
    store_le<std::uint32_t>(h.data() + 12, static_cast<std::uint32_t>(chunk_.size()));
    store_le<std::uint32_t>(h.data() + 16, chunk_transfers_);
    store_le<std::uint32_t>(h.data() + 20, crc32(stored));
    store_le<std::int64_t>(h.data() + 24, chunk_first_);
    store_le<std::int64_t>(h.data() + 32, chunk_last_);
    index_.push_back({f_.offset(), chunk_first_, chunk_last_, chunk_transfers_});
    write_raw(h.data(), h.size());
    write_raw(stored.data(), stored.size());
    chunk_.clear();
    chunk_transfers_ = 0;
  }
  f_.flush();
}

void CaptureWriter::close() {
  if (!f_.is_open()) return;
  flush();
  const std::uint64_t index_at = f_.offset();
  std::vector<std::byte> idx(8 + kIndexEntryBytes * index_.size());
  std::memcpy(idx.data(), kIndexMagic, 4);
  store_le<std::uint32_t>(idx.data() + 4, static_cast<std::uint32_t>(index_.size()));
  for (std::size_t i = 0; i < index_.size(); ++i) {
    std::byte* p = idx.data() + 8 + kIndexEntryBytes * i;
    store_le<std::uint64_t>(p, index_[i].offset);
    store_le<std::int64_t>(p + 8, index_[i].first_ns);
    store_le<std::int64_t>(p + 16, index_[i].last_ns);
    store_le<std::uint32_t>(p + 24, index_[i].transfers);
  }
  const auto crc = crc32(idx);
  write_raw(idx.data(), idx.size());
  write_raw(&crc, 4);
  write_raw(&index_at, 8);
  write_raw(kEndMagic, 8);
  if (!f_.close()) throw RuntimeFailure(f_.path() + ": flush failed");
}

// ---------------------------------------------------------------- reader

CaptureReader::~CaptureReader() = default;
CaptureReader::CaptureReader(CaptureReader&&) noexcept = default;
CaptureReader& CaptureReader::operator=(CaptureReader&&) noexcept = default;

CaptureReader::CaptureReader(std::unique_ptr<ByteSource> src, bool keep_going)
    : src_(std::move(src)), keep_going_(keep_going) {
  const auto& file = src_->name();
  auto fail = [&](std::uint64_t off, const std::string& what) {
    throw InputError(ReadError{file, off, what}.message());
  };
  std::array<std::byte, 12> head{};
  if (src_->read_at(0, head) != head.size() || std::memcmp(head.data(), kMagic, 8) != 0)
    fail(0, "the capture magic \"HZNCAP01\"");
  const auto n = load_le<std::uint32_t>(head.data() + 8);
  if (n > kMaxHeaderBytes || 12ull + n + 4 > src_->size()) fail(8, "a header size within the file");
  std::vector<std::byte> text(n + 4);
  src_->read_at(12, text);
  if (crc32(std::span<const std::byte>(text.data(), n)) != load_le<std::uint32_t>(text.data() + n))
    fail(12, "a header whose CRC-32 matches");
  std::string_view s(reinterpret_cast<const char*>(text.data()), n);
  while (!s.empty()) {
    const auto nl = s.find('\n');
    const auto line = s.substr(0, nl);
    s = nl == std::string_view::npos ? std::string_view{} : s.substr(nl + 1);
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    const auto key = line.substr(0, eq);
    const std::string v = unescape(line.substr(eq + 1));
    auto num = [&](auto& out) { std::from_chars(v.data(), v.data() + v.size(), out); };
    if (key == "camera")
      header_.camera_model = v;
    else if (key == "serial")
      header_.serial = v;
    else if (key == "width")
      num(header_.width);
    else if (key == "height")
      num(header_.height);
    else if (key == "clock.monotonic_start_ns")
      num(header_.monotonic_start_ns);
    else if (key == "clock.realtime_start_ns")
      num(header_.realtime_start_ns);
    else if (key == "host")
      header_.host = v;
    else if (key.substr(0, 7) == "config.")
      header_.config.emplace_back(std::string(key.substr(7)), v);
  }
  first_chunk_ = 12ull + n + 4;
  pos_ = first_chunk_;
  data_end_ = src_->size();
  // Trailer + index (optional: absent when the writer did not close).
  const auto size = src_->size();
  std::array<std::byte, 16> tr{};
  if (size >= first_chunk_ + 16 + 12 && src_->read_at(size - 16, tr) == 16 &&
      std::memcmp(tr.data() + 8, kEndMagic, 8) == 0) {
    const auto at = load_le<std::uint64_t>(tr.data());
    std::array<std::byte, 8> ih{};
    if (at >= first_chunk_ && at + 8 <= size - 16 && src_->read_at(at, ih) == 8 &&
        std::memcmp(ih.data(), kIndexMagic, 4) == 0) {
      const auto count = load_le<std::uint32_t>(ih.data() + 4);
      if (at + 8 + std::uint64_t{count} * kIndexEntryBytes + 4 == size - 16) {
        std::vector<std::byte> idx(8 + std::size_t{count} * kIndexEntryBytes + 4);
        src_->read_at(at, idx);
        if (crc32(std::span<const std::byte>(idx.data(), idx.size() - 4)) ==
            load_le<std::uint32_t>(idx.data() + idx.size() - 4)) {
          for (std::uint32_t i = 0; i < count; ++i) {
            const std::byte* p = idx.data() + 8 + kIndexEntryBytes * i;
            index_offsets_.push_back(load_le<std::uint64_t>(p));
            index_first_ns_.push_back(load_le<std::int64_t>(p + 8));
          }
          index_ok_ = true;
          data_end_ = at;
        }
      }
    }
  }
}

bool CaptureReader::resync(std::uint64_t from) {
  // Scan forward for the next chunk magic (keep-going after a corrupt chunk).
  std::vector<std::byte> buf(1 << 16);
  std::uint64_t at = from;
  while (at + 4 <= data_end_) {
    const std::size_t got =
        src_->read_at(at, std::span<std::byte>(buf.data(), std::min<std::uint64_t>(buf.size(), data_end_ - at)));
    if (got < 4) break;
    for (std::size_t i = 0; i + 4 <= got; ++i)
      if (std::memcmp(buf.data() + i, kChunkMagic, 4) == 0) {
        pos_ = at + i;
        return true;
      }
    at += got - 3;
  }
  pos_ = data_end_;
  return false;
}

void CaptureReader::stage_begin(bool into_next) {
  st_ = Stage{};
  st_.into_next = into_next;
  if (failed_ || pos_ >= data_end_) {
    st_.phase = Stage::Phase::kEnd;
    return;
  }
  const std::uint64_t at = pos_;
  st_.at = at;
  auto bad = [&](std::string what) {
    st_.what = std::move(what);
    st_.phase = Stage::Phase::kBad;
  };
  std::array<std::byte, kChunkHeaderBytes> h{};
  if (src_->read_at(at, h) != h.size()) return bad("a 40-byte chunk header (file truncated)");
  if (std::memcmp(h.data(), kChunkMagic, 4) != 0) return bad("the chunk magic \"HCHK\"");
  st_.flags = load_le<std::uint32_t>(h.data() + 4);
  st_.stored = load_le<std::uint32_t>(h.data() + 8);
  st_.raw = load_le<std::uint32_t>(h.data() + 12);
  st_.crc = load_le<std::uint32_t>(h.data() + 20);
  if (at + kChunkHeaderBytes + st_.stored > data_end_)
    return bad("a chunk payload of " + std::to_string(st_.stored) + " bytes (file truncated)");
  if (st_.raw > detail::kMaxDecompressedBytes) return bad("a chunk of at most 256 MiB");
  // Grow-only buffers, not zeroed: no per-chunk allocation or memset.
  const bool zstd = (st_.flags & kFlagZstd) != 0;
  reserve(zstd ? stored_ : into_next ? next_ : chunk_, st_.stored);
  st_.phase = Stage::Phase::kPayload;
}

bool CaptureReader::stage_step(std::size_t& budget) {
  const bool zstd = (st_.flags & kFlagZstd) != 0;
  ByteBuffer& out = st_.into_next ? next_ : chunk_;
  auto bad = [&](std::string what) {
    st_.what = std::move(what);
    st_.phase = Stage::Phase::kBad;
    return false;
  };
  while (budget > 0) {
    if (st_.phase == Stage::Phase::kPayload) {
      // Read and CRC-check the payload piece by piece (the CRC continues across pieces).
      ByteBuffer& dst = zstd ? stored_ : out;
      const std::size_t n = std::min<std::size_t>(budget, st_.stored - st_.read);
      const std::span<std::byte> piece(dst.data() + st_.read, n);
      if (n > 0) {
        if (src_->read_at(st_.at + kChunkHeaderBytes + st_.read, piece) != n)
          return bad("a chunk payload of " + std::to_string(st_.stored) + " bytes (read failed)");
        st_.crc_run = crc32(piece, st_.crc_run);
        st_.read += n;
        budget -= n;
      }
      if (st_.read < st_.stored) continue;
      if (st_.crc_run != st_.crc) return bad("a chunk payload whose CRC-32 matches");
      if (!zstd) {
        st_.len = st_.stored;
        st_.phase = Stage::Phase::kReady;
        return false;
      }
      if (!zstd_) zstd_ = std::make_unique<detail::ZstdDecoder>();
      st_.phase = Stage::Phase::kInflate;
      reserve(out, std::size_t{st_.raw} + 1);  // +1: a frame larger than the header says is seen
      if (budget != std::numeric_limits<std::size_t>::max()) zstd_->begin_frame();
      continue;
    }
    if (st_.phase != Stage::Phase::kInflate) return false;
    const std::span<const std::byte> payload(stored_.data(), st_.stored);
    std::string why;
    if (budget == std::numeric_limits<std::size_t>::max() && st_.produced == 0 && st_.in_pos == 0) {
      // Unbounded (a load inside next_transfer*): the whole frame in one call, straight into out.
      std::size_t got = 0;
      if (!zstd_->decompress(payload, out, got, why, st_.raw) || got != st_.raw)
        return bad("a zstd chunk of " + std::to_string(st_.raw) + " bytes");
      st_.len = got;
      st_.phase = Stage::Phase::kReady;
      return false;
    }
    const std::size_t in_before = st_.in_pos, out_before = st_.produced;
    const auto r =
        zstd_->decompress_step(payload, st_.in_pos, out.data(), std::size_t{st_.raw} + 1, st_.produced, budget, why);
    if (r == detail::ZstdDecoder::Step::kFailed || (r == detail::ZstdDecoder::Step::kDone && st_.produced != st_.raw))
      return bad("a zstd chunk of " + std::to_string(st_.raw) + " bytes");
    if (r == detail::ZstdDecoder::Step::kDone) {
      st_.len = st_.produced;
      st_.phase = Stage::Phase::kReady;
      return false;
    }
    // Work = bytes written + bytes taken (a block is decoded whole, so one call may exceed the budget).
    budget -= std::min(budget, std::max<std::size_t>(st_.produced - out_before + (st_.in_pos - in_before), 1));
  }
  return st_.phase == Stage::Phase::kPayload || st_.phase == Stage::Phase::kInflate;
}

bool CaptureReader::prefetched() const noexcept {
  switch (st_.phase) {
    case Stage::Phase::kReady:
    case Stage::Phase::kBad:
    case Stage::Phase::kEnd: return true;
    case Stage::Phase::kNone: return failed_ || pos_ >= data_end_;
    default: return false;
  }
}

bool CaptureReader::prefetch(std::size_t max_bytes) {
  if (failed_) return false;
  if (st_.phase == Stage::Phase::kNone) stage_begin(true);
  std::size_t budget = std::max<std::size_t>(max_bytes, 1);
  return stage_step(budget);
}

bool CaptureReader::next_ready() const noexcept {
  return failed_ || chunk_len_ - chunk_pos_ >= kTransferHeaderBytes || prefetched();
}

bool CaptureReader::load_chunk() {
  for (;;) {
    if (failed_) return false;
    if (st_.phase == Stage::Phase::kNone) stage_begin(false);  // nothing prefetched: load straight into chunk_
    std::size_t budget = std::numeric_limits<std::size_t>::max();
    stage_step(budget);
    switch (st_.phase) {
      case Stage::Phase::kReady:
        if (st_.into_next) std::swap(chunk_, next_);
        chunk_len_ = st_.len;
        chunk_pos_ = 0;
        pos_ = st_.at + kChunkHeaderBytes + st_.stored;
        st_ = Stage{};
        return true;
      case Stage::Phase::kBad: {
        // Reported now, after every transfer before it (a prefetch only recorded it).
        const std::uint64_t at = st_.at;
        errors_.push_back(ReadError{src_->name(), at, st_.what});
        st_ = Stage{};
        if (!keep_going_) {
          failed_ = true;
          return false;
        }
        if (!resync(at + 1)) return false;
        continue;
      }
      default:  // kEnd
        st_ = Stage{};
        return false;
    }
  }
}

bool CaptureReader::next_transfer_view(TransferView& out) {
  while (chunk_pos_ + kTransferHeaderBytes > chunk_len_) {
    if (chunk_pos_ != chunk_len_) {
      errors_.push_back(ReadError{src_->name(), pos_, "whole transfer records inside a chunk"});
      if (!keep_going_) {
        failed_ = true;
        return false;
      }
    }
    chunk_len_ = 0;
    chunk_pos_ = 0;
    if (!load_chunk()) return false;
  }
  const std::byte* p = chunk_.data() + chunk_pos_;
  const auto n = load_le<std::uint32_t>(p + 8);
  if (n > chunk_len_ - chunk_pos_ - kTransferHeaderBytes) {
    errors_.push_back(ReadError{src_->name(), pos_, "a transfer record that fits in its chunk"});
    chunk_pos_ = chunk_len_;
    if (!keep_going_) {
      failed_ = true;
      return false;
    }
    return next_transfer_view(out);
  }
  out.arrival_ns = load_le<std::int64_t>(p);
  out.bytes = std::span<const std::byte>(p + kTransferHeaderBytes, n);
  chunk_pos_ += kTransferHeaderBytes + n;
  return true;
}

bool CaptureReader::next_transfer(Transfer& out) {
  TransferView v;
  if (!next_transfer_view(v)) return false;
  out.arrival_ns = v.arrival_ns;
  out.bytes.assign(v.bytes.begin(), v.bytes.end());
  return true;
}

void CaptureReader::seek_arrival(events::HostTimeNs arrival_ns) {
  chunk_len_ = 0;
  chunk_pos_ = 0;
  st_ = Stage{};
  failed_ = false;
  pos_ = first_chunk_;
  if (index_offsets_.empty()) return;
  // Last chunk whose first arrival is ≤ the target (the target may lie inside it).
  auto it = std::upper_bound(index_first_ns_.begin(), index_first_ns_.end(), arrival_ns);
  if (it != index_first_ns_.begin()) --it;
  pos_ = index_offsets_[static_cast<std::size_t>(it - index_first_ns_.begin())];
}

// ---------------------------------------------------------------- EventReader adapter

namespace detail {
namespace {

class CaptureEventReader final : public EventReader {
 public:
  CaptureEventReader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : cap_(std::move(src), o.keep_going), dec_(cap_.header().width, cap_.header().height) {
    options_ = o;
    info_.format = Format::kCapture;
    info_.file = cap_.name();
    info_.camera = cap_.header().camera_model;
    info_.serial = cap_.header().serial;
    info_.geometry = {cap_.header().width, cap_.header().height};
    info_.geometry_known = true;
    for (const auto& [k, v] : cap_.header().config) info_.attributes["config." + k] = v;
    info_.attributes["indexed"] = cap_.indexed() ? "yes" : "no";
  }

  // One batch per transfer (its arrival time is the batch's), decoded straight
  // into a buffer that only grows: no copy of the transfer, no per-batch
  // zeroing of the event buffer, counters republished only when they change.
  ReadStatus next_view(BatchView& out) override {
    out = {};
    if (!cap_.next_transfer_view(t_)) {
      sync_errors();
      publish_counters();
      return cap_.errors().empty() || options_.keep_going ? ReadStatus::kEnd : ReadStatus::kError;
    }
    const std::size_t max_events = t_.bytes.size() / 2 + 2, max_imu = t_.bytes.size() / 30 + 2;
    if (events_.size() < max_events) events_.resize(max_events);
    if (imu_.size() < max_imu) imu_.resize(max_imu);
    const auto r = dec_.decode(t_.bytes, std::span<events::Event>(events_.data(), max_events),
                               std::span<protocol::WireImuSample>(imu_.data(), max_imu));
    imu_out_.clear();
    for (std::size_t i = 0; i < r.imu_samples; ++i) {
      const auto& w = imu_[i];
      ImuSample s;
      s.t_us = w.t_us;
      for (int k = 0; k < 3; ++k) {
        s.accel_g[static_cast<std::size_t>(k)] = static_cast<float>(w.accel_g(k));
        s.gyro_dps[static_cast<std::size_t>(k)] = static_cast<float>(w.gyro_dps(k));
      }
      s.temperature_c = static_cast<float>(w.temperature_c());
      imu_out_.push_back(s);
    }
    publish_counters();
    out.events = std::span<const events::Event>(events_.data(), r.events);
    out.imu = imu_out_;
    out.arrival_ns = t_.arrival_ns;
    return ReadStatus::kOk;
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    BatchView v;
    const auto st = next_view(v);
    out.events.assign(v.events.begin(), v.events.end());
    out.imu.assign(v.imu.begin(), v.imu.end());
    if (st == ReadStatus::kOk) out.arrival_ns = v.arrival_ns;
    return st;
  }

 private:
  void sync_errors() {
    for (std::size_t i = errors_.size(); i < cap_.errors().size(); ++i) errors_.push_back(cap_.errors()[i]);
  }
  void publish_counters() {
    const auto& c = dec_.counters();
    if (c.violations == published_.violations && c.aps_words == published_.aps_words &&
        c.external_events == published_.external_events && c.timestamp_resets == published_.timestamp_resets)
      return;
    published_ = c;
    for (std::size_t k = 0; k < protocol::kWireViolationKinds; ++k)
      if (c.violations[k]) violations_[protocol::to_string(static_cast<protocol::WireViolation>(k))] = c.violations[k];
    if (c.aps_words) skipped_["aps_words"] = c.aps_words;
    if (c.external_events) skipped_["external_events"] = c.external_events;
    if (c.timestamp_resets) skipped_["timestamp_resets"] = c.timestamp_resets;
  }

  CaptureReader cap_;
  protocol::DavisWireDecoder dec_;
  TransferView t_;
  std::vector<events::Event> events_;
  std::vector<protocol::WireImuSample> imu_;
  std::vector<ImuSample> imu_out_;
  protocol::WireCounters published_{};
};

}  // namespace

std::unique_ptr<EventReader> make_capture_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<CaptureEventReader>(std::move(src), o);
}

}  // namespace detail
}  // namespace horizon::io
