// src/runtime/davis_camera_usb.cpp — the thin libusb half of the DAVIS driver (DavisPort).
//
// Enumerate + open + claim are synchronous (usbfs ioctls, once per connection);
// control requests and bulk transfers are asynchronous and complete inside
// UsbContext::handle_events() on the reactor. Only shutdown() waits (bounded) for
// cancelled transfers, because libusb must not free or close with transfers pending.
// The only file that knows libusb's codes: every result leaves as a DavisTransferStatus.
#include <fmt/format.h>

#include <boost/asio/post.hpp>
#include <cstring>
#include <memory>
#include <vector>

#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/dvxplorer.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/davis_port.hpp"
#include "horizon/runtime/usb_context.hpp"

namespace horizon::runtime {
namespace {

namespace pd = protocol::davis;
constexpr unsigned char kDataEndpoint = pd::kDataEndpoint;
constexpr unsigned kControlTimeoutMs = 1000;
constexpr unsigned kStopTimeoutMs = 200;

DavisTransferStatus map_status(libusb_transfer_status s) noexcept {
  switch (s) {
    case LIBUSB_TRANSFER_COMPLETED: return DavisTransferStatus::kCompleted;
    case LIBUSB_TRANSFER_TIMED_OUT: return DavisTransferStatus::kTimedOut;
    case LIBUSB_TRANSFER_CANCELLED: return DavisTransferStatus::kCancelled;
    case LIBUSB_TRANSFER_STALL: return DavisTransferStatus::kStall;
    case LIBUSB_TRANSFER_NO_DEVICE: return DavisTransferStatus::kNoDevice;
    case LIBUSB_TRANSFER_OVERFLOW: return DavisTransferStatus::kOverflow;
    case LIBUSB_TRANSFER_ERROR: break;
  }
  return DavisTransferStatus::kError;
}

// A transfer that could not be submitted.
DavisTransferStatus map_submit_error(int e) noexcept {
  return e == LIBUSB_ERROR_NO_DEVICE ? DavisTransferStatus::kNoDevice : DavisTransferStatus::kError;
}

class LibusbDavisPort final : public DavisPort {
 public:
  explicit LibusbDavisPort(boost::asio::io_context& io) : io_(io), usb_(io) {}

  ~LibusbDavisPort() override {
    shutdown(davis_stop_request(pid_));
    if (hotplug_registered_) libusb_hotplug_deregister_callback(usb_.get(), hotplug_handle_);
  }

  OpenResult open(const std::string& serial) override {
    OpenResult r;
    if (handle_ != nullptr) {
      r.kind = OpenResult::Kind::kFailed;
      r.message = "internal: DAVIS handle already open";
      return r;
    }
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(usb_.get(), &list);
    std::string failures;
    for (ssize_t i = 0; i < n && handle_ == nullptr; ++i) try_open(list[i], serial, r, failures);
    if (list != nullptr) libusb_free_device_list(list, 1);
    if (handle_ == nullptr && !failures.empty()) {
      r.kind = OpenResult::Kind::kFailed;
      r.message = failures;
    }
    return r;
  }

  void control(const davis::ControlRequest& req, ControlHandler done) override {
    auto* op = new ControlOp;
    op->self = this;
    op->done = std::move(done);
    op->buf.resize(LIBUSB_CONTROL_SETUP_SIZE + req.data.size());
    const auto len = static_cast<std::uint16_t>(req.data.size());
    libusb_fill_control_setup(op->buf.data(), req.request_type, req.request, req.value, req.index, len);
    if ((req.request_type & LIBUSB_ENDPOINT_IN) == 0 && len > 0)
      std::memcpy(op->buf.data() + LIBUSB_CONTROL_SETUP_SIZE, req.data.data(), len);
    op->t = libusb_alloc_transfer(0);
    int rc = LIBUSB_ERROR_NO_MEM;
    if (op->t != nullptr && handle_ != nullptr) {
      libusb_fill_control_transfer(op->t, handle_, op->buf.data(), &LibusbDavisPort::on_control, op, kControlTimeoutMs);
      rc = libusb_submit_transfer(op->t);
    } else if (handle_ == nullptr) {
      rc = LIBUSB_ERROR_NO_DEVICE;
    }
    if (rc == 0) {
      controls_.push_back(op);
      return;
    }
    // Report the failure from the loop, never re-entrantly from inside control().
    const DavisTransferStatus status = map_submit_error(rc);
    boost::asio::post(io_, [op, status, alive = std::weak_ptr<int>(alive_)] {
      if (!alive.expired() && op->done) op->done(status, {});
      if (op->t != nullptr) libusb_free_transfer(op->t);
      delete op;
    });
  }

  std::string start_transfers(std::size_t count, std::size_t bytes, TransferHandler handler) override {
    if (handle_ == nullptr) return "not open";
    handler_ = std::move(handler);
    if (const int e = libusb_clear_halt(handle_, kDataEndpoint); e != 0)
      return fmt::format("clear halt on endpoint 0x82 failed ({})", libusb_error_name(e));
    free_transfers();
    buffers_.assign(count, std::vector<unsigned char>(bytes));
    for (std::size_t i = 0; i < count; ++i) {
      libusb_transfer* t = libusb_alloc_transfer(0);
      if (t == nullptr) return "libusb_alloc_transfer failed";
      slots_.push_back(Slot{this, i, t, false});
    }
    for (std::size_t i = 0; i < count; ++i) {
      Slot& s = slots_[i];
      libusb_fill_bulk_transfer(s.t, handle_, kDataEndpoint, buffers_[i].data(), static_cast<int>(bytes),
                                &LibusbDavisPort::on_bulk, &s, 0);
      if (!resubmit(i))
        return fmt::format("submitting bulk transfer {} of {} on 0x82 failed ({})", i + 1, count, last_error_);
    }
    return {};
  }

  bool resubmit(std::size_t slot) override {
    if (slot >= slots_.size() || handle_ == nullptr) return false;
    Slot& s = slots_[slot];
    const int e = libusb_submit_transfer(s.t);
    if (e != 0) {
      last_error_ = libusb_error_name(e);
      return false;
    }
    s.pending = true;
    ++bulk_in_flight_;
    return true;
  }

  void cancel_all() override {
    for (Slot& s : slots_)
      if (s.pending) libusb_cancel_transfer(s.t);
    for (ControlOp* op : controls_) libusb_cancel_transfer(op->t);
  }

  [[nodiscard]] std::size_t in_flight() const override { return bulk_in_flight_ + controls_.size(); }

  void close() override {
    if (in_flight() != 0) return;  // precondition violated: keep everything alive rather than free in-flight memory
    free_transfers();
    if (handle_ != nullptr) {
      libusb_release_interface(handle_, pd::kInterface);
      libusb_close(handle_);
      handle_ = nullptr;
    }
  }

  void shutdown(const davis::ControlRequest& req) override {
    if (handle_ == nullptr) return;
    if (!gone_) {
      std::vector<unsigned char> data(req.data.begin(), req.data.end());
      (void)libusb_control_transfer(handle_, req.request_type, req.request, req.value, req.index, data.data(),
                                    static_cast<std::uint16_t>(data.size()), kStopTimeoutMs);
    }
    cancel_all();
    // Bounded wait for the cancellations: libusb must not close a handle with transfers pending.
    const std::int64_t deadline = monotonic_ns() + 1'000'000'000;
    while (in_flight() != 0 && monotonic_ns() < deadline) {
      timeval tv{0, 20'000};
      libusb_handle_events_timeout_completed(usb_.get(), &tv, nullptr);
    }
    close();
  }

  bool watch_arrivals(std::function<void()> on_arrival) override {
    on_arrival_ = std::move(on_arrival);
    if (!UsbContext::hotplug_supported()) return false;
    if (hotplug_registered_) return true;
    const int rc = libusb_hotplug_register_callback(
        usb_.get(), LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED, LIBUSB_HOTPLUG_NO_FLAGS, pd::kVid, LIBUSB_HOTPLUG_MATCH_ANY,
        LIBUSB_HOTPLUG_MATCH_ANY, &LibusbDavisPort::on_hotplug, this, &hotplug_handle_);
    hotplug_registered_ = rc == LIBUSB_SUCCESS;
    return hotplug_registered_;
  }

 private:
  // Opens and claims `dev` when it is a DAVIS with the wanted serial (fills `r`); why it could
  // not be used is appended to `failures`.
  void try_open(libusb_device* dev, const std::string& serial, OpenResult& r, std::string& failures) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(dev, &d) != 0 || d.idVendor != pd::kVid || !davis_usb_pid(d.idProduct)) return;
    const std::uint8_t bus = libusb_get_bus_number(dev);
    const std::uint8_t addr = libusb_get_device_address(dev);
    const std::string where = fmt::format("{} {:04x}:{:04x} at bus {} address {}",
                                          d.idProduct == protocol::dvxplorer::kPid ? "DVXplorer" : "DAVIS", d.idVendor,
                                          d.idProduct, bus, addr);
    const auto add_failure = [&](const std::string& what) {
      failures += (failures.empty() ? "" : "; ") + where + ": " + what;
    };
    libusb_device_handle* h = nullptr;
    if (const int e = libusb_open(dev, &h); e != 0) {
      add_failure(
          fmt::format("cannot open ({}){}", libusb_error_name(e),
                      e == LIBUSB_ERROR_ACCESS ? " — install tools/99-horizon.rules (udev) or run as root" : ""));
      return;
    }
    const std::string got = serial_of(h, d);
    if (!serial.empty() && got != serial) {
      libusb_close(h);
      return;
    }
    if (const std::string why = claim(h); !why.empty()) {
      add_failure(why);
      libusb_close(h);
      return;
    }
    handle_ = h;
    pid_ = d.idProduct;
    gone_ = false;
    r.kind = OpenResult::Kind::kOpened;
    r.info.pid = d.idProduct;
    r.info.serial = got;
    r.info.firmware_version = d.bcdDevice & 0xFFU;
    r.info.bus = bus;
    r.info.address = addr;
  }

  static std::string serial_of(libusb_device_handle* h, const libusb_device_descriptor& d) {
    unsigned char sn[64] = {0};
    if (d.iSerialNumber != 0) {
      const int len = libusb_get_string_descriptor_ascii(h, d.iSerialNumber, sn, sizeof(sn) - 1);
      if (len < 0) sn[0] = 0;
    }
    return std::string(reinterpret_cast<const char*>(sn));
  }

  // Configuration 1 (set when another one is active), then interface 0. "" = claimed.
  static std::string claim(libusb_device_handle* h) {
    int cfg = 0;
    if (libusb_get_configuration(h, &cfg) == 0 && cfg != pd::kConfiguration) {
      if (const int e = libusb_set_configuration(h, pd::kConfiguration); e != 0)
        return fmt::format("cannot set configuration {} ({})", pd::kConfiguration, libusb_error_name(e));
    }
    if (const int e = libusb_claim_interface(h, pd::kInterface); e != 0)
      return fmt::format("cannot claim interface {} ({}){}", pd::kInterface, libusb_error_name(e),
                         e == LIBUSB_ERROR_BUSY ? " — another program (DV, jAER, a second horizon) has it" : "");
    return {};
  }

  struct ControlOp {
    LibusbDavisPort* self = nullptr;
    libusb_transfer* t = nullptr;
    std::vector<unsigned char> buf;
    ControlHandler done;
  };
  struct Slot {
    LibusbDavisPort* self;
    std::size_t index;
    libusb_transfer* t;
    bool pending;
  };

  static void LIBUSB_CALL on_control(libusb_transfer* t) {
    auto* op = static_cast<ControlOp*>(t->user_data);
    LibusbDavisPort* self = op->self;
    std::erase(self->controls_, op);
    if (t->status == LIBUSB_TRANSFER_NO_DEVICE) self->gone_ = true;
    const std::span<const std::uint8_t> in(libusb_control_transfer_get_data(t),
                                           static_cast<std::size_t>(std::max(t->actual_length, 0)));
    if (op->done) op->done(map_status(t->status), in);
    libusb_free_transfer(t);
    delete op;
  }

  static void LIBUSB_CALL on_bulk(libusb_transfer* t) {
    const std::int64_t arrival = monotonic_ns();  // the transfer landed: stamp before anything else
    auto* s = static_cast<Slot*>(t->user_data);
    LibusbDavisPort* self = s->self;
    s->pending = false;
    --self->bulk_in_flight_;
    if (t->status == LIBUSB_TRANSFER_NO_DEVICE) self->gone_ = true;
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(t->buffer),
                                           static_cast<std::size_t>(std::max(t->actual_length, 0)));
    if (self->handler_) self->handler_(s->index, map_status(t->status), bytes, arrival);
  }

  static int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device* dev, libusb_hotplug_event, void* user) {
    auto* self = static_cast<LibusbDavisPort*>(user);
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(dev, &d) == 0 && davis_usb_pid(d.idProduct)) {
      // Never open from inside libusb's callback: let the reactor do it.
      boost::asio::post(self->io_, [self, alive = std::weak_ptr<int>(self->alive_)] {
        if (!alive.expired() && self->on_arrival_) self->on_arrival_();
      });
    }
    return 0;  // stay registered
  }

  void free_transfers() {
    for (Slot& s : slots_) libusb_free_transfer(s.t);
    slots_.clear();
    buffers_.clear();
    bulk_in_flight_ = 0;
  }

  boost::asio::io_context& io_;
  UsbContext usb_;
  libusb_device_handle* handle_ = nullptr;
  std::vector<Slot> slots_;
  std::vector<std::vector<unsigned char>> buffers_;
  std::vector<ControlOp*> controls_;
  std::size_t bulk_in_flight_ = 0;
  TransferHandler handler_;
  std::function<void()> on_arrival_;
  libusb_hotplug_callback_handle hotplug_handle_{};
  bool hotplug_registered_ = false;
  std::uint16_t pid_ = pd::kPidFx2;  // of the device last opened (its stop request)
  bool gone_ = false;
  std::string last_error_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);
};

}  // namespace

std::unique_ptr<DavisPort> make_libusb_davis_port(boost::asio::io_context& io) {
  return std::make_unique<LibusbDavisPort>(io);
}

}  // namespace horizon::runtime
