// horizon/io/byte_source.hpp — random-access bytes for readers (file or memory).
//
// Readers never assume the whole file is in memory: they read through a
// BufferedInput over a ByteSource, which tracks the absolute byte offset so
// every error can name it. MemorySource exists for fuzzers and tests.
// Not thread-safe; one source per reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace horizon::io {

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  /// Copies up to out.size() bytes starting at `offset`; returns the count (0 at/after end).
  virtual std::size_t read_at(std::uint64_t offset, std::span<std::byte> out) = 0;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  /// File name used in error messages.
  [[nodiscard]] virtual const std::string& name() const = 0;
  /// Filesystem path if this is a file (empty otherwise).
  [[nodiscard]] virtual std::filesystem::path path() const { return {}; }
};

/// Opens a file read-only; throws std::runtime_error naming the file on failure.
std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path);

/// A view over caller-owned bytes (must outlive the source).
class MemorySource final : public ByteSource {
 public:
  MemorySource(std::span<const std::byte> bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}
  std::size_t read_at(std::uint64_t offset, std::span<std::byte> out) override;
  [[nodiscard]] std::uint64_t size() const override { return bytes_.size(); }
  [[nodiscard]] const std::string& name() const override { return name_; }

 private:
  std::span<const std::byte> bytes_;
  std::string name_;
};

/// A grow-only byte buffer whose growth does not zero the new bytes (readers
/// decompress or read over them at once); grow(n, keep) keeps the first
/// `keep` bytes. Capacity never shrinks, so a reused buffer costs nothing per use.
class ByteBuffer {
 public:
  [[nodiscard]] std::byte* data() noexcept { return data_.get(); }
  [[nodiscard]] const std::byte* data() const noexcept { return data_.get(); }
  [[nodiscard]] std::size_t capacity() const noexcept { return cap_; }
  /// Ensures capacity() ≥ n; bytes [0, keep) survive a reallocation.
  void grow(std::size_t n, std::size_t keep = 0);

 private:
  std::unique_ptr<std::byte[]> data_;
  std::size_t cap_ = 0;
};

/// Sequential reads with a fixed-size buffer (constant memory), absolute offsets.
class BufferedInput {
 public:
  explicit BufferedInput(ByteSource& src, std::size_t buffer_bytes = 1 << 18);
  /// Reads exactly n bytes; false (and nothing consumed) if fewer remain.
  bool read(void* dst, std::size_t n);
  /// Reads up to n bytes, returns how many.
  std::size_t read_some(void* dst, std::size_t n);
  /// Borrow up to n contiguous bytes without copying (n ≤ buffer size); advances.
  std::span<const std::byte> take(std::size_t n);
  /// Look at the next n bytes without consuming (n ≤ buffer size).
  std::span<const std::byte> peek(std::size_t n);
  bool skip(std::uint64_t n);
  void seek(std::uint64_t offset);
  [[nodiscard]] std::uint64_t offset() const noexcept { return buf_start_ + pos_; }
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }
  [[nodiscard]] std::uint64_t remaining() const noexcept { return size_ > offset() ? size_ - offset() : 0; }
  [[nodiscard]] bool at_end() const noexcept { return remaining() == 0; }
  [[nodiscard]] ByteSource& source() noexcept { return src_; }

 private:
  bool fill(std::size_t want);
  ByteSource& src_;
  std::vector<std::byte> buf_;
  std::uint64_t buf_start_ = 0;
  std::size_t pos_ = 0;
  std::size_t len_ = 0;
  std::uint64_t size_ = 0;
};

}  // namespace horizon::io
