// tests/support/umockdev_amt22.hpp — two emulated AMT22s on /dev/spidev0.0 and /dev/spidev0.1.
//
// The rig of the real robot: one SPI controller (bus 0), the body encoder on
// chip select 0 and the disk encoder on chip select 1. Each is an EmulatedAmt22
// behind a SpidevNode in a UmockdevTestbed, with a spidev device in sysfs
// (SUBSYSTEM=spidev, MAJOR 153) and its /dev node. vanish() takes a node away
// the way the kernel does when the spi device is unbound (open files get
// ESHUTDOWN, the node and the sysfs entry go, a "remove" uevent is sent);
// reappear() brings it back with default settings ("add" uevent).
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>

#include "emulated_amt22.hpp"
#include "umockdev_spidev.hpp"
#include "umockdev_testbed.hpp"

namespace horizon::test {

class Amt22SpidevPair {
 public:
  /// angle[cs] gives chip select cs's true shaft angle [rad] at a CLOCK_MONOTONIC time.
  Amt22SpidevPair(UmockdevTestbed& testbed, std::array<std::function<double(std::int64_t)>, 2> angle,
                  Amt22Emulation emulation = {});
  ~Amt22SpidevPair();
  Amt22SpidevPair(const Amt22SpidevPair&) = delete;
  Amt22SpidevPair& operator=(const Amt22SpidevPair&) = delete;

  [[nodiscard]] static std::string devnode(int cs) { return "/dev/spidev0." + std::to_string(cs); }
  EmulatedAmt22& chip(int cs) { return *chips_[static_cast<std::size_t>(cs)]; }
  SpidevNode& node(int cs) { return *nodes_[static_cast<std::size_t>(cs)]; }
  void vanish(int cs);
  void reappear(int cs);
  [[nodiscard]] bool present(int cs) const { return !syspath_[static_cast<std::size_t>(cs)].empty(); }

  /// True when this machine has a real spidev node of that name (tests must not touch it).
  static bool real_device_exists();

 private:
  void add(int cs);
  UmockdevTestbed& tb_;
  std::array<std::unique_ptr<EmulatedAmt22>, 2> chips_;
  std::array<std::unique_ptr<SpidevNode>, 2> nodes_;
  std::array<std::string, 2> syspath_;
};

}  // namespace horizon::test
