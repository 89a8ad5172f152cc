// horizon/io/file_sink.hpp — the file every writer of horizon writes into.
//
// Created or truncated at construction and written front to back; a writer
// that finishes with a header patch (the AEDAT 4.0 table position) patches
// once, just before it closes. Every failure names the file: opening and
// writing throw RuntimeFailure (exit code 3), closing reports whether every
// byte reached the file, so each writer can say which step failed.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace horizon::io {

class FileSink {
 public:
  /// Creates or truncates `path`; throws RuntimeFailure "PATH: cannot create: REASON".
  explicit FileSink(std::string path);
  ~FileSink();  ///< closes the file if close() was not called (its errors are lost: call close())
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  /// Appends n bytes; throws RuntimeFailure "PATH: write failed: REASON" (or "write after close").
  void write(const void* p, std::size_t n);
  /// Overwrites n bytes at `at` (already written); the file is then closed, not written further.
  [[nodiscard]] bool patch(std::uint64_t at, const void* p, std::size_t n) noexcept;
  /// Hands the buffered bytes to the system; false if that failed.
  bool flush() noexcept;
  /// Flushes and closes; false if a buffered or formatted write, the flush or the close failed.
  /// Closing a closed sink returns true.
  [[nodiscard]] bool close() noexcept;

  [[nodiscard]] bool is_open() const noexcept { return f_ != nullptr; }
  [[nodiscard]] std::uint64_t offset() const noexcept { return offset_; }  ///< bytes written by write()
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The open stream, for formatted text (std::fprintf); close() reports its errors.
  [[nodiscard]] std::FILE* stream() const noexcept { return f_; }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::uint64_t offset_ = 0;
};

}  // namespace horizon::io
