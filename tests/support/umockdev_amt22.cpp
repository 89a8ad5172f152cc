// tests/support/umockdev_amt22.cpp — the two chip selects of the encoder bus in a testbed.
#include "umockdev_amt22.hpp"

#include <unistd.h>

namespace horizon::test {

Amt22SpidevPair::Amt22SpidevPair(UmockdevTestbed& testbed, std::array<std::function<double(std::int64_t)>, 2> angle,
                                 Amt22Emulation emulation)
    : tb_(testbed) {
  for (int cs = 0; cs < 2; ++cs) {
    Amt22Emulation e = emulation;
    e.seed = emulation.seed + static_cast<std::uint64_t>(cs);
    chips_[cs] = std::make_unique<EmulatedAmt22>(std::move(angle[cs]), e);
    nodes_[cs] = std::make_unique<SpidevNode>(*chips_[cs]);
    tb_.attach(devnode(cs), *nodes_[cs]);
    add(cs);
  }
}

Amt22SpidevPair::~Amt22SpidevPair() {
  for (int cs = 0; cs < 2; ++cs) tb_.detach(devnode(cs));
}

bool Amt22SpidevPair::real_device_exists() {
  // Checked before a testbed exists (UMOCKDEV_DIR unset: the preload passes through).
  return ::access("/dev/spidev0.0", F_OK) == 0 || ::access("/dev/spidev0.1", F_OK) == 0;
}

void Amt22SpidevPair::add(int cs) {
  DeviceSpec d;
  d.subsystem = "spidev";
  d.name = "spidev0." + std::to_string(cs);
  d.devnode = devnode(cs);
  d.attributes = {{"dev", "153:" + std::to_string(cs)}};
  d.properties = {{"MAJOR", "153"}, {"MINOR", std::to_string(cs)}, {"SUBSYSTEM", "spidev"}};
  syspath_[cs] = tb_.add_device(d);
}

void Amt22SpidevPair::vanish(int cs) {
  if (syspath_[cs].empty()) return;
  nodes_[cs]->set_present(false);   // files open now fail with ESHUTDOWN from here on
  tb_.remove_device(syspath_[cs]);  // "remove" uevent, sysfs entry and /dev node gone
  syspath_[cs].clear();
}

void Amt22SpidevPair::reappear(int cs) {
  if (!syspath_[cs].empty()) return;
  nodes_[cs]->set_present(true);  // a fresh spi device with default settings
  add(cs);
}

}  // namespace horizon::test
