// horizon/io/capture.hpp — the horizon capture format: raw DAVIS USB transfers + arrival times.
//
// A capture stores each bulk transfer exactly as libusb delivered it, with its
// host arrival time (CLOCK_MONOTONIC ns), so a replay reproduces both the
// events (via protocol::DavisWireDecoder) and their arrival timing. The file
// is a key/value header, self-checking chunks (optionally zstd) and a trailing
// index for seeking; a tail-truncated file still reads up to its last whole
// chunk. Layout: docs/capture-format.md. Writer and reader are single-threaded.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "horizon/events/time.hpp"
#include "horizon/io/byte_source.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/file_sink.hpp"

namespace horizon::io {

struct CaptureHeader {
  std::string camera_model = "DAVIS240C";
  std::string serial;
  std::uint16_t width = 240;
  std::uint16_t height = 180;
  std::int64_t monotonic_start_ns = 0;  ///< CLOCK_MONOTONIC when recording started
  std::int64_t realtime_start_ns = 0;   ///< CLOCK_REALTIME at the same instant
  std::string host;
  /// Device configuration (biases, FPGA parameters, ...), in write order.
  std::vector<std::pair<std::string, std::string>> config;
  friend bool operator==(const CaptureHeader&, const CaptureHeader&) = default;
};

struct CaptureWriterOptions {
  bool zstd = false;  ///< compress each chunk with zstd
  int zstd_level = 3;
  std::size_t chunk_bytes = std::size_t{1} << 20;  ///< flush a chunk once this much payload is buffered
};

struct Transfer {
  events::HostTimeNs arrival_ns = 0;
  std::vector<std::byte> bytes;
};

/// A transfer borrowed from the reader's chunk buffer: valid until the next
/// next_transfer*/seek_arrival call on the same reader (no copy); prefetch()
/// does not invalidate it (it loads into a second buffer).
struct TransferView {
  events::HostTimeNs arrival_ns = 0;
  std::span<const std::byte> bytes;
};

namespace detail {
class ZstdDecoder;
}

class CaptureWriter {
 public:
  /// Creates/truncates `path` and writes the header; throws std::runtime_error naming the file.
  CaptureWriter(const std::filesystem::path& path, const CaptureHeader& header, CaptureWriterOptions options = {});
  ~CaptureWriter();  ///< closes (writes the index) if close() was not called; never throws
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;

  /// Appends one transfer (bytes exactly as received).
  void write_transfer(events::HostTimeNs arrival_ns, std::span<const std::byte> bytes);
  /// Writes the buffered chunk now (a crash after this loses nothing written so far).
  void flush();
  /// Flushes, writes index and trailer, closes. Throws on IO errors.
  void close();

  [[nodiscard]] std::uint64_t transfers() const noexcept { return transfers_; }

 private:
  struct IndexEntry {
    std::uint64_t offset;
    std::int64_t first_ns, last_ns;
    std::uint32_t transfers;
  };
  void write_raw(const void* p, std::size_t n);
  FileSink f_;
  CaptureWriterOptions options_;
  std::vector<std::byte> chunk_, packed_;
  std::uint32_t chunk_transfers_ = 0;
  std::int64_t chunk_first_ = 0, chunk_last_ = 0;
  std::uint64_t transfers_ = 0;
  std::vector<IndexEntry> index_;
};

class CaptureReader {
 public:
  /// Parses the header (throws std::runtime_error naming file and offset if invalid)
  /// and loads the index when the trailer is intact.
  explicit CaptureReader(std::unique_ptr<ByteSource> src, bool keep_going = false);
  explicit CaptureReader(const std::filesystem::path& path, bool keep_going = false)
      : CaptureReader(open_file_source(path), keep_going) {}
  ~CaptureReader();
  CaptureReader(CaptureReader&&) noexcept;
  CaptureReader& operator=(CaptureReader&&) noexcept;

  /// Next transfer in file order (copied into out.bytes); false at the end or at a fault (see errors()).
  bool next_transfer(Transfer& out);
  /// Same, without the copy: out.bytes points into the reader's chunk buffer.
  bool next_transfer_view(TransferView& out);
  /// Positions at the first chunk that may hold transfers arriving at ≥ arrival_ns
  /// (uses the index; without one, rewinds to the first chunk).
  void seek_arrival(events::HostTimeNs arrival_ns);

  // Incremental loading, for a caller that must not block for a whole chunk (the
  // replay camera on the reactor thread). A chunk is normally loaded inside the
  // next_transfer* call that needs it: read, CRC-32, zstd, ~1–2 ms for a 1 MiB chunk.
  // prefetch() instead loads the chunk after the current one ahead of time, in
  // bounded steps, into a second buffer; next_transfer* then only swaps it in. The
  // transfers, their order and every error (file, offset, text, and the point in the
  // stream where it is reported) are exactly those of the one-call load: a damaged
  // chunk is found while prefetching but reported only when the reader reaches it,
  // after every transfer before it, and nothing of a chunk is released before its
  // whole payload has been read and its CRC-32 checked.

  /// Does at most about max_bytes of loading work (payload bytes read and CRC-checked
  /// plus bytes decompressed; one zstd block at least) on the next chunk. Returns true
  /// while more remains (call again), false once it is loaded, damaged or past the end.
  bool prefetch(std::size_t max_bytes);
  /// True when the chunk after the current one is loaded ahead (or known damaged, or the
  /// end is reached): prefetch() has nothing left to do until the reader moves on.
  [[nodiscard]] bool prefetched() const noexcept;
  /// True when the next next_transfer* call is cheap: it has a transfer of the current
  /// chunk, or the next chunk is prefetched (or known damaged, or the end is reached).
  /// Under keep_going a damaged chunk still costs a forward scan for the next magic.
  [[nodiscard]] bool next_ready() const noexcept;

  [[nodiscard]] const CaptureHeader& header() const noexcept { return header_; }
  [[nodiscard]] bool indexed() const noexcept { return !index_offsets_.empty() || index_ok_; }
  [[nodiscard]] std::size_t chunk_count_indexed() const noexcept { return index_offsets_.size(); }
  [[nodiscard]] const std::vector<ReadError>& errors() const noexcept { return errors_; }
  [[nodiscard]] const std::string& name() const noexcept { return src_->name(); }

 private:
  /// The chunk after the current one, being loaded in bounded steps.
  struct Stage {
    enum class Phase : std::uint8_t { kNone, kPayload, kInflate, kReady, kBad, kEnd };
    Phase phase = Phase::kNone;
    bool into_next = false;  ///< loads into next_ (a prefetch: the current chunk may still be viewed), else chunk_
    std::uint64_t at = 0;    ///< file offset of its header
    std::uint32_t flags = 0, stored = 0, raw = 0, crc = 0;
    std::size_t read = 0;  ///< payload bytes read and CRC-checked so far
    std::uint32_t crc_run = 0;
    std::size_t in_pos = 0, produced = 0;  ///< zstd progress
    std::size_t len = 0;                   ///< kReady: the chunk's length
    std::string what;                      ///< kBad: what was expected at `at`
  };
  bool load_chunk();
  bool resync(std::uint64_t from);
  void stage_begin(bool into_next);
  /// Advances the stage, spending `budget`; true while it is still loading.
  bool stage_step(std::size_t& budget);
  std::unique_ptr<ByteSource> src_;
  bool keep_going_;
  CaptureHeader header_;
  std::uint64_t first_chunk_ = 0;
  std::uint64_t data_end_ = 0;  ///< index offset when indexed, else file size
  std::uint64_t pos_ = 0;
  ByteBuffer stored_, chunk_;  ///< chunk_[0, chunk_len_) is the current chunk
  ByteBuffer next_;            ///< a prefetched chunk (swapped with chunk_ when reached)
  Stage st_;
  std::size_t chunk_len_ = 0;
  std::size_t chunk_pos_ = 0;
  std::unique_ptr<detail::ZstdDecoder> zstd_;  ///< one context for every chunk
  bool failed_ = false;
  bool index_ok_ = false;
  std::vector<std::uint64_t> index_offsets_;
  std::vector<std::int64_t> index_first_ns_;
  std::vector<ReadError> errors_;
};

/// CRC-32 (IEEE 802.3, as zlib's crc32()) used to check capture headers, chunks
/// and index; `crc` continues a previous call (crc32(b, crc32(a)) == crc32(a+b)).
std::uint32_t crc32(std::span<const std::byte> data, std::uint32_t crc = 0) noexcept;

}  // namespace horizon::io
