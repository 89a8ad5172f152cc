// src/runtime/amt22_spi.cpp — spidev transfers for the AMT22, word checks, faults and reopening.
#include "horizon/runtime/amt22_spi.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <linux/spi/spidev.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "horizon/protocol/amt22.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/units.hpp"

namespace horizon::runtime {
namespace hp = horizon::protocol;
namespace {

constexpr std::uint16_t kDelayUs = 3;                 // ≥ t_clk, t_b (2.5 µs) and t_r (3 µs)
constexpr std::uint32_t kReopenAfterErrors = 100;     // consecutive failed ioctls before reopening anyway
constexpr std::int64_t kLogPeriodNs = 1'000'000'000;  // per fault kind and encoder

std::shared_ptr<spdlog::logger> encoder_logger() {
  auto l = spdlog::get("encoder");
  if (!l) l = spdlog::stderr_color_mt("encoder");
  return l;
}

bool node_gone(int err) { return err == ENODEV || err == ESHUTDOWN || err == ENXIO || err == EBADF || err == ENOENT; }

const char* reject_what(Amt22Reject k) {
  switch (k) {
    case Amt22Reject::kIoError: return "ioctl failed";
    case Amt22Reject::kUnavailable: return "read while the node is closed";
    case Amt22Reject::kBadCheckBits: return "bad check bits";
    case Amt22Reject::kAllOnes: return "all-ones word (MISO floating)";
    case Amt22Reject::kAllZeros: return "all-zeros word (MISO held low)";
    case Amt22Reject::kImplausible: return "jump faster than the part can turn";
    case Amt22Reject::kStuck: return "frozen word";
    case Amt22Reject::kCount: break;
  }
  return "rejected word";
}

}  // namespace

// ---- Amt22Device ----

Amt22Device::Amt22Device(const std::string& path, unsigned speed_hz) : path_(path), speed_hz_(speed_hz) {
  const char* step = "open";
  const int err = open_and_configure(&step);
  if (err != 0) {
    error_ = std::string(step) == "open" ? fmt::format("cannot open SPI device '{}': {}", path, std::strerror(err))
                                         : fmt::format("cannot configure SPI device '{}' (mode 0, 8 bit, {} Hz): {}",
                                                       path, speed_hz, std::strerror(err));
  }
}

Amt22Device::~Amt22Device() { close(); }

void Amt22Device::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

int Amt22Device::open_and_configure(const char** step) noexcept {
  close();
  *step = "open";
  const int fd = ::open(path_.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return errno;
  std::uint8_t mode = SPI_MODE_0, bits = 8;
  std::uint32_t speed = speed_hz_;
  *step = "configure";
  if (::ioctl(fd, SPI_IOC_WR_MODE, &mode) < 0 || ::ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0 ||
      ::ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &speed) < 0) {
    const int err = errno;
    ::close(fd);
    return err;
  }
  fd_ = fd;
  return 0;
}

int Amt22Device::reopen() noexcept {
  const char* step = nullptr;
  return open_and_configure(&step);
}

std::error_code Amt22Device::read_word(std::uint16_t& word) noexcept {
  // No tx buffer: spidev clocks out zeros, i.e. two NOP bytes (a plain position read).
  std::uint8_t rx[2] = {0, 0};
  spi_ioc_transfer x[3];
  std::memset(x, 0, sizeof x);
  x[0].delay_usecs = kDelayUs;  // no data: CS low, then t_clk before the first clock
  for (int i = 1; i < 3; ++i) {
    x[i].rx_buf = reinterpret_cast<std::uintptr_t>(&rx[i - 1]);
    x[i].len = 1;
    x[i].delay_usecs = kDelayUs;  // t_b after the first byte, t_r before CS rises after the second
  }
  for (auto& t : x) {
    t.speed_hz = speed_hz_;
    t.bits_per_word = 8;
    t.cs_change = 0;
  }
  if (fd_ < 0) return {EBADF, std::generic_category()};
  if (::ioctl(fd_, SPI_IOC_MESSAGE(3), x) < 0) return {errno, std::generic_category()};
  word = hp::amt22_word(rx[0], rx[1]);
  return {};
}

bool amt22_decode_angle(std::uint16_t word, int resolution_bits, double zero_deg, double& angle_rad) noexcept {
  const hp::Amt22Reading r = hp::amt22_position(word, static_cast<unsigned>(resolution_bits));
  if (r.status != hp::Amt22Status::kOk) return false;
  double a = hp::amt22_angle_rad(r.value, static_cast<unsigned>(resolution_bits)) - zero_deg * units::kRadPerDeg;
  a = std::remainder(a, 2.0 * units::kPi);
  if (a <= -units::kPi) a += 2.0 * units::kPi;
  angle_rad = a;
  return true;
}

// ---- Amt22Encoder ----

Amt22Encoder::Channel::Channel(const char* r, const std::string& path, unsigned speed_hz, double zero_deg)
    : role(r), dev(path, speed_hz), zero_rad(zero_deg * units::kRadPerDeg) {
  logged_ns.fill(std::numeric_limits<std::int64_t>::min() / 2);
}

Amt22Encoder::Amt22Encoder(const EncoderSection& config) : config_(config), log_(encoder_logger()) {
  body_ = std::make_unique<Channel>("body", config.body_device, config.speed_hz, config.body_zero_deg);
  if (!body_->dev.ok())
    throw ConfigError("encoder.body_device", "config: key 'encoder.body_device': " + body_->dev.error());
  body_->stuck_check = config.stuck_reads > 0;
  if (!config.disk_device.empty()) {
    disk_ = std::make_unique<Channel>("disk", config.disk_device, config.speed_hz, config.disk_zero_deg);
    if (!disk_->dev.ok())
      throw ConfigError("encoder.disk_device", "config: key 'encoder.disk_device': " + disk_->dev.error());
  }
}

Amt22Encoder::~Amt22Encoder() = default;

void Amt22Encoder::emit(Channel& c, Amt22Reject kind, std::int64_t now_ns) noexcept {
  const auto k = static_cast<std::size_t>(kind);
  if (c.pending[k] == 0) return;
  char detail[64];
  const auto n = kind == Amt22Reject::kIoError || kind == Amt22Reject::kUnavailable
                     ? fmt::format_to_n(detail, sizeof detail - 1, "{}", std::strerror(c.last_errno)).size
                     : fmt::format_to_n(detail, sizeof detail - 1, "0x{:04x}", c.last_word_of[k]).size;
  detail[std::min<std::size_t>(n, sizeof detail - 1)] = '\0';
  if (now_ns - c.logged_ns[k] > 2 * kLogPeriodNs) {  // the first of a burst: at once
    log_->warn("encoder {} ({}): {} ({}); never used as truth ({} in total; more are summed up once per second)",
               c.role, c.dev.path(), reject_what(kind), detail, c.total[k]);
  } else {
    log_->warn("encoder {} ({}): {} × {} in the last {:.1f} s (last: {}); never used as truth; {} in total", c.role,
               c.dev.path(), c.pending[k], reject_what(kind), static_cast<double>(now_ns - c.logged_ns[k]) * 1e-9,
               detail, c.total[k]);
  }
  c.pending[k] = 0;
  c.logged_ns[k] = now_ns;
}

void Amt22Encoder::fault(Channel& c, Amt22Reject kind, std::int64_t now_ns, std::uint16_t word) noexcept {
  const auto k = static_cast<std::size_t>(kind);
  ++c.pending[k];
  ++c.total[k];
  c.last_word_of[k] = word;
  switch (kind) {
    case Amt22Reject::kIoError:
    case Amt22Reject::kUnavailable: ++counters_.failures; break;
    case Amt22Reject::kBadCheckBits: ++counters_.bad_check_bits; break;
    case Amt22Reject::kAllOnes: ++counters_.all_ones; break;
    case Amt22Reject::kAllZeros: ++counters_.all_zeros; break;
    case Amt22Reject::kImplausible: ++counters_.implausible; break;
    case Amt22Reject::kStuck: ++counters_.stuck; break;
    case Amt22Reject::kCount: break;
  }
  if (now_ns - c.logged_ns[k] >= kLogPeriodNs) emit(c, kind, now_ns);
}

void Amt22Encoder::flush_logs(Channel& c, std::int64_t now_ns) noexcept {
  for (std::size_t k = 0; k < c.pending.size(); ++k)
    if (c.pending[k] > 0 && now_ns - c.logged_ns[k] >= kLogPeriodNs) emit(c, static_cast<Amt22Reject>(k), now_ns);
}

void Amt22Encoder::lose(Channel& c, std::int64_t now_ns, int err) noexcept {
  c.dev.close();
  c.lost_ns = now_ns;
  c.next_reopen_ns = now_ns + static_cast<std::int64_t>(config_.reopen_s * 1e9);
  ++counters_.lost;
  ++c.cycles;
  if (now_ns - c.state_logged_ns < kLogPeriodNs) return;  // a storm: summed up in the next message
  char times[48] = "";
  if (c.cycles > 1) {
    const auto n = fmt::format_to_n(times, sizeof times - 1, " ({} times since the last message)", c.cycles).size;
    times[std::min<std::size_t>(n, sizeof times - 1)] = '\0';
  }
  log_->warn("encoder {} ({}): {} — node closed{}; reopening every {:.0f} ms until it is back", c.role, c.dev.path(),
             std::strerror(err), times, config_.reopen_s * 1e3);
  c.state_logged_ns = now_ns;
  c.cycles = 0;
}

bool Amt22Encoder::read_channel(Channel& c, std::int64_t now_ns, double& angle_rad) noexcept {
  flush_logs(c, now_ns);
  if (!c.dev.ok()) {
    if (now_ns >= c.next_reopen_ns) {
      const int err = c.dev.reopen();
      if (err == 0) {
        ++counters_.reopened;
        c.errors_in_row = 0;
        c.same_run = 0;
        if (c.cycles == 0)  // logged when it was closed (not a storm)
          log_->info("encoder {} ({}): back after {:.2f} s; reopened and reconfigured (mode 0, 8 bit, {} Hz)", c.role,
                     c.dev.path(), static_cast<double>(now_ns - c.lost_ns) * 1e-9, config_.speed_hz);
      } else {
        c.last_errno = err;
        c.next_reopen_ns = now_ns + static_cast<std::int64_t>(config_.reopen_s * 1e9);
      }
    }
    if (!c.dev.ok()) {
      fault(c, Amt22Reject::kUnavailable, now_ns);
      return false;
    }
  }
  std::uint16_t w = 0;
  if (const std::error_code ec = c.dev.read_word(w)) {
    c.last_errno = ec.value();
    ++c.errors_in_row;
    fault(c, Amt22Reject::kIoError, now_ns);
    if (node_gone(ec.value()) || c.errors_in_row >= kReopenAfterErrors) lose(c, now_ns, ec.value());
    return false;
  }
  c.errors_in_row = 0;
  const auto bits = static_cast<unsigned>(config_.resolution_bits);
  switch (hp::amt22_classify(w, bits)) {
    case hp::Amt22Status::kOk: break;
    case hp::Amt22Status::kAllOnes: fault(c, Amt22Reject::kAllOnes, now_ns, w); return false;
    case hp::Amt22Status::kAllZeros: fault(c, Amt22Reject::kAllZeros, now_ns, w); return false;
    case hp::Amt22Status::kBadCheckBits:
    case hp::Amt22Status::kBadLowBits: fault(c, Amt22Reject::kBadCheckBits, now_ns, w); return false;
  }
  const auto counts = static_cast<std::uint32_t>(hp::amt22_position(w, bits).value);
  const std::int64_t n = std::int64_t{1} << bits;
  std::int64_t step = 0;
  if (c.have) {
    step = static_cast<std::int64_t>(counts) - static_cast<std::int64_t>(c.last_counts);
    if (step > n / 2) step -= n;
    if (step < -n / 2) step += n;
    // A valid word the shaft could not have reached since the last accepted one is garbage.
    if (std::abs(step) > hp::amt22_max_counts(now_ns - c.last_ns, bits) + 1) {
      fault(c, Amt22Reject::kImplausible, now_ns, w);
      return false;
    }
  }
  // A frozen part sends the same valid word forever; with the motors armed the body cannot stay that still.
  if (c.stuck_check) {
    if ((!armed_ && !c.stuck) || w != c.last_word) {  // once frozen, only a new word ends it
      if (c.stuck) {
        log_->info("encoder {} ({}): word changed after {} frozen reads; used again", c.role, c.dev.path(),
                   c.same_run - static_cast<std::uint32_t>(config_.stuck_reads));
      }
      c.same_run = 0;
      c.stuck = false;
    }
    c.last_word = w;
    ++c.same_run;
    if (c.same_run > static_cast<std::uint32_t>(config_.stuck_reads)) {
      if (!c.stuck) {
        log_->warn("encoder {} ({}): word 0x{:04x} unchanged for {} reads with the motors armed: taken as frozen",
                   c.role, c.dev.path(), w, config_.stuck_reads);
      }
      c.stuck = true;
      fault(c, Amt22Reject::kStuck, now_ns, w);
      return false;
    }
  }
  if (!c.have) {
    // First reading: the turn that puts it into (−π, π] after the zero.
    double a = static_cast<double>(counts) * 2.0 * units::kPi / static_cast<double>(n) - c.zero_rad;
    std::int64_t turns = 0;
    while (a > units::kPi) {
      a -= 2.0 * units::kPi;
      --turns;
    }
    while (a <= -units::kPi) {
      a += 2.0 * units::kPi;
      ++turns;
    }
    c.acc_counts = static_cast<std::int64_t>(counts) + turns * n;
    c.have = true;
  } else {
    c.acc_counts += step;
  }
  c.last_counts = counts;
  c.last_ns = now_ns;
  angle_rad = static_cast<double>(c.acc_counts) * 2.0 * units::kPi / static_cast<double>(n) - c.zero_rad;
  return true;
}

EncoderReading Amt22Encoder::read() noexcept {
  ++counters_.reads;
  const std::int64_t now = monotonic_ns();
  EncoderReading r;
  double body = 0, disk = 0;
  // Both are read every time, so each keeps its own fault state and unwrapping.
  const bool body_ok = read_channel(*body_, now, body);
  const bool disk_ok = !disk_ || read_channel(*disk_, now, disk);
  if (!body_ok || !disk_ok) {
    ++counters_.invalid_reads;
    return r;
  }
  r.valid = true;
  r.body_rad = body;
  r.disk_rad = disk;
  return r;
}

}  // namespace horizon::runtime
