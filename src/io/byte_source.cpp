// src/io/byte_source.cpp — file/memory byte sources and the buffered reader.
#include "horizon/io/byte_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "horizon/error.hpp"

namespace horizon::io {
namespace {

class FileSource final : public ByteSource {
 public:
  explicit FileSource(const std::filesystem::path& p) : path_(p), name_(p.string()) {
    // O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused just below);
    // on a regular file the flag changes nothing.
    fd_ = ::open(name_.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd_ < 0) throw InputError(name_ + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw InputError(name_ + ": not a regular file (" +
                       (S_ISDIR(st.st_mode)    ? "a directory"
                        : S_ISFIFO(st.st_mode) ? "a FIFO"
                        : S_ISCHR(st.st_mode)  ? "a character device"
                        : S_ISBLK(st.st_mode)  ? "a block device"
                        : S_ISSOCK(st.st_mode) ? "a socket"
                                               : "not a file") +
                       "); recordings are read from regular files");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileSource() override { ::close(fd_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  std::size_t read_at(std::uint64_t offset, std::span<std::byte> out) override {
    std::size_t done = 0;
    while (done < out.size()) {
      const auto n = ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(offset + done));
      if (n < 0) {
        if (errno == EINTR) continue;
        throw InputError(name_ + ": read error at byte " + std::to_string(offset + done) + ": " + std::strerror(errno));
      }
      if (n == 0) break;
      done += static_cast<std::size_t>(n);
    }
    return done;
  }
  [[nodiscard]] std::uint64_t size() const override { return size_; }
  [[nodiscard]] const std::string& name() const override { return name_; }
  [[nodiscard]] std::filesystem::path path() const override { return path_; }

 private:
  std::filesystem::path path_;
  std::string name_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace

std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path) {
  return std::make_unique<FileSource>(path);
}

std::size_t MemorySource::read_at(std::uint64_t offset, std::span<std::byte> out) {
  if (offset >= bytes_.size() || out.empty()) return 0;  // an empty span may have a null data()
  const std::size_t n = std::min<std::uint64_t>(out.size(), bytes_.size() - offset);
  std::memcpy(out.data(), bytes_.data() + offset, n);
  return n;
}

void ByteBuffer::grow(std::size_t n, std::size_t keep) {
  if (n <= cap_) return;
  auto p = std::make_unique_for_overwrite<std::byte[]>(n);
  keep = std::min(keep, cap_);
  if (keep > 0) std::memcpy(p.get(), data_.get(), keep);
  data_ = std::move(p);
  cap_ = n;
}

// The buffer is never larger than the source (at least 4 KiB): a small file does not cost a
// zeroed 256 KiB allocation per open (it made the fuzzers of the flat formats ~100× slower).
BufferedInput::BufferedInput(ByteSource& src, std::size_t buffer_bytes)
    : src_(src),
      buf_(static_cast<std::size_t>(std::min<std::uint64_t>(buffer_bytes, std::max<std::uint64_t>(src.size(), 4096)))),
      size_(src.size()) {}

bool BufferedInput::fill(std::size_t want) {
  if (len_ - pos_ >= want) return true;
  // Move the unread tail to the front, then top up.
  const std::size_t keep = len_ - pos_;
  if (keep > 0 && pos_ > 0) std::memmove(buf_.data(), buf_.data() + pos_, keep);
  buf_start_ += pos_;
  pos_ = 0;
  len_ = keep;
  if (want > buf_.size()) buf_.resize(want);
  const std::size_t got = src_.read_at(buf_start_ + len_, std::span<std::byte>(buf_.data() + len_, buf_.size() - len_));
  len_ += got;
  return len_ >= want;
}

bool BufferedInput::read(void* dst, std::size_t n) {
  if (n == 0) return true;  // dst may be an empty vector's null data(): no memcpy(nullptr, ...)
  if (n <= buf_.size()) {
    if (!fill(n)) return false;
    std::memcpy(dst, buf_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  if (remaining() < n) return false;
  return read_some(dst, n) == n;
}

std::size_t BufferedInput::read_some(void* dst, std::size_t n) {
  auto* out = static_cast<std::byte*>(dst);
  std::size_t done = 0;
  while (done < n) {
    if (pos_ == len_ && !fill(1)) break;
    const std::size_t k = std::min(n - done, len_ - pos_);
    std::memcpy(out + done, buf_.data() + pos_, k);
    pos_ += k;
    done += k;
  }
  return done;
}

std::span<const std::byte> BufferedInput::take(std::size_t n) {
  n = std::min(n, buf_.size());
  fill(n);
  const std::size_t k = std::min(n, len_ - pos_);
  std::span<const std::byte> s(buf_.data() + pos_, k);
  pos_ += k;
  return s;
}

std::span<const std::byte> BufferedInput::peek(std::size_t n) {
  n = std::min(n, buf_.size());
  fill(n);
  return {buf_.data() + pos_, std::min(n, len_ - pos_)};
}

bool BufferedInput::skip(std::uint64_t n) {
  if (n <= len_ - pos_) {
    pos_ += static_cast<std::size_t>(n);
    return true;
  }
  const std::uint64_t target = offset() + n;
  const bool ok = target <= size_;
  seek(std::min(target, size_));
  return ok;
}

void BufferedInput::seek(std::uint64_t offset) {
  if (offset >= buf_start_ && offset <= buf_start_ + len_) {
    pos_ = static_cast<std::size_t>(offset - buf_start_);
    return;
  }
  buf_start_ = offset;
  pos_ = 0;
  len_ = 0;
}

}  // namespace horizon::io
