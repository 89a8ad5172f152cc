// src/io/safe_output.cpp — same-file checks and temp-then-rename outputs.
#include "horizon/io/safe_output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "horizon/error.hpp"

namespace horizon::io {

namespace fs = std::filesystem;

namespace {

bool stat_of(const fs::path& p, struct stat& st) { return ::stat(p.c_str(), &st) == 0; }

void sync_path(const fs::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

bool same_file(const fs::path& a, const fs::path& b) {
  struct stat sa {};
  struct stat sb {};
  return stat_of(a, sa) && stat_of(b, sb) && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

void refuse_overwriting_inputs(const fs::path& output, std::span<const fs::path> inputs) {
  struct stat so {};
  if (!stat_of(output, so)) return;  // a new file cannot be an input
  for (const auto& in : inputs) {
    std::vector<fs::path> candidates{in};
    std::error_code ec;
    if (fs::is_directory(in, ec))
      for (const auto& e : fs::directory_iterator(in, ec)) candidates.push_back(e.path());
    for (const auto& c : candidates) {
      struct stat si {};
      if (stat_of(c, si) && si.st_dev == so.st_dev && si.st_ino == so.st_ino)
        throw UsageError(output.string() + ": is the input " + c.string() +
                         " (same file); refusing to write over an input");
    }
  }
}

void check_output_target(const fs::path& target, std::span<const fs::path> inputs, bool force) {
  refuse_overwriting_inputs(target, inputs);
  std::error_code ec;
  const auto st = fs::status(target, ec);
  if (fs::exists(st)) {
    if (fs::is_directory(st)) throw UsageError(target.string() + ": is a directory; expected a file name");
    // Renaming over a FIFO, socket or device would replace the node itself (as root, /dev/full):
    // never, --force or not.
    if (!fs::is_regular_file(st))
      throw UsageError(target.string() +
                       ": is not a regular file (a FIFO, socket or device); outputs are written beside the target "
                       "and renamed over it, which only a regular file allows");
    if (!force) throw UsageError(target.string() + ": exists; use --force to replace it");
  }
  fs::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) throw UsageError(target.string() + ": directory " + dir.string() + " does not exist");
}

OutputFile::OutputFile(fs::path target, std::span<const fs::path> inputs, bool force) : target_(std::move(target)) {
  check_output_target(target_, inputs, force);
  fs::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict overlap for "." + string.
  std::string name(1, '.');
  name.append(target_.filename().string()).append(".horizon-tmp-XXXXXX");
  std::string tmpl = (dir / name).string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const int fd = ::mkstemp(buf.data());
  if (fd < 0)
    throw UsageError(target_.string() + ": cannot create a temporary file beside it: " + std::strerror(errno));
  // mkstemp creates 0600; give the output the usual mode (0666 minus umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  ::close(fd);
  temp_ = buf.data();
}

OutputFile::~OutputFile() {
  if (committed_ || temp_.empty()) return;
  std::error_code ec;
  fs::remove(temp_, ec);
}

void OutputFile::commit() {
  if (committed_) return;
  sync_path(temp_, O_RDONLY);
  if (::rename(temp_.c_str(), target_.c_str()) != 0)
    throw RuntimeFailure(target_.string() + ": cannot rename the finished temporary " + temp_.string() +
                         " over it: " + std::strerror(errno));
  committed_ = true;
  fs::path dir = target_.parent_path();
  sync_path(dir.empty() ? fs::path(".") : dir, O_RDONLY | O_DIRECTORY);
}

}  // namespace horizon::io
