// One emulated DAVIS camera on its own testbed (see umockdev_davis.hpp).
#include "umockdev_davis.hpp"

namespace horizon::test {

void EmulatedDavisRig::plug(const EmulatedDavisModel& model, const std::string& serial,
                            const std::vector<events::Event>& events) {
  reset();
  testbed = std::make_unique<UmockdevTestbed>();
  davis = std::make_unique<EmulatedDavis>(model, serial, events);
  device = std::make_unique<UmockdevUsbDevice>(*testbed, *davis, davis->identity(), 1, 2);
  device->plug();
}

void EmulatedDavisRig::reset() noexcept {
  device.reset();
  davis.reset();
  testbed.reset();
}

}  // namespace horizon::test
