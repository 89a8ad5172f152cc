// src/cli/c_file.hpp — a stdio file a command writes (CSV logs), closed on every path.
#pragma once

#include <cstdio>
#include <string>

#include "horizon/error.hpp"

namespace horizon::cli {

/// Owns a FILE* opened for writing; an empty path means "no file". A path
/// that cannot be opened is a UsageError naming the flag; close() reports a
/// failed write as a RuntimeFailure.
class CFile {
 public:
  CFile(const std::string& path, const char* flag, const char* mode = "w") : path_(path) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), mode);
    if (!f_) throw UsageError(std::string(flag) + " " + path + ": cannot open for writing");
  }
  ~CFile() {
    if (f_) std::fclose(f_);
  }
  CFile(const CFile&) = delete;
  CFile& operator=(const CFile&) = delete;

  [[nodiscard]] std::FILE* get() const noexcept { return f_; }
  explicit operator bool() const noexcept { return f_ != nullptr; }
  void close() {
    if (!f_) return;
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) throw RuntimeFailure(path_ + ": write failed");
  }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
};

}  // namespace horizon::cli
