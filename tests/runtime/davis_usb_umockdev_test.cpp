// tests/runtime/davis_usb_umockdev_test.cpp — DavisCamera with its real libusb port against the
// emulated DAVIS240C, DAVIS346B and DVXplorer Lite under umockdev (docs/davis-driver.md, "The
// emulated camera").
//
// Runs under umockdev-wrapper: libusb in this process enumerates the testbed's sysfs, opens
// /dev/bus/usb/001/002 and sends its usbdevfs ioctls to UsbdevfsNode, which answers from
// EmulatedDavis (register model + each model's recording on 0x82).
// Checked: every register write of the configuration sequence arrives in order with the
// documented values and delays, the decoded events equal the recording's exactly, the clock
// mapping follows the camera clock, the drop statistics are read, and every fault ends in its
// documented state on every model (lost → waiting → streaming again; unplug → waiting for
// hotplug → replug).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "emulated_davis.hpp"
#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/dvxplorer.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/davis_camera.hpp"
#include "horizon/runtime/reactor.hpp"
#include "umockdev_davis.hpp"
#include "umockdev_usb.hpp"

namespace horizon::test {
namespace {
namespace fs = std::filesystem;
namespace pd = protocol::davis;
using runtime::DavisCamera;
using runtime::DavisSection;
using runtime::DavisState;
using runtime::Reactor;
using runtime::TraceRing;

constexpr const char* kSerial = "EMU00240";

fs::path recording_path() { return fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c" / "IMU_translBoxes.aedat"; }
fs::path recording_346_path() {
  return fs::path(HORIZON_SHARED_DATA_DIR) / "davis346-wheel" / "dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4";
}

fs::path recording_dvx_path() { return fs::path(HORIZON_SHARED_DATA_DIR) / "dvxplorer" / "sample.aedat4"; }

const std::vector<events::Event>& recording() {
  static const std::vector<events::Event> r = read_recording_events(recording_path().string());
  return r;
}
const std::vector<events::Event>& recording_346() {
  static const std::vector<events::Event> r = read_recording_events(recording_346_path().string());
  return r;
}

const std::vector<events::Event>& recording_dvx() {
  static const std::vector<events::Event> r = read_recording_events(recording_dvx_path().string());
  return r;
}

// The writes a list of start steps makes, as the device should see them.
std::vector<EmulatedDavis::Write> expected_writes(const std::vector<runtime::DavisStep>& steps) {
  std::vector<EmulatedDavis::Write> w;
  for (const runtime::DavisStep& s : steps) {
    if (s.kind != runtime::DavisStep::Kind::kControl) continue;
    const auto& r = s.request;
    if (r.request == pd::kRequestConfig) {
      w.push_back({false, static_cast<std::uint8_t>(r.value), r.index, pd::be32(r.data.data()), 0});
    } else {
      for (std::size_t i = 0; i < r.value; ++i) {
        const pd::ParamWrite p = pd::decode_record(r.data, i);
        w.push_back({true, p.module, p.param, p.value, 0});
      }
    }
  }
  return w;
}

// The device saw exactly the writes of the driver's start sequence for `info`, in order.
::testing::AssertionResult writes_as_sequenced(const std::vector<EmulatedDavis::Write>& writes,
                                               const runtime::DavisDeviceInfo& info) {
  const auto want = expected_writes(runtime::davis_start_steps(DavisSection{}, info));
  if (writes.size() != want.size())
    return ::testing::AssertionFailure() << writes.size() << " writes, the sequence has " << want.size();
  for (std::size_t i = 0; i < want.size(); ++i) {
    const auto& g = writes[i];
    const auto& w = want[i];
    if (g.multi != w.multi || g.module != w.module || g.param != w.param || g.value != w.value)
      return ::testing::AssertionFailure()
             << "write " << i << ": (" << int{g.module} << ", " << g.param << ") = " << g.value
             << (g.multi ? " multi" : "") << ", the sequence has (" << int{w.module} << ", " << w.param
             << ") = " << w.value << (w.multi ? " multi" : "");
  }
  return ::testing::AssertionSuccess();
}

class DavisUsb : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!umockdev_preloaded()) GTEST_SKIP() << "needs libumockdev-preload: run under umockdev-wrapper (CTest does)";
    if (recording().empty()) GTEST_SKIP() << "recording not found: " << recording_path();
    rig_.plug(davis240c_model(), kSerial, recording());
  }
  void TearDown() override {
    cam_.reset();
    rig_.reset();
  }
  // Shedding off: every event must arrive even when this loaded machine hands a transfer over
  // late (shedding has its own tests, davis_stream_test.cpp).
  void start(DavisSection s = {}) {
    cam_ = std::make_unique<DavisCamera>(r_.io(), s, trace_);
    if (collect_imu_)
      cam_->set_imu_handler([this](std::span<const protocol::WireImuSample> imu, std::int64_t) {
        imu_got_.insert(imu_got_.end(), imu.begin(), imu.end());
      });
    runtime::ShedConfig no_shed;
    no_shed.enabled = false;
    cam_->set_shedding(no_shed);
    cam_->start(
        [this](const events::EventPacket& p) {
          got_.insert(got_.end(), p.events.begin(), p.events.end());
          last_arrival_ns_ = p.arrival_ns;
        },
        [this](bool up, const std::string& m) { states_.emplace_back(up, m); });
  }
  // Runs the reactor until `done` or `timeout_s` passed; true when done.
  bool run_until(const std::function<bool()>& done, double timeout_s) {
    const std::int64_t end = runtime::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (!done()) {
      if (runtime::monotonic_ns() > end) return false;
      r_.run_for_ns(5'000'000);
    }
    return true;
  }
  std::size_t connects() const {
    return static_cast<std::size_t>(
        std::count_if(states_.begin(), states_.end(), [](const auto& s) { return s.first; }));
  }

  Reactor r_;
  TraceRing trace_{4096};
  EmulatedDavisRig rig_;
  std::unique_ptr<DavisCamera> cam_;
  std::vector<events::Event> got_;
  bool collect_imu_ = false;
  std::vector<protocol::WireImuSample> imu_got_;
  std::int64_t last_arrival_ns_ = 0;
  std::vector<std::pair<bool, std::string>> states_;
};

struct ModelCase {
  const char* name;
  EmulatedDavisModel (*model)();
  const char* serial;
  const std::vector<events::Event>& (*events)();
  std::uint32_t first_bias;    // (5, first parameter) as docs/davis-protocol.md gives it
  std::uint32_t early_cycles;  // 1 slice × 125 µs × USB clock × deviation
  std::uint16_t width, height;
};

class DavisUsbModel : public DavisUsb, public ::testing::WithParamInterface<ModelCase> {};

TEST_P(DavisUsbModel, configures_in_order_and_streams_the_recording_exactly) {
  const ModelCase mc = GetParam();
  const auto& rec = mc.events();
  if (rec.empty()) GTEST_SKIP() << "recording for " << mc.name << " not found";
  rig_.plug(mc.model(), mc.serial, rec);
  rig_.davis->set_drop_counters(0x1'0000'0002ULL, 5);
  start();
  const std::size_t n = rec.size();
  ASSERT_TRUE(run_until([&] { return got_.size() >= n && cam_->device_stats().reads >= 1; }, 15.0))
      << "state " << to_string(cam_->state()) << ", " << got_.size() << " of " << n << " events, "
      << cam_->last_message();
  EXPECT_EQ(cam_->state(), DavisState::kStreaming);
  ASSERT_EQ(connects(), 1U);

  // What the driver read at open.
  const auto& info = cam_->info();
  EXPECT_EQ(info.serial, mc.serial);
  EXPECT_EQ(info.chip_id, mc.model().chip_id);
  EXPECT_EQ(info.firmware_version, mc.model().bcd_device & 0xFFU);
  EXPECT_EQ(info.width, mc.width);
  EXPECT_EQ(info.height, mc.height);
  EXPECT_EQ(cam_->device_description()->model, mc.name);
  EXPECT_EQ(info.bus, 1);
  EXPECT_EQ(info.address, 2);
  const auto reads = rig_.davis->reads();
  ASSERT_GE(reads.size(), pd::kProbeParams.size());
  for (std::size_t i = 0; i < pd::kProbeParams.size(); ++i)
    EXPECT_EQ(reads[i], std::make_pair(pd::kProbeParams[i].module, std::uint16_t{pd::kProbeParams[i].param})) << i;

  // Every write, in order, as the driver's sequence says, and as the docs give the values.
  const auto writes = rig_.davis->writes();
  ASSERT_TRUE(writes_as_sequenced(writes, info));
  const auto find = [&](std::uint8_t m, std::uint8_t p, std::uint32_t v) {
    const auto it = std::find_if(writes.begin(), writes.end(),
                                 [&](const auto& w) { return w.module == m && w.param == p && w.value == v; });
    return it == writes.end() ? -1 : static_cast<int>(it - writes.begin());
  };
  EXPECT_EQ(find(5, 0, mc.first_bias), 0);                         // the first bias, the first write
  EXPECT_GE(find(5, 36 - (mc.width == 240 ? 15 : 0), 0x8410), 0);  // SSN: reference 1, regulator 33
  EXPECT_GE(find(9, 1, mc.early_cycles), 0);                       // the early-packet delay in USB-clock cycles
  const int chip = find(0, 3, 1), usb = find(9, 0, 1), ts = find(0, 1, 1), mux = find(0, 0, 1), dvs = find(1, 3, 1);
  const int off = find(1, 3, 0);  // first of "all off"
  ASSERT_TRUE(off >= 0 && chip > off && usb > chip && ts > usb && mux > ts && dvs > mux);
  EXPECT_GE(writes[chip].t_ns - writes[off + 9].t_ns, 10'000'000);  // 10 ms after all off
  EXPECT_GE(writes[usb].t_ns - writes[chip].t_ns, 200'000'000);     // 200 ms for the biases
  EXPECT_GE(writes[dvs].t_ns - writes[mux].t_ns, 50'000'000);       // 50 ms before the DVS
  EXPECT_EQ(rig_.davis->reg(pd::kModAps, pd::aps::kRun), 0U);
  EXPECT_EQ(rig_.davis->reg(pd::kModImu, pd::imu::kRunAccelerometer), 0U);
  EXPECT_EQ(rig_.davis->clear_halts(), 1U);

  // The events, exactly.
  EXPECT_EQ(cam_->counters().shed_transfers, 0U);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(got_[i], rig_.davis->as_sent(rec[i])) << "event " << i;
  EXPECT_EQ(cam_->stream().wire().total_violations(), 0U);

  // The clock mapping follows the camera clock (the emulation paces it by the host clock).
  ASSERT_TRUE(cam_->mapping().valid());
  EXPECT_LT(std::abs(cam_->mapping().drift_ppm()), 5000.0);
  const std::int64_t mapped = cam_->mapping().to_host_ns(got_.back().t_us);
  EXPECT_LT(std::abs(mapped - last_arrival_ns_), 50'000'000) << "mapped " << mapped << " arrival " << last_arrival_ns_;

  // Drop statistics: 64-bit counters, high word first.
  EXPECT_EQ(cam_->device_stats().mux_dvs_dropped, 0x1'0000'0002ULL);
  EXPECT_EQ(cam_->device_stats().dvs_events_dropped, 5U);
  EXPECT_EQ(cam_->counters().device_drops, 0x1'0000'0002ULL + 5U);

  cam_->stop();
  EXPECT_EQ(cam_->state(), DavisState::kStopped);
  EXPECT_EQ(rig_.davis->reg(pd::kModDvs, pd::dvs::kRun), 0U);  // "all off" at stop
  EXPECT_EQ(rig_.device->node().queued(), 0U);                 // every transfer came back
  const auto c = rig_.device->node().counters();
  EXPECT_EQ(c.claims, 1U);
  EXPECT_EQ(c.releases, 1U);
}

INSTANTIATE_TEST_SUITE_P(
    Models, DavisUsbModel,
    ::testing::Values(ModelCase{"DAVIS240C", davis240c_model, "EMU00240", recording, 0x427F, 3750, 240, 180},
                      // VDAC ApsOverflowLevel (27, 6); 125 × 80 MHz × 1.008
                      ModelCase{"DAVIS346B", davis346b_model, "EMU00346", recording_346, 0x019B, 10080, 346, 260}),
    [](const auto& p) { return std::string(p.param.name); });

// The DVXplorer Lite (dvxplorer/sample.aedat4, 320 × 240): its own probe, its own tables
// (docs/dvxplorer.md), its event format re-encoded on the wire.
TEST_F(DavisUsb, dvxplorer_configures_from_its_own_tables_and_streams_its_recording_exactly) {
  namespace x = protocol::dvxplorer;
  const auto& rec = recording_dvx();
  if (rec.empty()) GTEST_SKIP() << "recording not found: " << recording_dvx_path();
  rig_.plug(dvxplorer_lite_model(), "EMUDVX01", rec);
  rig_.davis->set_drop_counters(7, 3);
  start();
  const std::size_t n = rec.size();
  ASSERT_TRUE(run_until([&] { return got_.size() >= n && cam_->device_stats().reads >= 1; }, 15.0))
      << "state " << to_string(cam_->state()) << ", " << got_.size() << " of " << n << " events, "
      << cam_->last_message();
  ASSERT_EQ(connects(), 1U);
  const auto& info = cam_->info();
  EXPECT_EQ(info.pid, x::kPid);
  EXPECT_EQ(info.chip_id, x::kChipDvxplorerLite);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(cam_->device_description()->model, "DVXplorer Lite");
  EXPECT_NE(states_.front().second.find("DVXplorer Lite serial EMUDVX01 (FX3 152a:8419"), std::string::npos)
      << states_.front().second;

  // Probe: the FPGA registers, then the two sensor registers the sequence modifies.
  const auto reads = rig_.davis->reads();
  ASSERT_GE(reads.size(), x::kProbeParams.size() + 2);
  for (std::size_t i = 0; i < x::kProbeParams.size(); ++i)
    EXPECT_EQ(reads[i], std::make_pair(x::kProbeParams[i].module, std::uint16_t{x::kProbeParams[i].param})) << i;
  EXPECT_EQ(reads[x::kProbeParams.size()], std::make_pair(x::kModSensor, x::reg::kDigitalEnable));
  EXPECT_EQ(reads[x::kProbeParams.size() + 1], std::make_pair(x::kModSensor, x::reg::kSubsampleRatio));

  // Every write in the driver's order; and, independently, as the tables give them.
  const auto writes = rig_.davis->writes();
  ASSERT_TRUE(writes_as_sequenced(writes, info));
  EXPECT_EQ(writes[0].module, pd::kModMux);  // RUN_CHIP first, then 10 ms, then the sensor
  EXPECT_EQ(writes[0].param, pd::mux::kRunChip);
  for (std::size_t i = 0; i < x::kSensorInit.size(); ++i) {
    EXPECT_EQ(writes[1 + i].module, x::kModSensor) << i;
    EXPECT_EQ(writes[1 + i].param, x::kSensorInit[i].reg) << i;
    EXPECT_EQ(writes[1 + i].value, x::kSensorInit[i].value) << i;
  }
  EXPECT_GE(writes[1].t_ns - writes[0].t_ns, 10'000'000);
  const auto last_of = [&](std::uint8_t m, std::uint16_t p) {
    int at = -1;
    for (std::size_t i = 0; i < writes.size(); ++i)
      if (writes[i].module == m && writes[i].param == p) at = static_cast<int>(i);
    return at;
  };
  EXPECT_EQ(writes[static_cast<std::size_t>(last_of(x::kModSensor, x::reg::kDigitalEnable))].value, 0x07U);
  EXPECT_EQ(writes[static_cast<std::size_t>(last_of(x::kModSensor, x::reg::kSubsampleRatio))].value, 0xC9U);
  EXPECT_EQ(last_of(x::kModSensor, x::reg::kDualBinning), -1);  // not on the Lite
  EXPECT_EQ(last_of(pd::kModAps, pd::aps::kRun), -1);           // no APS module
  const int mode = last_of(x::kModSensor, x::reg::kControlMode), dvs = last_of(pd::kModDvs, pd::dvs::kRun),
            mux = last_of(pd::kModMux, pd::mux::kRun);
  EXPECT_EQ(mode, static_cast<int>(writes.size()) - 1);  // streaming is the last write
  EXPECT_EQ(writes[static_cast<std::size_t>(mode)].value, x::kModeStream);
  EXPECT_GE(writes[static_cast<std::size_t>(dvs)].t_ns - writes[static_cast<std::size_t>(mux)].t_ns, 50'000'000);

  // The events exactly, in the DVXplorer's format.
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(got_[i], rig_.davis->as_sent(rec[i])) << "event " << i;
  EXPECT_EQ(cam_->stream().wire().total_violations(), 0U);
  EXPECT_EQ(cam_->counters().device_drops, 10U);
  cam_->stop();
  EXPECT_EQ(rig_.davis->reg(pd::kModDvs, pd::dvs::kRun), 0U);
  EXPECT_FALSE(rig_.davis->streaming());
  EXPECT_EQ(rig_.device->node().queued(), 0U);
}

// The three emulated cameras the fault and hotplug cases run on, each with its own recording.
struct Camera {
  const char* name;
  EmulatedDavisModel (*model)();
  const char* serial;
  const std::vector<events::Event>& (*events)();
};
constexpr Camera kCameras[] = {{"DAVIS240C", davis240c_model, "EMU00240", recording},
                               {"DAVIS346B", davis346b_model, "EMU00346", recording_346},
                               {"DVXplorer_Lite", dvxplorer_lite_model, "EMUDVX01", recording_dvx}};

// The documented end state of a fault (docs/davis-driver.md, "The emulated camera").
enum class Outcome : std::uint8_t {
  kLossless,     // the stream goes on, no event lost
  kReconnects,   // lost → transfers drained → configured again on the rescan timer
  kRejectedOnce  // the probe is rejected with the reason, the camera retried and streaming
};

struct FaultCase {
  const char* name;
  DavisFault fault;
  int count;  // transfers / requests / reads it applies to
  Outcome outcome;
  const char* message;  // in the loss or rejection report
};

constexpr FaultCase kFaults[] = {
    {"stall", DavisFault::kStall, 1, Outcome::kReconnects, "endpoint stalled"},
    {"babble", DavisFault::kOverflow, 1, Outcome::kReconnects, "overflow"},
    {"bus_error", DavisFault::kBusError, 1, Outcome::kReconnects, "transfer error"},
    // Once streaming, the next control request is the once-a-second drop-statistics read.
    {"statistics_read_timeout", DavisFault::kControlTimeout, 1, Outcome::kReconnects, "timed out"},
    {"statistics_read_stall", DavisFault::kControlStall, 1, Outcome::kReconnects, "endpoint stalled"},
    {"short_packets", DavisFault::kShortPackets, 50, Outcome::kLossless, ""},
    {"zero_length_packets", DavisFault::kZeroLength, 50, Outcome::kLossless, ""},
    // The first read (the logic version) answers 0xFFFFFFFF.
    {"garbage_probe", DavisFault::kGarbageProbe, 1, Outcome::kRejectedOnce, "FPGA logic version 4294967295"},
};

class DavisUsbFault : public DavisUsb, public ::testing::WithParamInterface<std::tuple<Camera, FaultCase>> {
 protected:
  void SetUp() override {
    DavisUsb::SetUp();
    if (IsSkipped()) return;
    cam_case_ = std::get<0>(GetParam());
    if (cam_case_.events().empty()) GTEST_SKIP() << "recording for " << cam_case_.name << " not found";
    rig_.plug(cam_case_.model(), cam_case_.serial, cam_case_.events());
  }
  // Every event received so far equals the recording's, in order (the stream from its start).
  ::testing::AssertionResult exact_so_far() const {
    const auto& rec = cam_case_.events();
    for (std::size_t i = 0; i < got_.size() && i < rec.size(); ++i)
      if (!(got_[i] == rig_.davis->as_sent(rec[i])))
        return ::testing::AssertionFailure() << "event " << i << " of " << got_.size() << " differs";
    return ::testing::AssertionSuccess();
  }
  Camera cam_case_{};
};

TEST_P(DavisUsbFault, ends_in_its_documented_state) {
  const FaultCase f = std::get<1>(GetParam());
  DavisSection s;
  s.reconnect_period_s = 0.1;
  if (f.outcome == Outcome::kRejectedOnce) {
    rig_.davis->inject(f.fault, f.count);
    start(s);
    ASSERT_TRUE(run_until([&] { return connects() == 1 && got_.size() > 2000; }, 10.0)) << cam_->last_message();
    ASSERT_GE(states_.size(), 2U);
    EXPECT_FALSE(states_.front().first);
    EXPECT_NE(states_.front().second.find(f.message), std::string::npos) << states_.front().second;
    EXPECT_EQ(cam_->counters().disconnects, 0U);  // never streamed before the retry
    EXPECT_TRUE(exact_so_far());                  // and the retry's stream starts at the first event
  } else {
    start(s);
    ASSERT_TRUE(run_until([&] { return got_.size() > 2000; }, 10.0)) << cam_->last_message();
    const std::size_t before = got_.size();
    rig_.davis->inject(f.fault, f.count);
    if (f.outcome == Outcome::kReconnects) {
      ASSERT_TRUE(run_until([&] { return connects() >= 2 && got_.size() > before + 2000; }, 10.0))
          << to_string(cam_->state()) << ": " << cam_->last_message();
      const auto lost = std::find_if(states_.begin(), states_.end(), [](const auto& x) { return !x.first; });
      ASSERT_NE(lost, states_.end());
      EXPECT_NE(lost->second.find(f.message), std::string::npos) << lost->second;
      EXPECT_NE(lost->second.find(cam_case_.serial), std::string::npos) << lost->second;
      EXPECT_EQ(cam_->counters().disconnects, 1U);
      EXPECT_EQ(rig_.davis->clear_halts(), 2U);  // configured again: the halt on 0x82 cleared anew
    } else {
      ASSERT_TRUE(run_until([&] { return rig_.davis->pending(f.fault) == 0 && got_.size() > before + 5000; }, 10.0))
          << cam_->last_message();
      EXPECT_EQ(connects(), 1U);  // the stream never stopped
      EXPECT_TRUE(exact_so_far());
    }
  }
  EXPECT_EQ(rig_.davis->pending(f.fault), 0);
  EXPECT_EQ(cam_->stream().wire().total_violations(), 0U);
  cam_->stop();
  EXPECT_EQ(rig_.device->node().queued(), 0U);
}

INSTANTIATE_TEST_SUITE_P(Faults, DavisUsbFault,
                         ::testing::Combine(::testing::ValuesIn(kCameras), ::testing::ValuesIn(kFaults)),
                         [](const auto& p) {
                           return std::string(std::get<0>(p.param).name) + "_" + std::get<1>(p.param).name;
                         });

class DavisUsbHotplug : public DavisUsb, public ::testing::WithParamInterface<Camera> {};

TEST_P(DavisUsbHotplug, unplugged_mid_stream_waits_for_hotplug_and_rearms_when_plugged_back) {
  const Camera c = GetParam();
  const auto& rec = c.events();
  if (rec.empty()) GTEST_SKIP() << "recording for " << c.name << " not found";
  rig_.plug(c.model(), c.serial, rec);
  start();
  ASSERT_TRUE(run_until([&] { return got_.size() > 5000; }, 10.0)) << cam_->last_message();
  rig_.device->unplug();
  ASSERT_TRUE(run_until([&] { return cam_->state() == DavisState::kWaiting; }, 5.0)) << to_string(cam_->state());
  ASSERT_GE(states_.size(), 2U);
  EXPECT_FALSE(states_.back().first);
  // The loss report; a rescan may follow it and report the half-removed node (cannot open,
  // LIBUSB_ERROR_NO_DEVICE) when sysfs still lists the device.
  const auto lost = std::find_if(states_.begin(), states_.end(), [](const auto& x) { return !x.first; });
  ASSERT_NE(lost, states_.end());
  EXPECT_NE(lost->second.find("device gone"), std::string::npos) << lost->second;
  EXPECT_NE(lost->second.find(c.serial), std::string::npos) << lost->second;
  EXPECT_EQ(rig_.device->node().queued(), 0U);
  const std::size_t before = got_.size();
  const std::uint64_t last_id = cam_->stream().next_packet_id();

  rig_.davis->power_cycle();
  rig_.device->plug();
  ASSERT_TRUE(run_until([&] { return connects() == 2 && got_.size() > before + 5000; }, 10.0))
      << to_string(cam_->state()) << ": " << cam_->last_message();
  EXPECT_TRUE(cam_->hotplug());
  EXPECT_GT(cam_->stream().next_packet_id(), last_id);
  // The replugged camera starts its stream again from its first event.
  EXPECT_EQ(got_[before], rig_.davis->as_sent(rec[0]));
  EXPECT_EQ(cam_->stream().wire().total_violations(), 0U);
  cam_->stop();
  EXPECT_EQ(rig_.device->node().queued(), 0U);
}

INSTANTIATE_TEST_SUITE_P(Models, DavisUsbHotplug, ::testing::ValuesIn(kCameras),
                         [](const auto& p) { return std::string(p.param.name); });

// The IMU with `camera.davis.imu = true`: the recording's samples (davis240c/IMU_translBoxes.aedat
// 4,833, dvxplorer/sample.aedat4 475; the DAVIS346 wheel recording has none, so a deterministic
// 1 kHz stream over its span) go on the wire interleaved with the events in time order, with the
// ranges the driver configured in the scale byte (DAVIS: InvenSense ±4 g / ±500 °/s; DVXplorer:
// Bosch ±4 g / ±500 °/s, axes turned), and the driver hands them on equal to the recording's:
// times exact, values within half a count of the wire's quantisation. The events stay exact (an
// IMU sample out of time order would make the encoder reset the clock and shift every later
// event), and the wire shows no violation.
class DavisUsbImu : public DavisUsb, public ::testing::WithParamInterface<Camera> {};

TEST_P(DavisUsbImu, streams_the_imu_samples_with_the_events_and_the_driver_decodes_them_equal) {
  const Camera c = GetParam();
  const auto& rec = c.events();
  if (rec.empty()) GTEST_SKIP() << "recording for " << c.name << " not found";
  rig_.plug(c.model(), c.serial, rec);
  const bool dvx = rig_.davis->model().dvxplorer();
  std::vector<io::ImuSample> imu;
  if (std::string(c.name) == "DAVIS240C") imu = read_recording_imu(recording_path().string());
  if (dvx) imu = read_recording_imu(recording_dvx_path().string());
  if (std::string(c.name) == "DAVIS346B") imu = synthetic_imu(rec.front().t_us, rec.back().t_us, 1000.0);
  rig_.davis->set_imu(imu);
  const auto& sent = rig_.davis->imu();
  ASSERT_GT(sent.size(), 400U);            // the recordings' samples all lie within their event span
  EXPECT_GE(sent.size() + 1, imu.size());  // the 240C's last (incomplete) sample ends the file
  collect_imu_ = true;
  DavisSection s;
  s.imu = true;
  start(s);
  const std::size_t n = rec.size();
  ASSERT_TRUE(run_until([&] { return got_.size() >= n && imu_got_.size() >= sent.size(); }, 15.0))
      << got_.size() << " of " << n << " events, " << imu_got_.size() << " of " << sent.size() << " IMU samples, "
      << cam_->last_message();
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(got_[i], rig_.davis->as_sent(rec[i])) << "event " << i;
  EXPECT_EQ(cam_->stream().wire().total_violations(), 0U);
  EXPECT_GE(cam_->stream().wire().imu_samples, sent.size());

  // The ranges the driver wrote (module 3) and so the quantisation of the wire.
  const int accel_scale = 1, gyro_scale = dvx ? 2 : 1;  // ±4 g; ±500 °/s (Bosch code 2, InvenSense 1)
  EXPECT_EQ(rig_.davis->reg(pd::kModImu, pd::imu::kAccelFullScale), static_cast<std::uint32_t>(accel_scale));
  EXPECT_EQ(rig_.davis->reg(pd::kModImu, pd::imu::kGyroFullScale), static_cast<std::uint32_t>(gyro_scale));
  const double g_step = 1.0 / 8192.0, dps_step = dvx ? 1.0 / 65.6 : 1.0 / 65.5;
  const double t_step = dvx ? 1.0 / 512.0 : 1.0 / 340.0;
  double worst_g = 0, worst_dps = 0, worst_c = 0;
  for (std::size_t k = 0; k < sent.size(); ++k) {
    const protocol::WireImuSample& w = imu_got_[k];
    const io::ImuSample want = rig_.davis->as_sent(sent[k]);
    ASSERT_EQ(w.t_us, static_cast<std::int64_t>(want.t_us)) << "IMU sample " << k;
    ASSERT_EQ(w.bosch, dvx);
    ASSERT_EQ(w.accel_scale, accel_scale);
    ASSERT_EQ(w.gyro_scale, gyro_scale);
    for (int a = 0; a < 3; ++a) {
      worst_g = std::max(worst_g, std::abs(w.accel_g(a) - want.accel_g[static_cast<std::size_t>(a)]));
      worst_dps = std::max(worst_dps, std::abs(w.gyro_dps(a) - want.gyro_dps[static_cast<std::size_t>(a)]));
    }
    if (std::isfinite(want.temperature_c))
      worst_c = std::max(worst_c, std::abs(w.temperature_c() - want.temperature_c));
  }
  // Half a count, and the recording's float precision.
  EXPECT_LE(worst_g, g_step / 2 + 1e-6);
  EXPECT_LE(worst_dps, dps_step / 2 + 1e-4);
  EXPECT_LE(worst_c, t_step / 2 + 1e-4);
  std::printf("[ %s ] %zu IMU samples, worst |error| %.2e g, %.2e deg/s, %.2e C (half a count: %.2e, %.2e, %.2e)\n",
              c.name, sent.size(), worst_g, worst_dps, worst_c, g_step / 2, dps_step / 2, t_step / 2);
  cam_->stop();
  EXPECT_EQ(rig_.davis->reg(pd::kModImu, pd::imu::kRunAccelerometer), 0U);  // "all off" stops the IMU
}

INSTANTIATE_TEST_SUITE_P(Models, DavisUsbImu, ::testing::ValuesIn(kCameras),
                         [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace horizon::test
