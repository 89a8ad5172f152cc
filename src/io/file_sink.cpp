// The file every writer writes into (see horizon/io/file_sink.hpp).
#include "horizon/io/file_sink.hpp"

#include <cerrno>
#include <cstring>

#include "horizon/error.hpp"

namespace horizon::io {

FileSink::FileSink(std::string path) : path_(std::move(path)) {
  f_ = std::fopen(path_.c_str(), "wb");
  if (!f_) throw RuntimeFailure(path_ + ": cannot create: " + std::strerror(errno));
}

FileSink::~FileSink() {
  if (f_) std::fclose(f_);
}

void FileSink::write(const void* p, std::size_t n) {
  if (!f_) throw RuntimeFailure(path_ + ": write after close");
  if (n && std::fwrite(p, 1, n, f_) != n) throw RuntimeFailure(path_ + ": write failed: " + std::strerror(errno));
  offset_ += n;
}

bool FileSink::patch(std::uint64_t at, const void* p, std::size_t n) noexcept {
  return f_ && at + n <= offset_ && std::fseek(f_, static_cast<long>(at), SEEK_SET) == 0 &&
         std::fwrite(p, 1, n, f_) == n;
}

bool FileSink::flush() noexcept { return f_ && std::fflush(f_) == 0; }

bool FileSink::close() noexcept {
  if (!f_) return true;
  const bool ok = std::fflush(f_) == 0 && !std::ferror(f_);
  const bool closed = std::fclose(f_) == 0;
  f_ = nullptr;
  return ok && closed;
}

}  // namespace horizon::io
