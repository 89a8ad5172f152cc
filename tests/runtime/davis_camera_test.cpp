// tests/runtime/davis_camera_test.cpp — the DAVIS240C driver without a camera.
//
// The real libusb path runs with zero devices attached (missing-camera state and
// message, clean stop). The pure pieces (state table, start sequence, probe parsing) are
// called directly; the lifecycle is driven through a fake DavisPort: the configuration
// sequence the camera sends, bulk transfers carrying encoded wire bytes, drop statistics,
// error completions, unplug and replug. DavisStream has its own file (davis_stream_test.cpp);
// the libusb port against an emulated camera is davis_usb_umockdev_test.cpp.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <boost/asio/post.hpp>
#include <map>
#include <random>

#include "davis_test_events.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/daemon.hpp"
#include "horizon/runtime/davis_camera.hpp"
#include "horizon/runtime/reactor.hpp"
#include "horizon/runtime/usb_context.hpp"

namespace horizon::runtime {
namespace {

using davis::ControlRequest;
namespace pd = protocol::davis;

struct StateLog {
  std::vector<std::pair<bool, std::string>> calls;
  CameraSource::StateHandler handler() {
    return [this](bool up, const std::string& m) { calls.emplace_back(up, m); };
  }
};

// ---- the real libusb path (this machine has no DAVIS) --------------------------------

TEST(DavisCamera, real_libusb_without_a_camera_reports_missing_names_vid_pid_and_stops_cleanly) {
  Reactor r;
  TraceRing trace(1024);
  DavisSection s;
  s.serial = "02460045";
  StateLog log;
  {
    DavisCamera cam(r.io(), s, trace);
    cam.start([](const events::EventPacket&) {}, log.handler());
    r.run_for_ns(20'000'000);
    EXPECT_FALSE(cam.connected());
    EXPECT_EQ(cam.state(), DavisState::kMissing);
    ASSERT_EQ(log.calls.size(), 1U);  // reported once, not on every rescan
    EXPECT_FALSE(log.calls[0].first);
    const std::string& m = log.calls[0].second;
    EXPECT_NE(m.find("152a:841b"), std::string::npos) << m;
    EXPECT_NE(m.find("152a:841a"), std::string::npos) << m;
    EXPECT_NE(m.find("0x152A"), std::string::npos) << m;
    EXPECT_NE(m.find("\"02460045\""), std::string::npos) << m;
    EXPECT_NE(m.find(cam.hotplug() ? "hotplug" : "rescanning every 1 s"), std::string::npos) << m;
    cam.stop();
    EXPECT_EQ(cam.state(), DavisState::kStopped);
    EXPECT_EQ(cam.counters().packets, 0U);
  }
  r.run_for_ns(5'000'000);  // nothing left behind that touches the destroyed camera
}

TEST(DavisCamera, daemon_with_davis_camera_and_no_device_waits_then_stops_with_exit_0) {
  DaemonConfig c = parse_config("", "");
  c.camera = CameraKind::kDavis;
  c.motors = SinkKind::kNone;
  c.encoder.kind = EncoderKind::kNone;
  c.daemon.duration_s = 0.3;
  c.daemon.status_period_s = 0;
  c.rt.enabled = false;
  validate_config(c);
  Reactor r;
  Daemon d(c, r);
  d.set_status_output(false);
  EXPECT_EQ(d.run(), 0);
  EXPECT_EQ(d.summary().stop_reason, "duration reached");
  EXPECT_EQ(d.summary().packets, 0U);
  EXPECT_EQ(d.summary().armed_commands, 0U);
  EXPECT_EQ(d.camera().kind(), "davis");
  EXPECT_FALSE(d.camera().connected());
}

// ---- pure pieces ---------------------------------------------------------------------

TEST(DavisStateMachine, follows_missing_opening_streaming_lost_waiting) {
  using S = DavisState;
  using E = DavisEvent;
  EXPECT_EQ(davis_next_state(S::kStopped, E::kStart), S::kMissing);
  EXPECT_EQ(davis_next_state(S::kMissing, E::kNotFound), S::kMissing);
  EXPECT_EQ(davis_next_state(S::kMissing, E::kFound), S::kOpening);
  EXPECT_EQ(davis_next_state(S::kOpening, E::kConfigured), S::kStreaming);
  EXPECT_EQ(davis_next_state(S::kOpening, E::kFailure), S::kLost);
  EXPECT_EQ(davis_next_state(S::kStreaming, E::kFailure), S::kLost);
  EXPECT_EQ(davis_next_state(S::kStreaming, E::kFound), S::kStreaming);
  EXPECT_EQ(davis_next_state(S::kLost, E::kFound), S::kLost);  // not before every transfer is back
  EXPECT_EQ(davis_next_state(S::kLost, E::kDrained), S::kWaiting);
  EXPECT_EQ(davis_next_state(S::kWaiting, E::kNotFound), S::kWaiting);
  EXPECT_EQ(davis_next_state(S::kWaiting, E::kFound), S::kOpening);
  for (S s : {S::kMissing, S::kOpening, S::kStreaming, S::kLost, S::kWaiting})
    EXPECT_EQ(davis_next_state(s, E::kStop), S::kStopped) << to_string(s);
  EXPECT_EQ(davis_next_state(S::kStopped, E::kFound), S::kStopped);
}

DavisDeviceInfo good_info() {
  DavisDeviceInfo d;
  d.pid = pd::kPidFx2;
  d.serial = "02460045";
  d.firmware_version = 4;
  d.logic_version = 18;
  d.logic_patch = 1;
  d.chip_id = 2;
  d.usb_clock_mhz = 30;
  d.clock_deviation_x1000 = 1000;
  d.mux_has_statistics = true;
  d.dvs_has_statistics = true;
  d.dvs_has_ba_filter = true;
  return d;
}

bool has_write(const ControlRequest& r, std::uint8_t module, std::uint8_t param, std::uint32_t value) {
  if (r.request == pd::kRequestConfig)
    return r.value == module && r.index == param && r.data.size() == 4 && pd::be32(r.data.data()) == value;
  for (std::size_t i = 0; i + 6 <= r.data.size(); i += 6)
    if (r.data[i] == module && r.data[i + 1] == param && pd::be32(&r.data[i + 2]) == value) return true;
  return false;
}

std::size_t find_step(const std::vector<DavisStep>& steps, std::uint8_t module, std::uint8_t param,
                      std::uint32_t value) {
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i].kind == DavisStep::Kind::kControl && has_write(steps[i].request, module, param, value)) return i;
  return steps.size();
}

TEST(DavisConfig, start_sequence_follows_libcaer_order_with_the_configured_early_packet_delay) {
  DavisSection s;
  s.early_packet_slices = 4;
  const auto steps = davis_start_steps(s, good_info());
  ASSERT_GT(steps.size(), 8U);
  // Biases first (0xC2 with DiffBn = N(4,39)), all 22 + chip config in one request.
  EXPECT_EQ(steps[0].request.request, pd::kRequestConfigMultiple);
  EXPECT_TRUE(has_write(steps[0].request, pd::kModBias, 0, pd::coarse_fine_bias(4, 39, true)));
  EXPECT_TRUE(has_write(steps[0].request, pd::kModBias, 21, pd::shifted_source_bias(1, 33)));
  // Early packet: 4 slices × 125 µs × 30 MHz = 15000 USB-clock cycles.
  const std::size_t ep = find_step(steps, pd::kModUsb, 1, 15000);
  const std::size_t off = find_step(steps, pd::kModDvs, 3, 0);
  const std::size_t chip = find_step(steps, pd::kModMux, 3, 1);
  const std::size_t mux = find_step(steps, pd::kModMux, 0, 1);
  const std::size_t dvs = find_step(steps, pd::kModDvs, 3, 1);
  std::size_t submit = steps.size();
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i].kind == DavisStep::Kind::kStartTransfers) submit = i;
  ASSERT_LT(dvs, steps.size());
  EXPECT_LT(0U, ep);
  EXPECT_LT(ep, off);
  EXPECT_LT(off, submit);
  EXPECT_EQ(steps[submit - 1].kind, DavisStep::Kind::kDelay);
  EXPECT_EQ(steps[submit - 1].delay_ms, 10);
  EXPECT_LT(submit, chip);
  EXPECT_EQ(steps[chip + 1].delay_ms, 200);
  EXPECT_LT(chip, mux);
  EXPECT_EQ(steps[mux + 1].delay_ms, 50);
  EXPECT_EQ(dvs, steps.size() - 1);
  // APS and IMU stay off unless asked.
  EXPECT_EQ(find_step(steps, pd::kModAps, 4, 1), steps.size());
  EXPECT_EQ(find_step(steps, pd::kModImu, 2, 1), steps.size());
  EXPECT_LT(find_step(steps, pd::kModDvs, 31, 1), steps.size());  // BA filter (device has it)

  s.aps = true;
  s.imu = true;
  s.early_packet_slices = 1;
  DavisDeviceInfo fx3 = good_info();
  fx3.usb_clock_mhz = 80;
  fx3.clock_deviation_x1000 = 1008;
  fx3.dvs_has_ba_filter = false;
  const auto steps2 = davis_start_steps(s, fx3);
  EXPECT_LT(find_step(steps2, pd::kModUsb, 1, 10080), steps2.size());  // round(125 × 80 × 1.008)
  EXPECT_EQ(find_step(steps2, pd::kModAps, 4, 1), steps2.size() - 1);
  EXPECT_EQ(find_step(steps2, pd::kModImu, 3, 1), steps2.size() - 1);
  EXPECT_LT(find_step(steps2, pd::kModImu, 7, 1), steps2.size());  // ±4 g config
  EXPECT_EQ(find_step(steps2, pd::kModDvs, 31, 1), steps2.size());
}

TEST(DavisConfig, probe_values_versions_and_statistics_words) {
  DavisDeviceInfo d;
  d.pid = pd::kPidFx2;
  d.firmware_version = 4;
  std::vector<std::uint32_t> v{18, 1, 2, 1, 90, 30, 30, 1000, 180, 240, 0x4, 1, 0, 1};
  ASSERT_EQ(v.size(), davis_probe_params().size());
  davis_apply_probe(d, v);
  EXPECT_EQ(d.width, 240);  // invertXY swaps columns and rows
  EXPECT_EQ(d.height, 180);
  EXPECT_TRUE(d.mux_has_statistics);
  EXPECT_FALSE(d.dvs_has_statistics);
  EXPECT_EQ(davis_check_device(d), "");
  d.logic_version = 17;
  EXPECT_NE(davis_check_device(d).find("logic version 17"), std::string::npos);
  d.logic_version = 18;
  d.chip_id = 6;  // DAVIS640: not supported
  EXPECT_NE(davis_check_device(d).find("chip id 6 is not supported"), std::string::npos);
  d.chip_id = 5;  // DAVIS346B: supported, with its own tables
  EXPECT_EQ(davis_check_device(d), "");
  EXPECT_STREQ(davis_model(d).name, "DAVIS346B");
  d.chip_id = 2;
  EXPECT_STREQ(davis_model(d).name, "DAVIS240C");
  d.usb_clock_mhz = 0;
  EXPECT_NE(davis_check_device(d).find("USB clock"), std::string::npos);
  EXPECT_EQ(pd::join_u64(0x1, 0x2), 0x100000002ULL);
  EXPECT_EQ(pd::join_u64(0, 0xFFFFFFFFU), 0xFFFFFFFFULL);
  const auto pairs = davis_config_pairs(DavisSection{}, good_info());
  bool diff = false, ep = false;
  for (const auto& [k, val] : pairs) {
    if (k == "bias.DiffBn") diff = val == fmt::format("0x{:04X}", pd::coarse_fine_bias(4, 39, true));
    if (k == "early_packet_cycles") ep = val == "3750";
  }
  EXPECT_TRUE(diff);
  EXPECT_TRUE(ep);
}

// ---- DavisCamera over a fake port ----------------------------------------------------

struct FakeDevice {
  bool present = true;
  bool hotplug = true;
  DavisDeviceInfo usb;  // what open() reports
  std::map<std::pair<int, int>, std::uint32_t> regs;
  std::vector<ControlRequest> sent;  // OUT requests in order
  std::vector<std::pair<int, int>> reads;
  std::size_t count = 0, bytes = 0;
  DavisPort::TransferHandler handler;
  std::vector<bool> pending;
  std::size_t controls = 0;
  std::function<void()> arrival;
  int opens = 0, closes = 0, shutdowns = 0, starts = 0;
  bool open_now = false;

  FakeDevice() {
    usb.pid = pd::kPidFx2;
    usb.serial = "02460045";
    usb.firmware_version = 4;
    usb.bus = 3;
    usb.address = 7;
    regs = {{{6, 0}, 18}, {{6, 7}, 1},    {{6, 1}, 2},   {{6, 2}, 1},   {{6, 3}, 90}, {{6, 4}, 30},
            {{6, 5}, 30}, {{6, 6}, 1000}, {{1, 0}, 240}, {{1, 1}, 180}, {{1, 2}, 0},  {{0, 80}, 1},
            {{1, 80}, 1}, {{1, 30}, 1},   {{0, 83}, 0},  {{0, 84}, 7},  {{1, 85}, 1}, {{1, 86}, 2}};
  }
  std::size_t in_flight() const {
    return controls + static_cast<std::size_t>(std::count(pending.begin(), pending.end(), true));
  }
  // Completes one bulk transfer as libusb would.
  void complete(std::size_t slot, DavisTransferStatus s, std::span<const std::byte> b, std::int64_t arrival_ns) {
    ASSERT_TRUE(pending.at(slot));
    pending[slot] = false;
    handler(slot, s, b, arrival_ns);
  }
};

class FakePort final : public DavisPort {
 public:
  FakePort(boost::asio::io_context& io, FakeDevice& d) : io_(io), d_(d) {}
  OpenResult open(const std::string& serial) override {
    ++d_.opens;
    OpenResult r;
    if (!d_.present || (!serial.empty() && serial != d_.usb.serial)) return r;
    r.kind = OpenResult::Kind::kOpened;
    r.info = d_.usb;
    d_.open_now = true;
    return r;
  }
  void control(const ControlRequest& req, ControlHandler done) override {
    ++d_.controls;
    const bool in = (req.request_type & 0x80) != 0;
    if (!in)
      d_.sent.push_back(req);
    else
      d_.reads.emplace_back(req.value, req.index);
    std::uint32_t v = 0;
    if (in) {
      auto it = d_.regs.find({req.value, req.index});
      v = it == d_.regs.end() ? 0 : it->second;
    }
    const DavisTransferStatus st = d_.present ? DavisTransferStatus::kCompleted : DavisTransferStatus::kNoDevice;
    boost::asio::post(io_, [this, v, in, st, done = std::move(done)] {
      --d_.controls;
      std::uint8_t be[4] = {};
      pd::put_be32(v, be);
      const bool ok = st == DavisTransferStatus::kCompleted;
      done(st, in && ok ? std::span<const std::uint8_t>(be, 4) : std::span<const std::uint8_t>());
    });
  }
  std::string start_transfers(std::size_t count, std::size_t bytes, TransferHandler h) override {
    ++d_.starts;
    d_.count = count;
    d_.bytes = bytes;
    d_.handler = std::move(h);
    d_.pending.assign(count, true);
    return {};
  }
  bool resubmit(std::size_t slot) override {
    if (!d_.present) return false;
    d_.pending.at(slot) = true;
    return true;
  }
  void cancel_all() override {
    for (std::size_t i = 0; i < d_.pending.size(); ++i)
      if (d_.pending[i])
        boost::asio::post(io_, [this, i] {
          if (d_.pending[i]) d_.complete(i, DavisTransferStatus::kCancelled, {}, 0);
        });
  }
  std::size_t in_flight() const override { return d_.in_flight(); }
  void close() override {
    EXPECT_EQ(d_.in_flight(), 0U);
    ++d_.closes;
    d_.open_now = false;
  }
  void shutdown(const ControlRequest& req) override {
    ++d_.shutdowns;
    if (!d_.open_now) return;
    d_.sent.push_back(req);
    d_.pending.assign(d_.pending.size(), false);
    d_.open_now = false;
  }
  bool watch_arrivals(std::function<void()> on_arrival) override {
    d_.arrival = std::move(on_arrival);
    return d_.hotplug;
  }

 private:
  boost::asio::io_context& io_;
  FakeDevice& d_;
};

struct Rig {
  Reactor r;
  TraceRing trace{4096};
  FakeDevice dev;
  StateLog log;
  std::vector<events::Event> got;
  std::vector<events::EventPacket> packets;
  std::unique_ptr<DavisCamera> cam;
  DavisSection section;

  void start() {
    cam = std::make_unique<DavisCamera>(r.io(), section, trace, std::make_unique<FakePort>(r.io(), dev));
    cam->start(
        [this](const events::EventPacket& p) {
          got.insert(got.end(), p.events.begin(), p.events.end());
          packets.push_back(events::EventPacket{{}, p.arrival_ns, p.id});
        },
        log.handler());
  }
  // Runs the loop until `pred` or ~2 s of loop time.
  template <class P>
  bool run_until(P pred) {
    for (int i = 0; i < 400 && !pred(); ++i) r.run_for_ns(5'000'000);
    return pred();
  }
};

TEST(DavisCamera, fake_device_is_configured_in_order_then_streams_decoded_packets) {
  Rig g;
  g.section.transfers = 6;
  g.section.transfer_bytes = 2048;
  g.section.early_packet_slices = 2;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); })) << to_string(g.cam->state());
  // Probe reads first, in davis_probe_params() order.
  ASSERT_GE(g.dev.reads.size(), davis_probe_params().size());
  for (std::size_t i = 0; i < davis_probe_params().size(); ++i)
    EXPECT_EQ(g.dev.reads[i], std::make_pair(int{davis_probe_params()[i].module}, int{davis_probe_params()[i].param}));
  // Then exactly the requests of the start sequence, in order.
  DavisDeviceInfo expect = g.dev.usb;
  std::vector<std::uint32_t> v;
  for (const davis::ParamAddress a : davis_probe_params()) v.push_back(g.dev.regs[{a.module, a.param}]);
  davis_apply_probe(expect, v);
  std::vector<ControlRequest> want;
  for (const DavisStep& s : davis_start_steps(g.section, expect))
    if (s.kind == DavisStep::Kind::kControl) want.push_back(s.request);
  ASSERT_EQ(g.dev.sent.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(g.dev.sent[i].request, want[i].request) << i;
    EXPECT_EQ(g.dev.sent[i].data, want[i].data) << i;
  }
  EXPECT_TRUE(has_write(g.dev.sent.back(), pd::kModDvs, 3, 1));
  EXPECT_EQ(g.dev.count, 6U);
  EXPECT_EQ(g.dev.bytes, 2048U);
  ASSERT_EQ(g.log.calls.size(), 1U);
  EXPECT_TRUE(g.log.calls[0].first);
  EXPECT_NE(g.log.calls[0].second.find("serial 02460045"), std::string::npos) << g.log.calls[0].second;

  const auto ev = make_events(2000, 11);
  const auto wire = encode(ev);
  std::size_t off = 0, slot = 0;
  std::int64_t arrival = 5'000'000'000;
  while (off < wire.size()) {
    const std::size_t n = std::min<std::size_t>(2048, wire.size() - off);
    g.dev.complete(slot, DavisTransferStatus::kCompleted, std::span<const std::byte>(wire.data() + off, n), arrival);
    EXPECT_TRUE(g.dev.pending[slot]) << "resubmitted from the completion";
    off += n;
    arrival += 1'000'000;
    slot = (slot + 1) % 6;
  }
  ASSERT_EQ(g.got.size(), ev.size());
  EXPECT_TRUE(std::equal(g.got.begin(), g.got.end(), ev.begin()));
  for (std::size_t i = 0; i < g.packets.size(); ++i)
    EXPECT_EQ(g.packets[i].arrival_ns, 5'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000);
  EXPECT_EQ(g.cam->counters().events, ev.size());
  EXPECT_EQ(g.cam->counters().bytes, wire.size());
  EXPECT_EQ(g.cam->counters().decode_violations, 0U);
  g.cam->stop();
  EXPECT_EQ(g.dev.shutdowns, 1);
  EXPECT_TRUE(has_write(g.dev.sent.back(), pd::kModDvs, 3, 0));  // all off at stop
}

TEST(DavisCamera, the_daemon_reaches_shedding_and_the_device_description_through_camera_source) {
  Rig g;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); }));
  CameraSource& source = *g.cam;  // what the daemon and `horizon record` hold
  ShedConfig off;
  off.enabled = false;
  off.stale_ns = 7'000'000;
  source.set_shedding(off);
  EXPECT_FALSE(g.cam->stream().shedding().enabled);
  EXPECT_EQ(g.cam->stream().shedding().stale_ns, 7'000'000);
  const std::optional<CameraDescription> d = source.device_description();
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->model, "DAVIS240C");
  EXPECT_EQ(d->serial, "02460045");
  EXPECT_EQ(d->width, 240);
  EXPECT_EQ(d->height, 180);
  EXPECT_EQ(d->config, g.cam->config_pairs());
}

TEST(DavisCamera, reads_the_device_drop_statistics_while_streaming) {
  Rig g;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); }));
  ASSERT_TRUE(g.run_until([&] { return g.cam->device_stats().reads >= 1; }));
  EXPECT_EQ(g.cam->device_stats().mux_dvs_dropped, 7U);
  EXPECT_EQ(g.cam->device_stats().dvs_events_dropped, (std::uint64_t{1} << 32) + 2);
  EXPECT_EQ(g.cam->counters().device_drops, 7U + (std::uint64_t{1} << 32) + 2);
}

TEST(DavisCamera, error_completion_reports_disconnected_drains_and_resumes_on_replug) {
  Rig g;
  g.section.transfers = 4;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); }));
  const auto wire = encode(make_events(100, 5));
  g.dev.complete(0, DavisTransferStatus::kCompleted, wire, 10);
  const std::uint64_t id_before = g.packets.back().id;
  // Unplug: one transfer fails with NO_DEVICE, the others come back cancelled.
  g.dev.present = false;
  g.dev.complete(1, DavisTransferStatus::kNoDevice, {}, 20);
  EXPECT_FALSE(g.cam->connected());
  EXPECT_EQ(g.cam->state(), DavisState::kLost);
  ASSERT_EQ(g.log.calls.size(), 2U);
  EXPECT_FALSE(g.log.calls[1].first);
  EXPECT_NE(g.log.calls[1].second.find("device gone"), std::string::npos) << g.log.calls[1].second;
  EXPECT_NE(g.log.calls[1].second.find("02460045"), std::string::npos) << g.log.calls[1].second;
  ASSERT_TRUE(g.run_until([&] { return g.dev.closes == 1; }));
  EXPECT_EQ(g.dev.in_flight(), 0U);
  EXPECT_EQ(g.cam->state(), DavisState::kWaiting);
  EXPECT_EQ(g.cam->counters().disconnects, 1U);
  EXPECT_NE(g.log.calls.back().second.find("152a:841b"), std::string::npos) << "rescanned once: missing";
  // Replug: hotplug arrival → open, configure, stream again; packet ids keep increasing.
  g.dev.present = true;
  const int starts = g.dev.starts;
  g.dev.arrival();
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); }));
  EXPECT_EQ(g.dev.starts, starts + 1);
  EXPECT_TRUE(g.log.calls.back().first);
  g.dev.complete(2, DavisTransferStatus::kCompleted, encode(make_events(50, 6)), 30);
  EXPECT_GT(g.packets.back().id, id_before);
  EXPECT_EQ(g.packets.back().arrival_ns, 30);
}

TEST(DavisCamera, rejected_device_is_released_and_retried_on_the_timer_without_repeating_the_log) {
  Rig g;
  g.dev.regs[{6, 0}] = 17;  // logic version this driver does not support
  g.section.reconnect_period_s = 0.05;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.dev.opens >= 3; }));
  EXPECT_FALSE(g.cam->connected());
  EXPECT_EQ(g.dev.starts, 0);  // no bulk transfers on a rejected device
  EXPECT_GE(g.dev.closes, 2);
  ASSERT_EQ(g.log.calls.size(), 1U);
  EXPECT_NE(g.log.calls[0].second.find("logic version 17"), std::string::npos) << g.log.calls[0].second;
}

TEST(DavisCamera, without_hotplug_a_missing_camera_is_found_by_the_rescan_timer) {
  Rig g;
  g.dev.hotplug = false;
  g.dev.present = false;
  g.section.reconnect_period_s = 0.05;
  g.start();
  ASSERT_TRUE(g.run_until([&] { return g.dev.opens >= 2; }));
  ASSERT_EQ(g.log.calls.size(), 1U);
  EXPECT_NE(g.log.calls[0].second.find("rescanning every 0.05 s"), std::string::npos) << g.log.calls[0].second;
  g.dev.present = true;
  ASSERT_TRUE(g.run_until([&] { return g.cam->connected(); }));
  g.cam->stop();
  EXPECT_EQ(g.cam->state(), DavisState::kStopped);
}

}  // namespace
}  // namespace horizon::runtime
