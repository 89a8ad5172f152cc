// src/cli/c_file.hpp — a stdio file a command writes (CSV logs), closed on every path.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "command_files.hpp"
#include "horizon/error.hpp"
#include "horizon/io/safe_output.hpp"

namespace horizon::cli {

/// Owns a FILE* writing a command's output file through io::OutputFile
/// (docs/cli.md, "Output files"): the target may not be one of the command's
/// `inputs` (any spelling, a link), nor a directory, a FIFO or a device; the
/// rows go to a temporary beside it, and close() renames it over the target, so
/// a failed or killed run leaves the old file. An existing file is replaced.
/// An empty path means "no file". A refused target is a UsageError naming the
/// flag; close() reports a failed write as a RuntimeFailure.
class CFile {
 public:
  CFile(const std::string& path, const char* flag, std::span<const std::filesystem::path> inputs = command_inputs())
      : path_(path), flag_(flag) {
    if (path.empty()) return;
    try {
      out_.emplace(path, inputs, true);
    } catch (const UsageError& e) {
      throw UsageError(flag_ + " " + e.what());
    }
    f_ = std::fopen(out_->temp_path().c_str(), "w");
    if (!f_) throw UsageError(flag_ + " " + path + ": cannot open for writing");
  }
  ~CFile() {
    if (f_) std::fclose(f_);  // the temporary is removed by out_: the old target stays
  }
  CFile(const CFile&) = delete;
  CFile& operator=(const CFile&) = delete;

  [[nodiscard]] std::FILE* get() const noexcept { return f_; }
  explicit operator bool() const noexcept { return f_ != nullptr; }
  /// Flushes and closes the file and renames it over the target.
  void close() {
    if (!f_) return;
    const bool failed = std::ferror(f_) != 0;
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (failed || rc != 0) throw RuntimeFailure(flag_ + " " + path_ + ": write failed");
    try {
      out_->commit();
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw RuntimeFailure(flag_ + " " + path_ + ": " + e.what());
    }
  }

 private:
  std::string path_, flag_;
  std::optional<io::OutputFile> out_;
  std::FILE* f_ = nullptr;
};

}  // namespace horizon::cli
