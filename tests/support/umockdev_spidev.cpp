// tests/support/umockdev_spidev.cpp — the spidev ioctl ABI for SpidevNode.
#include "umockdev_spidev.hpp"

#include <linux/spi/spidev.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace horizon::test {
namespace {

constexpr std::uint32_t kSupportedModes = SPI_CPHA | SPI_CPOL | SPI_CS_HIGH | SPI_LSB_FIRST | SPI_3WIRE;
constexpr std::uint32_t kBufsiz = 4096;  // spidev's default bufsiz module parameter
constexpr std::uint32_t kControllerMaxHz = 125'000'000;
constexpr std::size_t kXferSize = sizeof(spi_ioc_transfer);  // 32 bytes

std::int64_t now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool bits_supported(unsigned b) { return b == 8 || b == 16 || b == 32; }
bool nbits_ok(unsigned n) { return n == 0 || n == 1 || n == 2 || n == 4; }

}  // namespace

SpidevNode::SpidevNode(SpiChip& chip, SpiSettings defaults) : chip_(chip), defaults_(defaults), settings_(defaults) {}

void SpidevNode::connected(const void* client) {
  std::lock_guard<std::mutex> lock(mu_);
  clients_[client] = generation_;
  ++stats_.opens;
}

void SpidevNode::vanished(const void* client) {
  std::lock_guard<std::mutex> lock(mu_);
  clients_.erase(client);
  ++stats_.closes;
}

void SpidevNode::set_present(bool present) {
  std::lock_guard<std::mutex> lock(mu_);
  if (present == present_) return;
  present_ = present;
  ++generation_;  // files opened before either state change belong to a device that is gone
  if (present) settings_ = defaults_;
}

void SpidevNode::fail_messages(int err, int count) {
  std::lock_guard<std::mutex> lock(mu_);
  fail_err_ = err;
  fail_count_ = count;
}

SpidevNode::Stats SpidevNode::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

SpiSettings SpidevNode::settings() const {
  std::lock_guard<std::mutex> lock(mu_);
  return settings_;
}

// Called with mu_ held.
bool SpidevNode::check_client(const IoctlCall& call) {
  const auto it = clients_.find(call.client());
  const bool stale = !present_ || (it != clients_.end() && it->second != generation_);
  if (stale) {
    ++stats_.stale;
    call.complete(-1, ESHUTDOWN);
    return false;
  }
  return true;
}

// Called with mu_ held.
bool SpidevNode::injected_failure(const IoctlCall& call) {
  if (fail_count_ == 0) return false;
  if (fail_count_ > 0) --fail_count_;
  ++stats_.failed;
  call.complete(-1, fail_err_);
  return true;
}

bool SpidevNode::ioctl(const IoctlCall& call) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!check_client(call)) return true;
  const unsigned long req = call.request();
  if (_IOC_TYPE(req) != SPI_IOC_MAGIC) {
    call.complete(-1, ENOTTY);
    return true;
  }
  const std::size_t size = _IOC_SIZE(req);
  // SPI_IOC_MESSAGE(n): nr 0, write direction, n × 32 bytes.
  if (_IOC_NR(req) == _IOC_NR(SPI_IOC_MESSAGE(0))) {
    if (_IOC_DIR(req) != _IOC_WRITE) {
      call.complete(-1, ENOTTY);
      return true;
    }
    if (size % kXferSize != 0) {
      call.complete(-1, EINVAL);
      return true;
    }
    if (injected_failure(call)) return true;
    return run_message(call, static_cast<unsigned>(size / kXferSize));
  }
  ++stats_.other_ioctls;
  IoctlMemory v = call.arg().resolve(0, size);
  if (!v.valid() || v.bytes().size() < size) {
    call.complete(-1, EFAULT);
    return true;
  }
  auto b = v.bytes();
  const auto put8 = [&](std::uint8_t x) { b[0] = x; };
  const auto put32 = [&](std::uint32_t x) { std::memcpy(b.data(), &x, 4); };
  const auto get32 = [&] {
    std::uint32_t x = 0;
    std::memcpy(&x, b.data(), 4);
    return x;
  };
  long result = 0;
  int err = 0;
  switch (req) {
    case SPI_IOC_RD_MODE: put8(static_cast<std::uint8_t>(settings_.mode)); break;
    case SPI_IOC_RD_MODE32: put32(settings_.mode); break;
    case SPI_IOC_RD_LSB_FIRST: put8((settings_.mode & SPI_LSB_FIRST) != 0 ? 1 : 0); break;
    case SPI_IOC_RD_BITS_PER_WORD: put8(settings_.bits_per_word); break;
    case SPI_IOC_RD_MAX_SPEED_HZ: put32(settings_.max_speed_hz); break;
    case SPI_IOC_WR_MODE:
    case SPI_IOC_WR_MODE32: {
      std::uint32_t m = req == SPI_IOC_WR_MODE ? (settings_.mode & ~0xFFU) | b[0] : get32();
      if ((m & ~kSupportedModes) != 0) {
        err = EINVAL;
      } else {
        settings_.mode = m;
      }
      break;
    }
    case SPI_IOC_WR_LSB_FIRST:
      settings_.mode = b[0] != 0 ? settings_.mode | SPI_LSB_FIRST : settings_.mode & ~std::uint32_t{SPI_LSB_FIRST};
      break;
    case SPI_IOC_WR_BITS_PER_WORD: {
      const unsigned bits = b[0] == 0 ? 8U : b[0];
      if (!bits_supported(bits)) {
        err = EINVAL;
      } else {
        settings_.bits_per_word = static_cast<std::uint8_t>(bits);
      }
      break;
    }
    case SPI_IOC_WR_MAX_SPEED_HZ: {
      const std::uint32_t hz = get32();
      if (hz == 0) {
        err = EINVAL;
      } else {
        settings_.max_speed_hz = hz;
      }
      break;
    }
    default: err = ENOTTY; break;
  }
  if (err != 0) result = -1;
  call.complete(result, err);
  return true;
}

bool SpidevNode::run_message(const IoctlCall& call, unsigned count) {
  ++stats_.messages;
  if (count == 0) {
    call.complete(0, 0);
    return true;
  }
  IoctlMemory block = call.arg().resolve(0, count * kXferSize);
  if (!block.valid()) {
    call.complete(-1, EFAULT);
    return true;
  }
  std::vector<SpiTransfer> xfers(count);
  std::uint64_t tx_total = 0, rx_total = 0, total = 0;
  // Read every field before resolving the buffers (resolving rewrites the pointer fields).
  std::vector<std::uint64_t> tx_ptr(count), rx_ptr(count);
  for (unsigned i = 0; i < count; ++i) {
    const std::size_t o = i * kXferSize;
    SpiTransfer& x = xfers[i];
    tx_ptr[i] = block.get<std::uint64_t>(o + offsetof(spi_ioc_transfer, tx_buf));
    rx_ptr[i] = block.get<std::uint64_t>(o + offsetof(spi_ioc_transfer, rx_buf));
    x.len = block.get<std::uint32_t>(o + offsetof(spi_ioc_transfer, len));
    x.requested_speed_hz = block.get<std::uint32_t>(o + offsetof(spi_ioc_transfer, speed_hz));
    x.delay_usecs = block.get<std::uint16_t>(o + offsetof(spi_ioc_transfer, delay_usecs));
    x.requested_bits_per_word = block.get<std::uint8_t>(o + offsetof(spi_ioc_transfer, bits_per_word));
    x.cs_change = block.get<std::uint8_t>(o + offsetof(spi_ioc_transfer, cs_change)) != 0;
    x.tx_nbits = block.get<std::uint8_t>(o + offsetof(spi_ioc_transfer, tx_nbits));
    x.rx_nbits = block.get<std::uint8_t>(o + offsetof(spi_ioc_transfer, rx_nbits));
    x.word_delay_usecs = block.get<std::uint8_t>(o + offsetof(spi_ioc_transfer, word_delay_usecs));
    // The SPI core's defaults: speed from the device, clamped to the controller; bits from the device.
    x.speed_hz = x.requested_speed_hz != 0 ? x.requested_speed_hz : settings_.max_speed_hz;
    if (x.speed_hz > kControllerMaxHz) x.speed_hz = kControllerMaxHz;
    x.bits_per_word = x.requested_bits_per_word != 0 ? x.requested_bits_per_word : settings_.bits_per_word;
    total += x.len;
    if (rx_ptr[i] != 0) rx_total += x.len;
    if (tx_ptr[i] != 0) tx_total += x.len;
    if (!bits_supported(x.bits_per_word) || !nbits_ok(x.tx_nbits) || !nbits_ok(x.rx_nbits) ||
        x.len % ((x.bits_per_word + 7U) / 8U) != 0) {
      call.complete(-1, EINVAL);
      return true;
    }
  }
  if (total > kBufsiz || tx_total > kBufsiz || rx_total > kBufsiz) {
    call.complete(-1, EMSGSIZE);
    return true;
  }
  for (unsigned i = 0; i < count; ++i) {
    const std::size_t o = i * kXferSize;
    SpiTransfer& x = xfers[i];
    if (tx_ptr[i] != 0 && x.len > 0) {
      IoctlMemory t = block.resolve(o + offsetof(spi_ioc_transfer, tx_buf), x.len);
      if (!t.valid()) {
        call.complete(-1, EFAULT);
        return true;
      }
      x.tx = t.bytes();
    }
    if (rx_ptr[i] != 0 && x.len > 0) {
      IoctlMemory r = block.resolve(o + offsetof(spi_ioc_transfer, rx_buf), x.len);
      if (!r.valid()) {
        call.complete(-1, EFAULT);
        return true;
      }
      x.rx = r.bytes();
    }
  }
  const SpiSettings s = settings_;
  const int rc = chip_.message(s, xfers, now_ns());
  if (rc < 0) {
    call.complete(-1, -rc);
  } else {
    call.complete(static_cast<long>(total), 0);
  }
  return true;
}

bool SpidevNode::run_half_duplex(const IoctlCall& call, bool is_read) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!check_client(call)) return true;
  if (injected_failure(call)) return true;
  IoctlMemory buf = call.arg();
  auto bytes = buf.bytes();
  if (bytes.size() > kBufsiz) {
    call.complete(-1, EMSGSIZE);
    return true;
  }
  ++stats_.messages;
  SpiTransfer x;
  x.len = static_cast<std::uint32_t>(bytes.size());
  x.speed_hz = settings_.max_speed_hz;
  x.bits_per_word = settings_.bits_per_word;
  if (is_read) {
    x.rx = bytes;
  } else {
    x.tx = bytes;
  }
  SpiTransfer one[1] = {x};
  const int rc = chip_.message(settings_, one, now_ns());
  if (rc < 0) {
    call.complete(-1, -rc);
  } else {
    call.complete(static_cast<long>(bytes.size()), 0);
  }
  return true;
}

bool SpidevNode::read(const IoctlCall& call) { return run_half_duplex(call, true); }
bool SpidevNode::write(const IoctlCall& call) { return run_half_duplex(call, false); }

}  // namespace horizon::test
