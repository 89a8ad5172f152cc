// src/view/channel.cpp — the lock-free structures between the reactor and the view server.
#include "horizon/view/channel.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include "horizon/error.hpp"

namespace horizon::view {

SnapshotBuffer::SnapshotBuffer(const HoughShape& shape) {
  for (Snapshot& s : slots_) s.counts.assign(std::max<std::size_t>(shape.buffer_size, 1), 0);
}

void SnapshotBuffer::publish() noexcept {
  back_ = static_cast<std::uint8_t>(back_ | kFresh);
  const std::uint8_t prev = middle_.exchange(back_, std::memory_order_acq_rel);
  back_ = static_cast<std::uint8_t>(prev & 3U);
  published_.fetch_add(1, std::memory_order_relaxed);
  if ((prev & kFresh) != 0) replaced_.fetch_add(1, std::memory_order_relaxed);
}

bool SnapshotBuffer::take() noexcept {
  if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
  const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
  front_ = static_cast<std::uint8_t>(prev & 3U);
  return true;
}

namespace {
std::size_t pow2_at_least(std::size_t n) { return std::bit_ceil(std::max<std::size_t>(n, 16)); }
}  // namespace

EventRing::EventRing(std::size_t capacity) : words_(pow2_at_least(capacity)), mask_(words_.size() - 1) {}

void EventRing::push(const events::EventPacket& p) noexcept {
  // Of a packet longer than the ring only the newest capacity() events would survive.
  const std::size_t skip = p.events.size() > words_.size() ? p.events.size() - words_.size() : 0;
  local_head_ += skip;
  claimed_.store(local_head_ + (p.events.size() - skip), std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);  // the claim is seen before any entry it covers
  for (std::size_t i = skip; i < p.events.size(); ++i) {
    words_[local_head_ & mask_].store(PackedEvent::pack(p.events[i]), std::memory_order_relaxed);
    ++local_head_;
  }
  head_.store(local_head_, std::memory_order_release);
}

std::size_t EventRing::copy_newest(std::int64_t window_us, std::vector<std::uint64_t>& out) const noexcept {
  const std::uint64_t h1 = head_.load(std::memory_order_acquire);
  const std::uint64_t want = std::min<std::uint64_t>({h1, out.size(), words_.size()});
  if (want == 0) return 0;
  // Newest first, stopping at the window's start.
  std::size_t n = 0;
  std::int64_t newest = 0;
  for (std::uint64_t i = 0; i < want; ++i) {
    const std::uint64_t w = words_[(h1 - 1 - i) & mask_].load(std::memory_order_relaxed);
    if (i == 0) newest = PackedEvent::t_us(w);
    if (newest - PackedEvent::t_us(w) >= window_us) break;
    out[n++] = w;
  }
  std::atomic_thread_fence(std::memory_order_acquire);
  // Every entry read was written by a store of an index below the claim read now; such a store
  // reused the slot of the index capacity() below it: the indices still intact are ≥ c2 − capacity.
  const std::uint64_t c2 = claimed_.load(std::memory_order_relaxed);
  const std::uint64_t cap = words_.size();
  if (c2 > cap) {
    const std::uint64_t oldest_ok = c2 - cap;
    const std::uint64_t limit = h1 > oldest_ok ? h1 - oldest_ok : 0;
    n = std::min<std::size_t>(n, limit);
  }
  std::reverse(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

TickRing::TickRing(std::size_t capacity)
    : entries_(std::make_unique<Entry[]>(pow2_at_least(capacity))),
      capacity_(pow2_at_least(capacity)),
      mask_(capacity_ - 1) {}

void TickRing::push(const TickSample& s) noexcept {
  claimed_.store(local_head_ + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);  // the claim is seen before the entry's fields
  Entry& e = entries_[local_head_ & mask_];
  e.index.store(s.index, std::memory_order_relaxed);
  e.t_us.store(s.t_us, std::memory_order_relaxed);
  e.host_ns.store(s.host_ns, std::memory_order_relaxed);
  e.est.store(s.est_deg, std::memory_order_relaxed);
  e.rate.store(s.rate_dps, std::memory_order_relaxed);
  e.ref.store(s.ref_deg, std::memory_order_relaxed);
  e.duty0.store(s.duty[0], std::memory_order_relaxed);
  e.duty1.store(s.duty[1], std::memory_order_relaxed);
  e.flags.store(s.flags, std::memory_order_relaxed);
  ++local_head_;
  head_.store(local_head_, std::memory_order_release);
}

void TickRing::copy_after(std::uint64_t after, std::vector<TickSample>& out) const {
  out.clear();
  const std::uint64_t h1 = head_.load(std::memory_order_acquire);
  const std::uint64_t first = h1 > capacity_ ? h1 - capacity_ : 0;
  for (std::uint64_t i = first; i < h1; ++i) {  // every retained position, in order
    const Entry& e = entries_[i & mask_];
    TickSample s;
    s.index = e.index.load(std::memory_order_relaxed);
    s.t_us = e.t_us.load(std::memory_order_relaxed);
    s.host_ns = e.host_ns.load(std::memory_order_relaxed);
    s.est_deg = e.est.load(std::memory_order_relaxed);
    s.rate_dps = e.rate.load(std::memory_order_relaxed);
    s.ref_deg = e.ref.load(std::memory_order_relaxed);
    s.duty[0] = e.duty0.load(std::memory_order_relaxed);
    s.duty[1] = e.duty1.load(std::memory_order_relaxed);
    s.flags = e.flags.load(std::memory_order_relaxed);
    out.push_back(s);
  }
  std::atomic_thread_fence(std::memory_order_acquire);
  const std::uint64_t c2 = claimed_.load(std::memory_order_relaxed);
  if (c2 > capacity_) {  // positions below c2 − capacity may have been rewritten meanwhile: drop them
    const std::uint64_t oldest_ok = c2 - capacity_;
    const std::uint64_t bad = oldest_ok > first ? oldest_ok - first : 0;
    out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(std::min<std::uint64_t>(bad, out.size())));
  }
  // The survivors are whole samples in push order; keep those after `after`.
  std::erase_if(out, [after](const TickSample& s) { return s.index <= after; });
}

std::size_t LatencyBins::bin(std::int64_t ns) noexcept {
  if (ns < 64) return 0;
  const auto u = static_cast<std::uint64_t>(ns);
  const int e = 63 - std::countl_zero(u);  // ≥ 6
  if (e >= 6 + kOctaves) return kCount - 1;
  const auto sub = static_cast<std::size_t>((u >> (e - 4)) & 15U);
  return 1 + static_cast<std::size_t>(e - 6) * kPerOctave + sub;
}

double LatencyBins::lower_ns(std::size_t bin) noexcept {
  if (bin == 0) return 0.0;
  if (bin >= kCount - 1) return std::ldexp(1.0, 6 + kOctaves);
  const std::size_t k = bin - 1;
  const int e = 6 + static_cast<int>(k / kPerOctave);
  return std::ldexp(16.0 + static_cast<double>(k % kPerOctave), e - 4);
}

double LatencyBins::upper_ns(std::size_t bin) noexcept {
  if (bin >= kCount - 1) return std::ldexp(1.0, 6 + kOctaves + 1);
  return lower_ns(bin + 1);
}

LatencyTable::LatencyTable()
    : counts_(std::make_unique<std::atomic<std::uint32_t>[]>(kLatencyRows * LatencyBins::kCount)) {}

void LatencyTable::copy(std::vector<std::uint32_t>& out) const {
  out.resize(kLatencyRows * LatencyBins::kCount);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = counts_[i].load(std::memory_order_relaxed);
}

Channel::Channel(const Config& config, Source source, const events::SensorGeometry& geometry, const HoughShape& shape,
                 std::string camera_kind)
    : snapshots(shape),
      events(std::max<std::size_t>(config.max_events * 2, 4096)),
      ticks(16384),
      config_(config),
      source_(source),
      geometry_(geometry),
      shape_(shape),
      camera_kind_(std::move(camera_kind)) {
  if (!(config.rate_hz > 0 && config.rate_hz <= 240)) throw UsageError("view rate: expected 0 < Hz ≤ 240");
  if (geometry.width > 2048 || geometry.height > 1024)
    throw UsageError("--view: sensors up to 2048 × 1024 px are shown");
}

}  // namespace horizon::view
