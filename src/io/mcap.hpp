// src/io/mcap.hpp — internal: MCAP container records (reading and writing).
//
// McapSource steps through the messages of an MCAP file in constant memory
// (one chunk at a time): through the summary's chunk indexes when the file has
// them (chunks in message-start-time order, messages of a chunk in log-time
// order), otherwise by a linear scan of the data section (file order). Chunks
// may be uncompressed, LZ4-frame or zstd compressed; their CRC is checked when
// set. McapWriter writes chunked, indexed files with a summary. Record layouts:
// docs/recordings.md ("MCAP").
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "horizon/io/byte_source.hpp"
#include "horizon/io/file_sink.hpp"

namespace horizon::io::detail {

struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::string schema_name, schema_encoding;  ///< from the Schema record (empty if none)
};

struct McapMessage {
  std::uint16_t channel = 0;
  std::uint64_t log_time = 0;       ///< ns
  std::uint64_t offset = 0;         ///< file offset of the record (or of its chunk)
  std::span<const std::byte> data;  ///< valid until the next next()
};

class McapSource {
 public:
  /// Checks the magic and reads the summary if present; throws std::runtime_error naming
  /// the file and offset if the file is not MCAP.
  McapSource(ByteSource& src, std::string name);
  enum class Step { kMessage, kEnd, kFault };
  /// Next message; on kFault, fault_offset()/fault_what() describe it and the next call
  /// continues after the damaged record or chunk where that is possible.
  Step next(McapMessage& m);
  [[nodiscard]] const std::map<std::uint16_t, McapChannel>& channels() const noexcept { return channels_; }
  [[nodiscard]] bool indexed() const noexcept { return indexed_; }
  [[nodiscard]] std::uint64_t fault_offset() const noexcept { return fault_at_; }
  [[nodiscard]] const std::string& fault_what() const noexcept { return fault_what_; }
  [[nodiscard]] const std::string& profile() const noexcept { return profile_; }

 private:
  struct ChunkRef {
    std::uint64_t start_time, offset, length;
  };
  bool read_summary();
  bool load_chunk(std::uint64_t at, std::uint64_t record_len);
  void record(std::uint8_t op, std::span<const std::byte> body, std::uint64_t at, bool in_chunk);
  Step fault(std::uint64_t at, std::string what);

  ByteSource& src_;
  std::string name_, profile_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::map<std::uint16_t, std::pair<std::string, std::string>> schemas_;  ///< id → name, encoding
  bool indexed_ = false, done_ = false;
  bool closed_ = false;  ///< the file ends with a Footer record and the closing magic
  std::vector<ChunkRef> chunks_;
  std::size_t next_chunk_ = 0;
  std::uint64_t pos_ = 8, end_ = 0;  ///< linear scan position / end of the data section
  std::vector<std::byte> raw_, chunk_, rec_;
  struct Pending {
    std::uint64_t log_time;
    std::size_t order, begin, size;
    std::uint16_t channel;
  };
  std::vector<Pending> pending_;  ///< messages of the current chunk, sorted
  std::size_t pending_pos_ = 0;
  std::uint64_t chunk_at_ = 0;
  std::uint64_t fault_at_ = 0;
  std::string fault_what_;
};

/// Writes an MCAP file: Header, chunks (Schema / Channel / Message records) each followed by
/// its Message Index records, Data End, a summary (Schemas, Channels, Statistics, Chunk
/// Indexes), Summary Offsets and the Footer.
class McapWriter {
 public:
  /// compression: "zstd", "lz4" or "" (none). Throws std::runtime_error naming the file.
  McapWriter(const std::string& path, std::string profile, std::string compression);
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema, const std::string& topic, const std::string& message_encoding);
  void write(std::uint16_t channel, std::uint64_t log_time, std::span<const std::byte> data);
  void close();

 private:
  void flush_chunk();
  void put(const void* p, std::size_t n);
  std::string profile_, compression_;
  FileSink f_;
  struct Schema {
    std::uint16_t id;
    std::string name, encoding, data;
    bool written;
  };
  struct Channel {
    std::uint16_t id, schema;
    std::string topic, encoding;
    bool written;
    std::uint64_t count;
  };
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<std::byte> chunk_, packed_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;  ///< per channel
  std::uint64_t chunk_start_ = UINT64_MAX, chunk_end_ = 0;
  struct ChunkIndex {
    std::uint64_t start, end, offset, length;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t index_length, compressed, uncompressed;
  };
  std::vector<ChunkIndex> chunks_;
  std::uint64_t messages_ = 0, first_ = UINT64_MAX, last_ = 0;
};

}  // namespace horizon::io::detail
