// horizon/estimate/event_window.hpp — the sliding window of the N newest events.
//
// A fixed-capacity ring buffer of events in centred coordinates (u right, v up),
// holding at most `capacity` events no older than `window_us` (paper Sec. III-A:
// N = 80, 3 ms). Each stored event occupies a slot index in [0, capacity) that
// stays fixed while it is in the window, so the Hough accumulator can keep
// per-slot votes and un-vote exactly the events that leave. Evictions are
// reported through a callback. Single-threaded; no allocation after construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace horizon::estimate {

/// One event as the estimator keeps it: centred coordinates [px], time [µs].
struct WindowEvent {
  std::int64_t t_us = 0;
  float u_px = 0.0F;          ///< x − cx (right)
  float v_px = 0.0F;          ///< cy − y (up)
  std::uint8_t polarity = 0;  ///< 1 = ON, 0 = OFF
};

class EventWindow {
 public:
  /// Allocates `capacity` slots. Precondition: capacity ≥ 1, window_us ≥ 0
  /// (checked by the estimator's config validation).
  EventWindow(std::size_t capacity, std::int64_t window_us);

  /// Appends `e` (caller guarantees time order). If the window is full, the
  /// oldest event is evicted first and `on_evict(slot, event)` is called for it.
  /// Returns the slot now holding `e`.
  template <class OnEvict>
  std::size_t push(const WindowEvent& e, OnEvict&& on_evict) noexcept {
    if (size_ == capacity_) {
      const std::size_t slot = head_;
      on_evict(slot, events_[slot]);
      events_[slot] = e;
      head_ = next(head_);
      newest_t_us_ = e.t_us;
      return slot;
    }
    std::size_t slot = head_ + size_;
    if (slot >= capacity_) slot -= capacity_;
    events_[slot] = e;
    ++size_;
    newest_t_us_ = e.t_us;
    return slot;
  }

  /// Appends n events, event i being make(i) (caller guarantees time order and
  /// size() + n ≤ capacity(): nothing is evicted). One pass, no per-event checks.
  template <class Make>
  void append(std::size_t n, Make&& make) noexcept {
    if (n == 0) return;
    std::size_t slot = head_ + size_;
    if (slot >= capacity_) slot -= capacity_;
    WindowEvent* ev = events_.data();
    std::size_t last = slot;
    for (std::size_t i = 0; i < n; ++i) {
      ev[slot] = make(i);
      last = slot;
      slot = slot + 1 == capacity_ ? 0 : slot + 1;
    }
    size_ += n;
    newest_t_us_ = ev[last].t_us;
  }

  /// How many stored events have t_us < t_min_us (they are the oldest).
  [[nodiscard]] std::size_t count_older_than(std::int64_t t_min_us) const noexcept {
    std::size_t n = 0;
    std::size_t slot = head_;
    while (n < size_ && events_[slot].t_us < t_min_us) {
      ++n;
      slot = next(slot);
    }
    return n;
  }

  /// Evicts the n oldest events (n ≤ size()), calling on_evict(slot, event) for each.
  template <class OnEvict>
  void evict_oldest(std::size_t n, OnEvict&& on_evict) noexcept {
    for (std::size_t i = 0; i < n; ++i) {
      on_evict(head_, events_[head_]);
      head_ = next(head_);
      --size_;
    }
  }

  /// Evicts every event with t_us < t_min_us (oldest first), calling
  /// `on_evict(slot, event)` for each. Returns how many were evicted.
  template <class OnEvict>
  std::size_t evict_older_than(std::int64_t t_min_us, OnEvict&& on_evict) noexcept {
    std::size_t n = 0;
    while (size_ > 0 && events_[head_].t_us < t_min_us) {
      on_evict(head_, events_[head_]);
      head_ = next(head_);
      --size_;
      ++n;
    }
    return n;
  }

  /// Evicts by age relative to `now_us`: drops events older than now_us − window_us.
  template <class OnEvict>
  std::size_t evict_expired(std::int64_t now_us, OnEvict&& on_evict) noexcept {
    return evict_older_than(now_us - window_us_, on_evict);
  }

  /// Forgets all events without callbacks (the caller clears its votes itself).
  void clear() noexcept {
    head_ = 0;
    size_ = 0;
  }

  /// Calls f(slot, event) for each stored event, oldest first.
  template <class F>
  void for_each(F&& f) const noexcept {
    std::size_t slot = head_;
    for (std::size_t i = 0; i < size_; ++i) {
      f(slot, events_[slot]);
      slot = next(slot);
    }
  }

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == capacity_; }
  [[nodiscard]] std::int64_t window_us() const noexcept { return window_us_; }
  /// Timestamp of the newest event ever pushed (0 before the first push).
  [[nodiscard]] std::int64_t newest_t_us() const noexcept { return newest_t_us_; }
  /// Oldest stored event; precondition: !empty().
  [[nodiscard]] const WindowEvent& oldest() const noexcept { return events_[head_]; }
  [[nodiscard]] const WindowEvent& at_slot(std::size_t slot) const noexcept { return events_[slot]; }
  /// Slot of the i-th oldest stored event (i < size()).
  [[nodiscard]] std::size_t slot_of(std::size_t i) const noexcept {
    const std::size_t s = head_ + i;
    return s >= capacity_ ? s - capacity_ : s;
  }
  /// All slots, indexed by slot (for bulk reads; only stored slots are meaningful).
  [[nodiscard]] const WindowEvent* slots() const noexcept { return events_.data(); }

 private:
  [[nodiscard]] std::size_t next(std::size_t i) const noexcept { return i + 1 == capacity_ ? 0 : i + 1; }

  std::vector<WindowEvent> events_;
  std::size_t capacity_;
  std::int64_t window_us_;
  std::size_t head_ = 0;  ///< slot of the oldest event
  std::size_t size_ = 0;
  std::int64_t newest_t_us_ = 0;
};

}  // namespace horizon::estimate
