// src/cli/devices.cpp — `horizon devices [--json FILE|-]`: the event cameras on the USB buses.
//
// One line per DAVIS or DVXplorer: model (from the chip id), serial, USB firmware and FPGA logic versions,
// bus and address, sensor size, and whether horizon can drive it — with the reason and the fix
// when it cannot (permissions: the udev rule tools/99-horizon.rules; busy; versions; model).
// Exit 0 also when there is none (the message says what was looked for).
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "command.hpp"
#include "guarded.hpp"
#include "horizon/runtime/davis_port.hpp"
#include "horizon/runtime/davis_protocol.hpp"
#include "json_out.hpp"

namespace horizon::cli {
namespace {

nlohmann::json listing_json(const runtime::DavisListing& l) {
  const auto& i = l.info;
  nlohmann::json j{{"model", l.model},   {"serial", i.serial},   {"usb", fmt::format("152a:{:04x}", i.pid)},
                   {"bus", i.bus},       {"address", i.address}, {"firmware_version", i.firmware_version},
                   {"usable", l.usable}, {"why_not", l.why}};
  if (l.probed) {
    j["logic_version"] = fmt::format("{}.{}", i.logic_version, i.logic_patch);
    j["chip_id"] = i.chip_id;
    j["width"] = i.width;
    j["height"] = i.height;
  }
  return j;
}

void print_listing(const runtime::DavisListing& l) {
  const auto& i = l.info;
  std::printf("%s  serial %s  USB 152a:%04x (%s) bus %03u address %03u  firmware %u", l.model.c_str(),
              i.serial.empty() ? "?" : i.serial.c_str(), i.pid, runtime::davis_usb_chip(i.pid), i.bus, i.address,
              i.firmware_version);
  if (l.probed)
    std::printf("  logic %u.%u  chip %u  %ux%u", i.logic_version, i.logic_patch, i.chip_id, i.width, i.height);
  std::printf("\n    %s%s\n",
              l.usable ? "usable by horizon (camera.kind = \"davis\")" : "not usable: ", l.usable ? "" : l.why.c_str());
}

void setup_devices(CLI::App& app, int& exit_code) {
  auto json = std::make_shared<std::string>();
  CLI::App* cmd =
      app.add_subcommand("devices", "List the event cameras on the USB buses and whether horizon can use them");
  add_json_option(cmd, *json, "the list (one object per camera)");
  on_run(cmd, exit_code, [json] {
    const auto list = runtime::list_davis_devices();
    if (!json->empty()) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& l : list) a.push_back(listing_json(l));
      write_json(*json, a.dump(2));
      if (json_to_stdout(*json)) return 0;
    }
    if (list.empty()) {
      std::printf("no DAVIS camera found (USB VID 0x152A, PID 0x841B FX2 / 0x841A FX3)\n");
      return 0;
    }
    for (const auto& l : list) print_listing(l);
    return 0;
  });
}

}  // namespace

HORIZON_REGISTER_COMMAND(setup_devices);

}  // namespace horizon::cli
