// tests/support/umockdev_testbed.cpp — UmockdevTestbed over libumockdev's C API.
#include "umockdev_testbed.hpp"

#include <umockdev.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

extern char** environ;

namespace horizon::test {
namespace {

UMockdevIoctlData* data_of(void* p) { return static_cast<UMockdevIoctlData*>(p); }
UMockdevIoctlClient* client_of(const void* p) {
  return static_cast<UMockdevIoctlClient*>(const_cast<void*>(p));  // NOLINT: GObject API takes non-const
}

std::string take_error(GError* e) {
  std::string m = e != nullptr && e->message != nullptr ? e->message : "unknown error";
  if (e != nullptr) g_error_free(e);
  return m;
}

// NULL-terminated gchar* array over a list of key/value pairs (the strings stay owned by `src`).
std::vector<gchar*> pairs_array(const std::vector<std::pair<std::string, std::string>>& src) {
  std::vector<gchar*> v;
  for (const auto& [k, val] : src) {
    v.push_back(const_cast<gchar*>(k.c_str()));
    v.push_back(const_cast<gchar*>(val.c_str()));
  }
  v.push_back(nullptr);
  return v;
}

constexpr const char* kPreload = "libumockdev-preload.so.0";

}  // namespace

bool umockdev_preloaded() {
  const char* p = std::getenv("LD_PRELOAD");
  return p != nullptr && std::strstr(p, "libumockdev-preload") != nullptr;
}

// ---- IoctlMemory ----

std::span<std::uint8_t> IoctlMemory::bytes() const noexcept {
  if (data_ == nullptr) return {};
  UMockdevIoctlData* d = data_of(data_);
  return {d->data, static_cast<std::size_t>(d->data_len)};
}

std::uint64_t IoctlMemory::client_address() const noexcept {
  return data_ == nullptr ? 0 : static_cast<std::uint64_t>(data_of(data_)->client_addr);
}

IoctlMemory IoctlMemory::resolve(std::size_t offset, std::size_t len) const {
  if (data_ == nullptr) return {};
  GError* err = nullptr;
  UMockdevIoctlData* child = umockdev_ioctl_data_resolve(data_of(data_), offset, len, &err);
  if (err != nullptr) {
    g_error_free(err);
    return {};
  }
  return IoctlMemory(child);
}

bool IoctlMemory::set_pointer(std::size_t offset, const IoctlMemory& child) const {
  if (data_ == nullptr || child.data_ == nullptr) return false;
  return umockdev_ioctl_data_set_ptr(data_of(data_), offset, data_of(child.data_)) != FALSE;
}

HeldIoctlMemory IoctlMemory::hold() const {
  if (data_ == nullptr) return {};
  return HeldIoctlMemory(umockdev_ioctl_data_ref(data_of(data_)));
}

HeldIoctlMemory::HeldIoctlMemory(void* data)
    : ref_(data, [](void* p) { umockdev_ioctl_data_unref(static_cast<UMockdevIoctlData*>(p)); }) {}

// ---- IoctlCall ----

IoctlCall::IoctlCall(void* client, Kind kind) : client_(client), kind_(kind) {}

IoctlCall::~IoctlCall() {
  if (owned_) g_object_unref(client_of(client_));
}

unsigned long IoctlCall::request() const noexcept { return umockdev_ioctl_client_get_request(client_of(client_)); }

std::string IoctlCall::devnode() const {
  const gchar* d = umockdev_ioctl_client_get_devnode(client_of(client_));
  return d != nullptr ? d : "";
}

IoctlMemory IoctlCall::arg() const noexcept { return IoctlMemory(umockdev_ioctl_client_get_arg(client_of(client_))); }

void IoctlCall::complete(long result, int err) const {
  umockdev_ioctl_client_complete(client_of(client_), result, err);
}

std::shared_ptr<IoctlCall> IoctlCall::keep() const {
  auto k = std::make_shared<IoctlCall>(client_, kind_);
  g_object_ref(client_of(client_));
  k->owned_ = true;
  return k;
}

// ---- the GObject side of one attached handler ----

struct UmockdevTestbed::Attached {
  IoctlHandler* handler = nullptr;
  UMockdevIoctlBase* base = nullptr;
};

namespace {
gboolean on_ioctl(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client, gpointer user) {
  IoctlCall call(client, IoctlCall::Kind::kIoctl);
  return static_cast<IoctlHandler*>(user)->ioctl(call) ? TRUE : FALSE;
}
gboolean on_read(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client, gpointer user) {
  IoctlCall call(client, IoctlCall::Kind::kRead);
  return static_cast<IoctlHandler*>(user)->read(call) ? TRUE : FALSE;
}
gboolean on_write(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client, gpointer user) {
  IoctlCall call(client, IoctlCall::Kind::kWrite);
  return static_cast<IoctlHandler*>(user)->write(call) ? TRUE : FALSE;
}
void on_connected(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client, gpointer user) {
  static_cast<IoctlHandler*>(user)->connected(client);
}
void on_vanished(UMockdevIoctlBase* /*base*/, UMockdevIoctlClient* client, gpointer user) {
  static_cast<IoctlHandler*>(user)->vanished(client);
}
}  // namespace

// ---- UmockdevTestbed ----

UmockdevTestbed::UmockdevTestbed() {
  testbed_ = umockdev_testbed_new();
  if (testbed_ == nullptr) throw std::runtime_error("umockdev: cannot create a testbed");
}

UmockdevTestbed::~UmockdevTestbed() {
  while (!attached_.empty()) detach(attached_.begin()->first);
  g_object_unref(static_cast<UMockdevTestbed*>(testbed_));
}

std::string UmockdevTestbed::root_dir() const {
  gchar* r = umockdev_testbed_get_root_dir(static_cast<UMockdevTestbed*>(testbed_));
  std::string s = r != nullptr ? r : "";
  g_free(r);
  return s;
}

std::string UmockdevTestbed::add_device(const DeviceSpec& spec) {
  namespace fs = std::filesystem;
  auto props = spec.properties;
  if (!spec.devnode.empty()) {
    if (spec.devnode.rfind("/dev/", 0) != 0)
      throw std::runtime_error("umockdev: device node '" + spec.devnode + "' is not under /dev/");
    props.emplace_back("DEVNAME", spec.devnode);
    // The node exists before the "add" uevent goes out, as with devtmpfs.
    const fs::path node = fs::path(root_dir()) / spec.devnode.substr(1);
    fs::create_directories(node.parent_path());
    std::ofstream out(node, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(spec.node_contents.data()),
              static_cast<std::streamsize>(spec.node_contents.size()));
    if (!out) throw std::runtime_error("umockdev: cannot create node " + node.string());
  }
  std::vector<gchar*> attrs = pairs_array(spec.attributes);
  std::vector<gchar*> prs = pairs_array(props);
  gchar* sys =
      umockdev_testbed_add_devicev(static_cast<UMockdevTestbed*>(testbed_), spec.subsystem.c_str(), spec.name.c_str(),
                                   spec.parent.empty() ? nullptr : spec.parent.c_str(), attrs.data(), prs.data());
  if (sys == nullptr) throw std::runtime_error("umockdev: cannot add device '" + spec.name + "'");
  std::string syspath = sys;
  g_free(sys);
  // libumockdev announces the device itself only when this process runs under the preload.
  if (umockdev_in_mock_environment() == FALSE) uevent(syspath, "add");
  return syspath;
}

void UmockdevTestbed::add_from_record(const std::string& record) {
  GError* err = nullptr;
  if (umockdev_testbed_add_from_string(static_cast<UMockdevTestbed*>(testbed_), record.c_str(), &err) == FALSE)
    throw std::runtime_error("umockdev: bad device record: " + take_error(err));
}

void UmockdevTestbed::remove_device(const std::string& syspath) {
  umockdev_testbed_remove_device(static_cast<UMockdevTestbed*>(testbed_), syspath.c_str());
}

void UmockdevTestbed::uevent(const std::string& syspath, const std::string& action) {
  umockdev_testbed_uevent(static_cast<UMockdevTestbed*>(testbed_), syspath.c_str(), action.c_str());
}

void UmockdevTestbed::attach(const std::string& devnode, IoctlHandler& handler) {
  if (attached_.count(devnode) != 0) throw std::runtime_error("umockdev: " + devnode + " already has a handler");
  auto a = std::make_unique<Attached>();
  a->handler = &handler;
  a->base = umockdev_ioctl_base_new();
  g_signal_connect(a->base, "handle-ioctl", G_CALLBACK(on_ioctl), &handler);
  g_signal_connect(a->base, "handle-read", G_CALLBACK(on_read), &handler);
  g_signal_connect(a->base, "handle-write", G_CALLBACK(on_write), &handler);
  g_signal_connect(a->base, "client-connected", G_CALLBACK(on_connected), &handler);
  g_signal_connect(a->base, "client-vanished", G_CALLBACK(on_vanished), &handler);
  GError* err = nullptr;
  if (umockdev_testbed_attach_ioctl(static_cast<UMockdevTestbed*>(testbed_), devnode.c_str(), a->base, &err) == FALSE) {
    g_object_unref(a->base);
    throw std::runtime_error("umockdev: cannot attach a handler to " + devnode + ": " + take_error(err));
  }
  attached_.emplace(devnode, std::move(a));
}

void UmockdevTestbed::detach(const std::string& devnode) {
  auto it = attached_.find(devnode);
  if (it == attached_.end()) return;
  GError* err = nullptr;
  umockdev_testbed_detach_ioctl(static_cast<UMockdevTestbed*>(testbed_), devnode.c_str(), &err);
  if (err != nullptr) g_error_free(err);
  // Clients still connected keep the base alive: make sure they no longer reach the handler.
  g_signal_handlers_disconnect_matched(it->second->base, G_SIGNAL_MATCH_DATA, 0, 0, nullptr, nullptr,
                                       it->second->handler);
  g_object_unref(it->second->base);
  attached_.erase(it);
}

std::map<std::string, std::string> UmockdevTestbed::child_env() const {
  std::map<std::string, std::string> env;
  env["UMOCKDEV_DIR"] = root_dir();
  const char* pre = std::getenv("LD_PRELOAD");
  std::string p = pre != nullptr ? pre : "";
  if (p.find("libumockdev-preload") == std::string::npos) p = p.empty() ? kPreload : std::string(kPreload) + ":" + p;
  env["LD_PRELOAD"] = p;
  return env;
}

std::vector<std::string> environment_with(const std::map<std::string, std::string>& overrides) {
  std::vector<std::string> out;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string kv = *e;
    const auto eq = kv.find('=');
    if (eq != std::string::npos && overrides.count(kv.substr(0, eq)) != 0) continue;
    out.push_back(kv);
  }
  for (const auto& [k, v] : overrides) out.push_back(k + "=" + v);
  return out;
}

}  // namespace horizon::test
