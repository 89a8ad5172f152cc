// horizon/io/safe_output.hpp — writing an output file without ever losing data.
//
// OutputFile refuses a target that is one of the command's inputs (same device
// and inode, so another spelling, a symlink or a hard link of an input is
// caught), refuses an existing target unless `force`, and hands out a
// temporary path beside the target. Writers write there; commit() flushes it to
// disk and renames it over the target, so the target is always either the old
// file or the complete new one. Without commit() (an exception, a failed
// write) the destructor removes the temporary. A killed process leaves the old
// target and a stray ".NAME.horizon-tmp-XXXXXX" beside it. Convention of every
// horizon command that writes a file: docs/recordings.md ("Never losing data").
#pragma once

#include <filesystem>
#include <span>
#include <string>

namespace horizon::io {

/// Throws UsageError if `output` exists and is the same file (device and
/// inode) as any of `inputs`, or as a file directly inside an input directory.
void refuse_overwriting_inputs(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs);

/// True if a and b both exist and are the same file (device and inode).
[[nodiscard]] bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

/// The checks of OutputFile's constructor without the temporary (for an output
/// that is written in place, such as a live capture): throws UsageError naming
/// `target` if it is an input, a directory, not a regular file, an existing file
/// without `force`, or in a folder that does not exist.
void check_output_target(const std::filesystem::path& target, std::span<const std::filesystem::path> inputs,
                         bool force);

class OutputFile {
 public:
  /// Checks the target (see above; throws UsageError naming it: an input, a directory, an
  /// existing file without `force`, anything that is not a regular file even with `force`, a
  /// missing folder) and creates an empty temporary beside it.
  OutputFile(std::filesystem::path target, std::span<const std::filesystem::path> inputs, bool force);
  ~OutputFile();  ///< removes the temporary unless committed; never throws
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// Where the writer writes (exists, empty, mode 0644 minus umask).
  [[nodiscard]] const std::filesystem::path& temp_path() const noexcept { return temp_; }
  [[nodiscard]] const std::filesystem::path& target() const noexcept { return target_; }
  /// fsyncs the temporary, renames it over the target and fsyncs the directory.
  void commit();

 private:
  std::filesystem::path target_, temp_;
  bool committed_ = false;
};

}  // namespace horizon::io
