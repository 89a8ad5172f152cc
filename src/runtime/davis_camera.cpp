// src/runtime/davis_camera.cpp — the DAVIS camera's lifecycle: open, configure, stream, lose, recover.
//
// Hardware calls go through DavisPort (davis_camera_usb.cpp is the libusb one), transfers
// through DavisStream, and the requests, sequence and state table are davis_protocol's, so
// everything here runs unchanged against the tests' fake port.
#include "horizon/runtime/davis_camera.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <chrono>

namespace horizon::runtime {
namespace {
namespace pd = protocol::davis;

// Why a control completion failed ("" when it succeeded with at least `need_in` bytes of IN data).
std::string control_failure(DavisTransferStatus s, std::size_t in_size, std::size_t need_in) {
  if (s != DavisTransferStatus::kCompleted) return std::string(to_string(s));
  if (in_size < need_in) return fmt::format("short read: {} of {} bytes", in_size, need_in);
  return {};
}
}  // namespace

DavisCamera::DavisCamera(boost::asio::io_context& io, const DavisSection& section, TraceRing& trace)
    : DavisCamera(io, section, trace, make_libusb_davis_port(io)) {}

DavisCamera::DavisCamera(boost::asio::io_context& io, const DavisSection& section, TraceRing& trace,
                         std::unique_ptr<DavisPort> port)
    : io_(io),
      section_(section),
      port_(std::move(port)),
      stream_(trace, static_cast<std::size_t>(std::max(section.transfer_bytes, 512))),
      step_timer_(io),
      rescan_timer_(io),
      stats_timer_(io) {}

DavisCamera::~DavisCamera() { stop(); }

CameraCounters DavisCamera::counters() const noexcept {
  CameraCounters c = stream_.counters();
  c.device_drops = earlier_drops_ + stats_.mux_dvs_dropped + stats_.dvs_events_dropped;
  c.disconnects = disconnects_;
  return c;
}

std::optional<CameraDescription> DavisCamera::device_description() const {
  CameraDescription d;
  d.model = davis_model_name(info_);
  d.serial = info_.serial;
  d.width = info_.width;
  d.height = info_.height;
  d.config = config_pairs();
  return d;
}

std::optional<events::SensorGeometry> DavisCamera::geometry() const {
  if (info_.width == 0 || info_.height == 0) return std::nullopt;
  return events::SensorGeometry{info_.width, info_.height};
}

std::string DavisCamera::device_name() const {
  return fmt::format("{}{} ({} {:04x}:{:04x} at bus {} address {})", davis_model_name(info_),
                     info_.serial.empty() ? std::string() : fmt::format(" serial {}", info_.serial),
                     davis_usb_chip(info_.pid), pd::kVid, info_.pid, info_.bus, info_.address);
}

void DavisCamera::on_event(DavisEvent e) { state_ = davis_next_state(state_, e); }

void DavisCamera::report(bool connected, const std::string& message) {
  last_message_ = message;
  // Only changes are reported: a camera that stays missing is logged once, not every rescan.
  if (reported_ && connected == reported_connected_ && message == reported_message_) return;
  reported_ = true;
  reported_connected_ = connected;
  reported_message_ = message;
  if (on_state_) on_state_(connected, message);
}

// ---- start, stop, find ------------------------------------------------------------------

void DavisCamera::start(PacketHandler on_packet, StateHandler on_state) {
  if (running_) return;
  running_ = true;
  on_state_ = std::move(on_state);
  stream_.set_packet_handler(std::move(on_packet));
  on_event(DavisEvent::kStart);
  hotplug_ = port_->watch_arrivals([this] {
    if (running_ && (state_ == DavisState::kMissing || state_ == DavisState::kWaiting)) scan();
  });
  scan();
}

void DavisCamera::stop() {
  if (!running_) return;
  running_ = false;
  ++epoch_;
  step_timer_.cancel();
  rescan_timer_.cancel();
  stats_timer_.cancel();
  port_->shutdown(davis_stop_request(info_.pid));  // no-op when nothing is open
  on_event(DavisEvent::kStop);
}

void DavisCamera::arm_rescan() {
  if (!running_) return;
  rescan_timer_.expires_after(std::chrono::nanoseconds(static_cast<std::int64_t>(section_.reconnect_period_s * 1e9)));
  rescan_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && running_ && (state_ == DavisState::kMissing || state_ == DavisState::kWaiting)) scan();
  });
}

void DavisCamera::scan() {
  if (!running_) return;
  rescan_timer_.cancel();
  DavisPort::OpenResult r = port_->open(section_.serial);
  if (r.kind == DavisPort::OpenResult::Kind::kNotFound) {
    gone_ = true;
    on_event(DavisEvent::kNotFound);
    report(false, davis_missing_message(section_.serial, hotplug_, section_.reconnect_period_s));
    if (!hotplug_) arm_rescan();
    return;
  }
  if (r.kind == DavisPort::OpenResult::Kind::kFailed) {
    // Present but not usable (permissions, busy...): retry on the timer even with hotplug.
    gone_ = false;
    on_event(DavisEvent::kNotFound);
    report(false, r.message + fmt::format("; retrying every {:g} s", section_.reconnect_period_s));
    arm_rescan();
    return;
  }
  info_ = r.info;
  on_event(DavisEvent::kFound);
  probe_requests_ = davis_probe_requests(info_.pid);
  probe_values_.assign(probe_requests_.size(), 0);
  probe(0);
}

// ---- probe, configure, stream ---------------------------------------------------------

void DavisCamera::probe(std::size_t index) {
  if (index == probe_requests_.size()) {
    configure();
    return;
  }
  const std::uint64_t epoch = epoch_;
  const davis::ControlRequest& rq = probe_requests_[index];
  const std::uint16_t module = rq.value, param = rq.index;
  port_->control(rq, [this, epoch, index, module, param](DavisTransferStatus s, std::span<const std::uint8_t> in) {
    if (epoch == epoch_) {
      if (const std::string why = control_failure(s, in.size(), pd::kValueBytes); !why.empty()) {
        fail(fmt::format("{}: reading parameter ({}, {}) failed ({})", device_name(), module, param, why),
             s == DavisTransferStatus::kNoDevice);
      } else {
        probe_values_[index] = pd::be32(in.data());
        probe(index + 1);
      }
    }
    check_drained();
  });
}

void DavisCamera::configure() {
  davis_apply_probe(info_, probe_values_);
  if (std::string why = davis_check_device(info_); !why.empty()) {
    fail(fmt::format("{}: {}", device_name(), why), false);
    return;
  }
  stream_.reset(info_.width, info_.height, davis_wire_format(info_));
  steps_ = davis_start_steps(section_, info_);
  run_step(0);
}

void DavisCamera::run_step(std::size_t index) {
  if (index == steps_.size()) {
    on_streaming();
    return;
  }
  const DavisStep& st = steps_[index];
  const std::uint64_t epoch = epoch_;
  switch (st.kind) {
    case DavisStep::Kind::kControl:
      port_->control(st.request, [this, epoch, index](DavisTransferStatus s, std::span<const std::uint8_t>) {
        if (epoch == epoch_) {
          const std::string why = control_failure(s, 0, 0);
          if (!why.empty()) {
            fail(fmt::format("{}: configuration step '{}' failed ({})", device_name(), steps_[index].what, why),
                 s == DavisTransferStatus::kNoDevice);
          } else {
            run_step(index + 1);
          }
        }
        check_drained();
      });
      return;
    case DavisStep::Kind::kDelay:
      step_timer_.expires_after(std::chrono::milliseconds(st.delay_ms));
      step_timer_.async_wait([this, epoch, index](const boost::system::error_code& ec) {
        if (!ec && epoch == epoch_) run_step(index + 1);
      });
      return;
    case DavisStep::Kind::kStartTransfers: start_transfers(index); return;
  }
}

void DavisCamera::start_transfers(std::size_t index) {
  const std::string err = port_->start_transfers(
      static_cast<std::size_t>(section_.transfers), static_cast<std::size_t>(section_.transfer_bytes),
      [this](std::size_t slot, DavisTransferStatus s, std::span<const std::byte> b, std::int64_t t) {
        on_transfer(slot, s, b, t);
      });
  if (!err.empty()) {
    fail(fmt::format("{}: {}", device_name(), err), false);
    return;
  }
  run_step(index + 1);
}

void DavisCamera::on_streaming() {
  on_event(DavisEvent::kConfigured);
  gone_ = false;
  report(true,
         fmt::format("{} streaming: firmware {}, logic {}.{}, {}x{}, {} × {} B transfers, early-packet {} × 125 µs{}{}",
                     device_name(), info_.firmware_version, info_.logic_version, info_.logic_patch, info_.width,
                     info_.height, section_.transfers, section_.transfer_bytes, section_.early_packet_slices,
                     section_.aps ? ", APS on" : "", section_.imu ? ", IMU on" : ""));
  arm_stats();
}

void DavisCamera::on_transfer(std::size_t slot, DavisTransferStatus status, std::span<const std::byte> bytes,
                              std::int64_t arrival_ns) {
  const DavisStream::Verdict v = stream_.on_transfer(status, bytes, arrival_ns);
  const bool live = running_ && (state_ == DavisState::kOpening || state_ == DavisState::kStreaming);
  if (live && v == DavisStream::Verdict::kResubmit) {
    if (!port_->resubmit(slot))
      fail(fmt::format("{}: resubmitting a bulk transfer failed (unplugged?)", device_name()), true);
  } else if (live && v == DavisStream::Verdict::kLost) {
    fail(fmt::format("{}: USB transfer on 0x82 {}", device_name(), to_string(status)),
         status == DavisTransferStatus::kNoDevice);
  }
  check_drained();
}

// ---- drop statistics ------------------------------------------------------------------

void DavisCamera::arm_stats() {
  if (!info_.mux_has_statistics && !info_.dvs_has_statistics) return;
  const std::uint64_t epoch = epoch_;
  stats_timer_.expires_after(std::chrono::seconds(1));
  stats_timer_.async_wait([this, epoch](const boost::system::error_code& ec) {
    if (!ec && epoch == epoch_ && state_ == DavisState::kStreaming) read_stats(0);
  });
}

void DavisCamera::read_stats(std::size_t index) {
  // protocol::davis::kStatisticsParams: MUX DVS dropped (high, low), DVS events dropped (high, low).
  const auto wanted = [this](std::size_t i) { return i < 2 ? info_.mux_has_statistics : info_.dvs_has_statistics; };
  while (index < pd::kStatisticsParams.size() && !wanted(index)) ++index;
  if (index == pd::kStatisticsParams.size()) {
    if (info_.mux_has_statistics) stats_.mux_dvs_dropped = pd::join_u64(stats_words_[0], stats_words_[1]);
    if (info_.dvs_has_statistics) stats_.dvs_events_dropped = pd::join_u64(stats_words_[2], stats_words_[3]);
    ++stats_.reads;
    arm_stats();
    return;
  }
  const std::uint64_t epoch = epoch_;
  const davis::ParamAddress a = pd::kStatisticsParams[index];
  port_->control(davis::config_read(a.module, a.param),
                 [this, epoch, index](DavisTransferStatus s, std::span<const std::uint8_t> in) {
                   if (epoch == epoch_ && state_ == DavisState::kStreaming) {
                     if (const std::string why = control_failure(s, in.size(), pd::kValueBytes); !why.empty()) {
                       fail(fmt::format("{}: reading the drop statistics failed ({})", device_name(), why),
                            s == DavisTransferStatus::kNoDevice);
                     } else {
                       stats_words_[index] = pd::be32(in.data());
                       read_stats(index + 1);
                     }
                   }
                   check_drained();
                 });
}

// ---- loss and recovery ----------------------------------------------------------------

void DavisCamera::fail(const std::string& message, bool device_gone) {
  if (state_ != DavisState::kOpening && state_ != DavisState::kStreaming) return;
  if (state_ == DavisState::kStreaming) ++disconnects_;
  gone_ = device_gone;
  ++epoch_;
  step_timer_.cancel();
  stats_timer_.cancel();
  earlier_drops_ += stats_.mux_dvs_dropped + stats_.dvs_events_dropped;
  stats_ = DavisDeviceStats{};
  on_event(DavisEvent::kFailure);
  report(false, message + (device_gone ? " — cancelling transfers; waiting for the camera to come back"
                                       : " — releasing the camera; retrying"));
  port_->cancel_all();
  check_drained();
}

void DavisCamera::check_drained() {
  if (state_ != DavisState::kLost || port_->in_flight() != 0) return;
  // Close outside the USB stack's event handling (we may be inside a completion callback).
  const std::uint64_t epoch = epoch_;
  on_event(DavisEvent::kDrained);
  boost::asio::post(io_, [this, epoch, alive = std::weak_ptr<int>(alive_)] {
    if (!alive.expired() && epoch == epoch_ && running_) finish_loss();
  });
}

void DavisCamera::finish_loss() {
  port_->close();
  if (!gone_ || !hotplug_)
    arm_rescan();
  else if (hotplug_)
    scan();  // it may already be back (replugged before the drain finished)
}

}  // namespace horizon::runtime
