// src/io/reader_process_wire.hpp — internal: the messages between a reader and its helper process.
//
// The parent sends a Request (the factory to run, the options, the file's path or, for a source
// that is not a file, its bytes). The child answers with one header message (the reader opened,
// or the error that refused the file), then one message per batch carrying the batch's events,
// IMU samples and triggers as they lie in memory (both ends are the same executable after
// fork()) and the reader's report: its RecordingInfo, counters, streams, and the errors and
// warnings added since the last message. Then it waits for the next Request.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "reader_process.hpp"

namespace horizon::io::detail::wire {

constexpr std::size_t kStepBytes = 256;  // the shared page naming what the child is doing
constexpr int kChildFailed = 3;          // the child's exit code when next() threw (the step page says what)

enum class Msg : std::uint32_t { kOpened = 0x4f50454e, kRefused = 0x52454655, kBatch = 0x42415443 };

struct MsgHeader {
  Msg kind{};
  std::uint32_t value = 0;                                      // kBatch: the ReadStatus; kRefused: the ErrorKind
  std::uint64_t events = 0, imu = 0, triggers = 0, report = 0;  // counts; bytes of the report
};

struct Request {
  static constexpr std::uint32_t kMagic = 0x48524551;
  std::uint32_t magic = kMagic;
  InProcessReaderFactory make = nullptr;
  bool keep_going = false, has_format = false;
  Format format = Format::kUnknown;
  std::uint64_t batch_events = 0;
  std::uint64_t name_bytes = 0, path_bytes = 0, data_bytes = 0;  // then the name, the path or the data
};

/// Writes all n bytes (EINTR retried); false if the other end is gone.
bool write_all(int fd, const void* p, std::size_t n) noexcept;
/// Reads exactly n bytes, blocking (EINTR retried); false at the end of the pipe or on an error.
bool read_all(int fd, void* p, std::size_t n) noexcept;

/// The helper process's loop: serves requests from req_fd until it closes (never returns).
[[noreturn]] void helper_main(int req_fd, int resp_fd, char* step);

/// The report's little serialisation (one executable on both ends: plain bytes).
class Out {
 public:
  std::string s;
  template <class T>
  void pod(const T& v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void str(const std::string& v) {
    pod<std::uint64_t>(v.size());
    s.append(v);
  }
  template <class V>
  void map(const std::map<std::string, V>& m) {
    pod<std::uint64_t>(m.size());
    for (const auto& [k, v] : m) {
      str(k);
      if constexpr (std::is_same_v<V, std::string>)
        str(v);
      else
        pod(v);
    }
  }
};

class In {
 public:
  explicit In(std::string_view s) : s_(s) {}
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, s_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string v(s_.substr(at_, n));
    at_ += n;
    return v;
  }
  template <class V>
  void map(std::map<std::string, V>& m) {
    m.clear();
    for (auto n = pod<std::uint64_t>(); n > 0; --n) {
      auto k = str();
      if constexpr (std::is_same_v<V, std::string>)
        m[std::move(k)] = str();
      else
        m[std::move(k)] = pod<V>();
    }
  }

 private:
  void need(std::uint64_t n) const {
    if (n > s_.size() - at_) throw std::length_error("truncated report");
  }
  std::string_view s_;
  std::size_t at_ = 0;
};

}  // namespace horizon::io::detail::wire
