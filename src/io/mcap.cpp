// src/io/mcap.cpp — MCAP records: summary-indexed and linear reading, chunked writing.
#include "mcap.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "compression.hpp"
#include "horizon/error.hpp"
#include "horizon/io/capture.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::uint8_t kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
                       kMessageIndex = 0x07, kChunkIndex = 0x08, kStatistics = 0x0B, kSummaryOffset = 0x0E,
                       kDataEnd = 0x0F;
constexpr std::uint64_t kMaxRecord = std::uint64_t{1} << 31;  // 2 GiB: no real chunk or record is larger

// Bounds-checked little-endian field reader over one record's content.
struct Rd {
  std::span<const std::byte> b;
  std::uint64_t p = 0;
  bool ok = true;
  template <class T>
  T get() {
    T v{};
    if (p > b.size() || b.size() - p < sizeof(T)) {
      ok = false;
      return v;
    }
    v = load_le<T>(b.data() + p);
    p += sizeof(T);
    return v;
  }
  std::span<const std::byte> take(std::uint64_t n) {
    if (!ok || p > b.size() || b.size() - p < n) {
      ok = false;
      return {};
    }
    const auto s = b.subspan(p, n);
    p += n;
    return s;
  }
  std::string str() {
    const auto s = take(get<std::uint32_t>());
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
};

struct Wr {
  std::vector<std::byte>& o;
  template <class T>
  void put(T v) {
    const auto at = o.size();
    o.resize(at + sizeof(T));
    std::memcpy(o.data() + at, &v, sizeof(T));
  }
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::byte*>(p);
    o.insert(o.end(), c, c + n);
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  // Record: opcode, u64 length (patched), content written by f.
  template <class F>
  void record(std::uint8_t op, F&& f) {
    put<std::uint8_t>(op);
    const auto len_at = o.size();
    put<std::uint64_t>(0);
    f();
    const std::uint64_t n = o.size() - len_at - 8;
    std::memcpy(o.data() + len_at, &n, 8);
  }
};

}  // namespace

McapSource::McapSource(ByteSource& src, std::string name) : src_(src), name_(std::move(name)) {
  std::byte m[8];
  if (src_.read_at(0, m) != 8 || std::memcmp(m, kMagic, 8) != 0)
    throw InputError(name_ + ": at byte 0: expected the MCAP magic 89 4D 43 41 50 30 0D 0A");
  end_ = src_.size();
  // Header record right after the magic.
  std::byte h[9];
  if (src_.read_at(8, h) == 9 && std::to_integer<std::uint8_t>(h[0]) == kHeader) {
    const auto n = load_le<std::uint64_t>(h + 1);
    if (n < (1u << 20) && n <= end_ - 17) {
      rec_.resize(n);
      src_.read_at(17, rec_);
      Rd r{rec_};
      profile_ = r.str();
    }
  }
  if (end_ >= 8 + 9 + 29 + 8) {
    std::byte tail[37];
    closed_ = src_.read_at(end_ - 37, tail) == 37 && std::memcmp(tail + 29, kMagic, 8) == 0 &&
              std::to_integer<std::uint8_t>(tail[0]) == kFooter && load_le<std::uint64_t>(tail + 1) == 20;
  }
  indexed_ = read_summary();
}

// Footer (the 20-byte record before the closing magic) → summary section → chunk indexes.
bool McapSource::read_summary() {
  const std::uint64_t size = src_.size();
  if (size < 8 + 9 + 29 + 8) return false;
  std::byte tail[37];
  if (src_.read_at(size - 37, tail) != 37 || std::memcmp(tail + 29, kMagic, 8) != 0) return false;
  if (std::to_integer<std::uint8_t>(tail[0]) != kFooter || load_le<std::uint64_t>(tail + 1) != 20) return false;
  const auto summary_start = load_le<std::uint64_t>(tail + 9);
  const auto offsets_start = load_le<std::uint64_t>(tail + 17);
  const std::uint64_t footer_at = size - 37;
  if (summary_start == 0 || summary_start < 17 || summary_start >= footer_at) return false;
  const std::uint64_t summary_end =
      (offsets_start > summary_start && offsets_start <= footer_at) ? offsets_start : footer_at;
  if (summary_end - summary_start > kMaxRecord) return false;
  std::vector<std::byte> s(summary_end - summary_start);
  if (src_.read_at(summary_start, s) != s.size()) return false;
  std::uint64_t p = 0;
  std::vector<ChunkRef> chunks;
  while (p + 9 <= s.size()) {
    const auto op = std::to_integer<std::uint8_t>(s[p]);
    const auto n = load_le<std::uint64_t>(s.data() + p + 1);
    if (n > s.size() - p - 9) return false;  // damaged summary: fall back to the linear scan
    const std::span<const std::byte> body(s.data() + p + 9, n);
    if (op == kChunkIndex) {
      Rd r{body};
      ChunkRef c{};
      c.start_time = r.get<std::uint64_t>();
      r.get<std::uint64_t>();
      c.offset = r.get<std::uint64_t>();
      c.length = r.get<std::uint64_t>();
      if (!r.ok || c.offset < 8 || c.offset >= size || c.length > size - c.offset) return false;
      chunks.push_back(c);
    } else if (op == kSchema || op == kChannel) {
      record(op, body, summary_start + p, false);
    }
    p += 9 + n;
  }
  if (chunks.empty()) return false;
  std::stable_sort(chunks.begin(), chunks.end(), [](const ChunkRef& a, const ChunkRef& b) {
    return a.start_time != b.start_time ? a.start_time < b.start_time : a.offset < b.offset;
  });
  chunks_ = std::move(chunks);
  return true;
}

void McapSource::record(std::uint8_t op, std::span<const std::byte> body, std::uint64_t, bool) {
  Rd r{body};
  if (op == kSchema) {
    const auto id = r.get<std::uint16_t>();
    std::string name = r.str(), enc = r.str();
    if (r.ok) schemas_[id] = {std::move(name), std::move(enc)};
    for (auto& [cid, c] : channels_)
      if (c.schema_id == id && c.schema_name.empty()) std::tie(c.schema_name, c.schema_encoding) = schemas_[id];
  } else if (op == kChannel) {
    McapChannel c;
    c.id = r.get<std::uint16_t>();
    c.schema_id = r.get<std::uint16_t>();
    c.topic = r.str();
    c.message_encoding = r.str();
    if (!r.ok) return;
    const auto it = schemas_.find(c.schema_id);
    if (it != schemas_.end()) std::tie(c.schema_name, c.schema_encoding) = it->second;
    channels_[c.id] = std::move(c);
  }
}

McapSource::Step McapSource::fault(std::uint64_t at, std::string what) {
  fault_at_ = at;
  fault_what_ = std::move(what);
  return Step::kFault;
}

// Reads the Chunk record at `at` (content length `len`), checks and decompresses it, and
// queues its messages (sorted by log time when indexed).
bool McapSource::load_chunk(std::uint64_t at, std::uint64_t len) {
  pending_.clear();
  pending_pos_ = 0;
  chunk_at_ = at;
  if (len > kMaxRecord) return fault(at, "a chunk record of at most 2 GiB") == Step::kMessage;
  raw_.resize(len);
  if (src_.read_at(at + 9, raw_) != len) return fault(at, "a chunk within the file (truncated)") == Step::kMessage;
  Rd r{raw_};
  r.get<std::uint64_t>();
  r.get<std::uint64_t>();
  const auto usize = r.get<std::uint64_t>();
  const auto crc = r.get<std::uint32_t>();
  const std::string comp = r.str();
  const auto rlen = r.get<std::uint64_t>();
  const auto records = r.take(rlen);
  if (!r.ok) return fault(at, "a well-formed chunk record") == Step::kMessage;
  std::string why;
  if (comp.empty()) {
    chunk_.assign(records.begin(), records.end());
  } else if (comp == "zstd") {
    if (!zstd_decompress(records, chunk_, why)) return fault(at, "a zstd chunk: " + why) == Step::kMessage;
  } else if (comp == "lz4") {
    if (!lz4_frame_decompress(records, chunk_, why)) return fault(at, "an LZ4 chunk: " + why) == Step::kMessage;
  } else {
    return fault(at, "chunk compression \"\", \"lz4\" or \"zstd\" (got \"" + comp + "\")") == Step::kMessage;
  }
  if (chunk_.size() != usize)
    return fault(at, "a chunk of " + std::to_string(usize) + " bytes after decompression (got " +
                         std::to_string(chunk_.size()) + ")") == Step::kMessage;
  if (crc != 0 && crc32(chunk_) != crc) return fault(at, "a chunk whose records match its CRC") == Step::kMessage;
  std::uint64_t p = 0;
  std::size_t order = 0;
  while (p < chunk_.size()) {
    if (chunk_.size() - p < 9) return fault(at, "whole records inside the chunk") == Step::kMessage;
    const auto op = std::to_integer<std::uint8_t>(chunk_[p]);
    const auto n = load_le<std::uint64_t>(chunk_.data() + p + 1);
    if (n > chunk_.size() - p - 9) return fault(at, "records inside the chunk within its size") == Step::kMessage;
    const std::span<const std::byte> body(chunk_.data() + p + 9, n);
    if (op == kMessage) {
      if (n < 22) return fault(at, "a message record of at least 22 bytes") == Step::kMessage;
      pending_.push_back(
          {load_le<std::uint64_t>(body.data() + 6), order++, p + 9 + 22, n - 22, load_le<std::uint16_t>(body.data())});
    } else {
      record(op, body, at, true);
    }
    p += 9 + n;
  }
  if (indexed_)
    std::stable_sort(pending_.begin(), pending_.end(),
                     [](const Pending& a, const Pending& b) { return a.log_time < b.log_time; });
  return true;
}

McapSource::Step McapSource::next(McapMessage& m) {
  for (;;) {
    if (pending_pos_ < pending_.size()) {
      const auto& q = pending_[pending_pos_++];
      m.channel = q.channel;
      m.log_time = q.log_time;
      m.offset = chunk_at_;
      m.data = std::span<const std::byte>(chunk_.data() + q.begin, q.size);
      return Step::kMessage;
    }
    if (done_) return Step::kEnd;
    if (indexed_) {
      if (next_chunk_ >= chunks_.size()) {
        done_ = true;
        return Step::kEnd;
      }
      const auto c = chunks_[next_chunk_++];
      std::byte h[9];
      if (src_.read_at(c.offset, h) != 9 || std::to_integer<std::uint8_t>(h[0]) != kChunk ||
          load_le<std::uint64_t>(h + 1) + 9 != c.length)
        return fault(c.offset, "a chunk record where the chunk index points");
      if (!load_chunk(c.offset, c.length - 9)) return Step::kFault;
      continue;
    }
    // Linear scan of the data section. A whole MCAP file ends with Data End, the summary, a
    // Footer and the closing magic: a file that stops before them was cut short, whatever it
    // held up to there.
    if (pos_ >= end_) {
      done_ = true;
      return fault(end_, "a Data End record, then a Footer and the closing magic (the file ends after " +
                             std::to_string(end_) + " bytes: cut short)");
    }
    std::byte h[9];
    const std::uint64_t at = pos_;
    if (end_ - at < 9 || src_.read_at(at, h) != 9) {
      done_ = true;
      return fault(
          at, "a 9-byte record header (opcode, length); the file ends after " + std::to_string(end_ - at) + " bytes");
    }
    const auto op = std::to_integer<std::uint8_t>(h[0]);
    const auto n = load_le<std::uint64_t>(h + 1);
    if (n > end_ - at - 9) {
      done_ = true;  // no way to resynchronise without a valid length
      return fault(at, "a record of " + std::to_string(n) + " bytes within the file (truncated or corrupt)");
    }
    pos_ = at + 9 + n;
    if (op == kFooter || op == kDataEnd) {
      done_ = true;
      if (!closed_)
        return fault(end_, "a Footer record and the closing magic at the end of the file (it ends after " +
                               std::to_string(end_) + " bytes: cut short)");
      return Step::kEnd;
    }
    if (op == kChunk) {
      if (!load_chunk(at, n)) return Step::kFault;
      continue;
    }
    if (op == kMessage || op == kSchema || op == kChannel) {
      if (n > kMaxRecord) return fault(at, "a record of at most 2 GiB");
      rec_.resize(n);
      src_.read_at(at + 9, rec_);
      if (op != kMessage) {
        record(op, rec_, at, false);
        continue;
      }
      if (n < 22) return fault(at, "a message record of at least 22 bytes");
      pending_.clear();
      pending_pos_ = 0;
      chunk_.assign(rec_.begin(), rec_.end());
      chunk_at_ = at;
      pending_.push_back(
          {load_le<std::uint64_t>(chunk_.data() + 6), 0, 22, n - 22, load_le<std::uint16_t>(chunk_.data())});
      continue;
    }
    // Header, indexes, attachments, metadata, statistics: nothing to deliver.
  }
}

// ------------------------------------------------------------------ writer

namespace {
/// The chunk compression by name ("" = none), checked before the file is created.
std::string chunk_compression(const std::string& c) {
  if (c == "none") return {};
  if (!c.empty() && c != "zstd" && c != "lz4")
    throw UsageError("MCAP chunk compression " + c + ": expected zstd, lz4 or none");
  return c;
}
}  // namespace

McapWriter::McapWriter(const std::string& path, std::string profile, std::string compression)
    : profile_(std::move(profile)), compression_(chunk_compression(compression)), f_(path) {
  std::vector<std::byte> b;
  Wr w{b};
  w.raw(kMagic, 8);
  w.record(kHeader, [&] {
    w.str(profile_);
    w.str("horizon");
  });
  put(b.data(), b.size());
}

McapWriter::~McapWriter() = default;

void McapWriter::put(const void* p, std::size_t n) { f_.write(p, n); }

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, name, encoding, data, false});
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema, const std::string& topic, const std::string& enc) {
  const auto id = static_cast<std::uint16_t>(channels_.size());
  channels_.push_back({id, schema, topic, enc, false, 0});
  return id;
}

void McapWriter::write(std::uint16_t channel, std::uint64_t log_time, std::span<const std::byte> data) {
  auto& c = channels_.at(channel);
  Wr w{chunk_};
  if (!c.written) {  // Schema and Channel records precede the channel's first message
    auto& s = schemas_.at(c.schema - 1u);
    if (!s.written) {
      w.record(kSchema, [&] {
        w.put<std::uint16_t>(s.id);
        w.str(s.name);
        w.str(s.encoding);
        w.str(s.data);
      });
      s.written = true;
    }
    w.record(kChannel, [&] {
      w.put<std::uint16_t>(c.id);
      w.put<std::uint16_t>(c.schema);
      w.str(c.topic);
      w.str(c.encoding);
      w.put<std::uint32_t>(0);  // metadata: empty map
    });
    c.written = true;
  }
  chunk_index_[channel].emplace_back(log_time, chunk_.size());
  w.record(kMessage, [&] {
    w.put<std::uint16_t>(channel);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(c.count));
    w.put<std::uint64_t>(log_time);
    w.put<std::uint64_t>(log_time);
    w.raw(data.data(), data.size());
  });
  ++c.count;
  ++messages_;
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  first_ = std::min(first_, log_time);
  last_ = std::max(last_, log_time);
  if (chunk_.size() >= (std::size_t{1} << 20)) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  std::span<const std::byte> records(chunk_);
  if (compression_ == "zstd") {
    zstd_compress(chunk_, packed_, 3);
    records = packed_;
  } else if (compression_ == "lz4") {
    lz4_frame_compress(chunk_, packed_);
    records = packed_;
  }
  std::vector<std::byte> b;
  Wr w{b};
  ChunkIndex ci{};
  ci.start = chunk_start_;
  ci.end = chunk_end_;
  ci.offset = f_.offset();
  w.record(kChunk, [&] {
    w.put<std::uint64_t>(chunk_start_);
    w.put<std::uint64_t>(chunk_end_);
    w.put<std::uint64_t>(chunk_.size());
    w.put<std::uint32_t>(crc32(chunk_));
    w.str(compression_);
    w.put<std::uint64_t>(records.size());
    w.raw(records.data(), records.size());
  });
  ci.length = b.size();
  ci.compressed = records.size();
  ci.uncompressed = chunk_.size();
  const std::uint64_t index_start = f_.offset() + b.size();
  for (const auto& kv : chunk_index_) {  // not a structured binding: clang 14 cannot capture one
    const std::uint16_t ch = kv.first;
    const auto& entries = kv.second;
    ci.index_offsets[ch] = f_.offset() + b.size();
    w.record(kMessageIndex, [&] {
      w.put<std::uint16_t>(ch);
      w.put<std::uint32_t>(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        w.put<std::uint64_t>(t);
        w.put<std::uint64_t>(off);
      }
    });
  }
  ci.index_length = f_.offset() + b.size() - index_start;
  put(b.data(), b.size());
  chunks_.push_back(std::move(ci));
  chunk_.clear();
  chunk_index_.clear();
  chunk_start_ = UINT64_MAX;
  chunk_end_ = 0;
}

void McapWriter::close() {
  if (!f_.is_open()) return;
  flush_chunk();
  std::vector<std::byte> b;
  Wr w{b};
  w.record(kDataEnd, [&] { w.put<std::uint32_t>(0); });
  const std::uint64_t summary_start = f_.offset() + b.size();
  struct Group {
    std::uint8_t op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t op, auto&& body) {
    const std::uint64_t s = f_.offset() + b.size();
    body();
    const std::uint64_t e = f_.offset() + b.size();
    if (e > s) groups.push_back({op, s, e - s});
  };
  group(kSchema, [&] {
    for (const auto& s : schemas_)
      if (s.written)
        w.record(kSchema, [&] {
          w.put<std::uint16_t>(s.id);
          w.str(s.name);
          w.str(s.encoding);
          w.str(s.data);
        });
  });
  group(kChannel, [&] {
    for (const auto& c : channels_)
      if (c.written)
        w.record(kChannel, [&] {
          w.put<std::uint16_t>(c.id);
          w.put<std::uint16_t>(c.schema);
          w.str(c.topic);
          w.str(c.encoding);
          w.put<std::uint32_t>(0);
        });
  });
  group(kStatistics, [&] {
    w.record(kStatistics, [&] {
      std::uint16_t ns = 0;
      std::uint32_t nc = 0;
      for (const auto& s : schemas_) ns = static_cast<std::uint16_t>(ns + (s.written ? 1 : 0));
      for (const auto& c : channels_) nc += c.written ? 1 : 0;
      w.put<std::uint64_t>(messages_);
      w.put<std::uint16_t>(ns);
      w.put<std::uint32_t>(nc);
      w.put<std::uint32_t>(0);
      w.put<std::uint32_t>(0);
      w.put<std::uint32_t>(static_cast<std::uint32_t>(chunks_.size()));
      w.put<std::uint64_t>(messages_ ? first_ : 0);
      w.put<std::uint64_t>(messages_ ? last_ : 0);
      w.put<std::uint32_t>(nc * 10);
      for (const auto& c : channels_)
        if (c.written) {
          w.put<std::uint16_t>(c.id);
          w.put<std::uint64_t>(c.count);
        }
    });
  });
  group(kChunkIndex, [&] {
    for (const auto& c : chunks_)
      w.record(kChunkIndex, [&] {
        w.put<std::uint64_t>(c.start);
        w.put<std::uint64_t>(c.end);
        w.put<std::uint64_t>(c.offset);
        w.put<std::uint64_t>(c.length);
        w.put<std::uint32_t>(static_cast<std::uint32_t>(c.index_offsets.size() * 10));
        for (const auto& [ch, off] : c.index_offsets) {
          w.put<std::uint16_t>(ch);
          w.put<std::uint64_t>(off);
        }
        w.put<std::uint64_t>(c.index_length);
        w.str(compression_);
        w.put<std::uint64_t>(c.compressed);
        w.put<std::uint64_t>(c.uncompressed);
      });
  });
  const std::uint64_t offsets_start = f_.offset() + b.size();
  for (const auto& g : groups)
    w.record(kSummaryOffset, [&] {
      w.put<std::uint8_t>(g.op);
      w.put<std::uint64_t>(g.start);
      w.put<std::uint64_t>(g.length);
    });
  w.record(kFooter, [&] {
    w.put<std::uint64_t>(summary_start);
    w.put<std::uint64_t>(offsets_start);
    w.put<std::uint32_t>(0);
  });
  w.raw(kMagic, 8);
  put(b.data(), b.size());
  if (!f_.close()) throw RuntimeFailure(f_.path() + ": write failed: " + std::strerror(errno));
}

}  // namespace horizon::io::detail
