// Sliding event window: storage allocation only; the hot path is inline.
#include "horizon/estimate/event_window.hpp"

namespace horizon::estimate {

EventWindow::EventWindow(std::size_t capacity, std::int64_t window_us)
    : events_(capacity), capacity_(capacity), window_us_(window_us) {}

}  // namespace horizon::estimate
