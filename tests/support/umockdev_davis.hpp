// tests/support/umockdev_davis.hpp — one emulated DAVIS camera (EmulatedDavis) plugged into its
// own umockdev testbed, as the USB driver tests and the daemon tests use it (docs/umockdev.md).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "emulated_davis.hpp"
#include "horizon/events/event.hpp"
#include "umockdev_testbed.hpp"
#include "umockdev_usb.hpp"

namespace horizon::test {

struct EmulatedDavisRig {
  std::unique_ptr<UmockdevTestbed> testbed;
  std::unique_ptr<EmulatedDavis> davis;
  std::unique_ptr<UmockdevUsbDevice> device;

  /// Replaces the camera: the old one goes first (one testbed at a time), then a new testbed,
  /// `model` streaming `events` under `serial`, and its node plugged in at bus 1, address 2.
  void plug(const EmulatedDavisModel& model, const std::string& serial, const std::vector<events::Event>& events);
  /// Removes the node, the camera and the testbed, in that order.
  void reset() noexcept;
  ~EmulatedDavisRig() { reset(); }
};

}  // namespace horizon::test
