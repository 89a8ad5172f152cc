// tests/support/umockdev_testbed.hpp — a C++ face for libumockdev's testbed.
//
// umockdev fakes /sys and /dev for an unmodified program: the preload library
// (libumockdev-preload, put in front by `umockdev-wrapper` or LD_PRELOAD)
// redirects the program's opens to a temporary tree ($UMOCKDEV_DIR) and sends
// every ioctl/read/write on an emulated node over a Unix socket to the process
// that owns the testbed, where an ioctl handler answers it. This file wraps
// that API for GoogleTest code:
//
//  * UmockdevTestbed — one temporary tree; add/remove devices (each with its
//    /dev node, sysfs attributes, udev properties, and an "add"/"remove"
//    uevent), attach handlers to /dev paths, and give the environment a child
//    process needs (child_env()).
//  * IoctlHandler — what a test implements: ioctl()/read()/write() calls from
//    the program under test, plus open (connected) and close (vanished).
//  * IoctlCall / IoctlMemory — one call and the program's memory behind its
//    argument (resolve pointers, read and write it; synced back on complete()).
//
// Threads: handler methods run on umockdev's worker thread (one per testbed),
// never on the test's thread; a handler must lock whatever it shares with the
// test. complete() may be called later, from any thread (deferred completion).
//
// How the tests are laid out (CMake, the wrapper, child processes) is in
// docs/umockdev.md. Linked only into the *_umockdev test executables.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace horizon::test {

/// True when this process runs with libumockdev-preload loaded (umockdev-wrapper):
/// only then are its own opens and ioctls routed into a testbed.
[[nodiscard]] bool umockdev_preloaded();

class HeldIoctlMemory;

/// The program's memory behind an ioctl argument or a pointer inside it.
/// Cheap handle (a pointer into umockdev's bookkeeping); valid during the call,
/// or as long as a HeldIoctlMemory of it lives (hold()).
class IoctlMemory {
 public:
  IoctlMemory() = default;
  [[nodiscard]] bool valid() const noexcept { return data_ != nullptr; }
  /// The local copy of the client's bytes (writes are synced back on completion).
  [[nodiscard]] std::span<std::uint8_t> bytes() const noexcept;
  /// Client address of this block (0 for the top-level argument value).
  [[nodiscard]] std::uint64_t client_address() const noexcept;
  /// Follows the pointer stored at byte `offset` of this block to `len` bytes of
  /// client memory. Invalid handle for a null pointer or len 0, or on error.
  /// Afterwards the pointer field holds a local address: read other fields first.
  [[nodiscard]] IoctlMemory resolve(std::size_t offset, std::size_t len) const;
  /// Makes the pointer at `offset` point to `child` (for calls that hand memory back, e.g. reaped URBs).
  bool set_pointer(std::size_t offset, const IoctlMemory& child) const;
  /// Reads a trivially copyable field at `offset` (bounds checked; zero when out of range).
  template <typename T>
  [[nodiscard]] T get(std::size_t offset) const noexcept {
    T v{};
    const auto b = bytes();
    if (offset + sizeof(T) <= b.size()) __builtin_memcpy(&v, b.data() + offset, sizeof(T));
    return v;
  }
  /// Writes a trivially copyable field at `offset` (bounds checked; ignored when out of range).
  template <typename T>
  void put(std::size_t offset, const T& v) const noexcept {
    const auto b = bytes();
    if (offset + sizeof(T) <= b.size()) __builtin_memcpy(b.data() + offset, &v, sizeof(T));
  }
  /// Keeps this block (and the blocks resolved from it) alive past the call, so a later
  /// call can hand it back with set_pointer(): a URB submitted now and reaped later.
  [[nodiscard]] HeldIoctlMemory hold() const;

 private:
  friend class IoctlCall;
  friend class HeldIoctlMemory;
  explicit IoctlMemory(void* data) : data_(data) {}
  void* data_ = nullptr;  // UMockdevIoctlData*
};

/// A counted reference to a block of the program's memory (IoctlMemory::hold()).
/// Copies share it; the block is released with the last copy. Its bytes are written back
/// to the program when a later call that points at it (set_pointer()) completes.
class HeldIoctlMemory {
 public:
  HeldIoctlMemory() = default;
  [[nodiscard]] IoctlMemory memory() const noexcept { return IoctlMemory(ref_.get()); }
  [[nodiscard]] bool valid() const noexcept { return ref_ != nullptr; }

 private:
  friend class IoctlMemory;
  explicit HeldIoctlMemory(void* data);
  std::shared_ptr<void> ref_;  // UMockdevIoctlData*, unref'd by the deleter
};

/// One call from the program under test.
class IoctlCall {
 public:
  enum class Kind : std::uint8_t { kIoctl, kRead, kWrite };
  [[nodiscard]] Kind kind() const noexcept { return kind_; }
  /// ioctl request number (0 for read/write).
  [[nodiscard]] unsigned long request() const noexcept;
  /// The /dev path the program opened.
  [[nodiscard]] std::string devnode() const;
  /// ioctl: the pointer-sized argument (resolve(0, n) follows it to a struct).
  /// read/write: the client buffer itself (bytes() has the write data / takes the read data).
  [[nodiscard]] IoctlMemory arg() const noexcept;
  /// Identity of the open file description the call came through (stable until it closes).
  [[nodiscard]] const void* client() const noexcept { return client_; }
  /// Finishes the call: the program's ioctl/read/write returns `result`
  /// (−1 with errno = `err` for a failure). Thread-safe; exactly once per call.
  void complete(long result, int err = 0) const;
  /// Takes a reference so the call can be completed later (deferred completion).
  [[nodiscard]] std::shared_ptr<IoctlCall> keep() const;

  IoctlCall(void* client, Kind kind);  // used by the testbed
  ~IoctlCall();
  IoctlCall(const IoctlCall&) = delete;
  IoctlCall& operator=(const IoctlCall&) = delete;

 private:
  void* client_;  // UMockdevIoctlClient*
  Kind kind_;
  bool owned_ = false;
};

/// Emulates one /dev node; attach with UmockdevTestbed::attach().
class IoctlHandler {
 public:
  virtual ~IoctlHandler() = default;
  /// Return false to let umockdev fall back (ENOTTY for unknown ioctls);
  /// true means the call was (or will be) completed with IoctlCall::complete().
  virtual bool ioctl(const IoctlCall& call) = 0;
  virtual bool read(const IoctlCall& call) {
    (void)call;
    return false;
  }
  virtual bool write(const IoctlCall& call) {
    (void)call;
    return false;
  }
  /// The program opened the node (`client` as in IoctlCall::client()).
  virtual void connected(const void* client) { (void)client; }
  /// The program closed it (or exited).
  virtual void vanished(const void* client) { (void)client; }
};

/// One device for UmockdevTestbed::add_device.
struct DeviceSpec {
  std::string subsystem;  ///< e.g. "spidev", "usb"
  std::string name;       ///< sysfs name, unique in the testbed (e.g. "spidev0.0")
  std::string parent;     ///< parent's sysfs path ("" = top level)
  std::string devnode;    ///< "/dev/..." node to create ("" = none)
  std::vector<std::pair<std::string, std::string>> attributes;  ///< sysfs attributes (e.g. {"dev", "153:0"})
  std::vector<std::pair<std::string, std::string>> properties;  ///< udev properties (DEVNAME is added from devnode)
  std::vector<std::uint8_t> node_contents;  ///< initial bytes of the node file (a regular file stands for the node)
};

class UmockdevTestbed {
 public:
  /// Creates the temporary tree and sets UMOCKDEV_DIR in this process.
  /// Throws std::runtime_error when libumockdev cannot create it.
  UmockdevTestbed();
  /// Detaches every handler, removes the tree, unsets UMOCKDEV_DIR.
  ~UmockdevTestbed();
  UmockdevTestbed(const UmockdevTestbed&) = delete;
  UmockdevTestbed& operator=(const UmockdevTestbed&) = delete;

  [[nodiscard]] std::string root_dir() const;

  /// Adds a device (sysfs dir, /dev node, "add" uevent); returns its sysfs path
  /// ("/sys/devices/..."). Throws std::runtime_error on failure.
  std::string add_device(const DeviceSpec& spec);
  /// Adds devices from umockdev's text record format (umockdev-record output).
  void add_from_record(const std::string& record);
  /// Sends "remove", then removes the sysfs dir and the /dev node (the node vanishes).
  void remove_device(const std::string& syspath);
  /// Sends a uevent ("add", "remove", "change", ...) for a device.
  void uevent(const std::string& syspath, const std::string& action);

  /// Routes ioctl/read/write on `devnode` to `handler` (not owned; must outlive
  /// the attachment). Attach before the program opens the node. Throws on failure.
  void attach(const std::string& devnode, IoctlHandler& handler);
  void detach(const std::string& devnode);

  /// Environment a child process needs to see this testbed: UMOCKDEV_DIR and an
  /// LD_PRELOAD that starts with libumockdev-preload (kept if already there).
  [[nodiscard]] std::map<std::string, std::string> child_env() const;

 private:
  struct Attached;
  void* testbed_ = nullptr;  // UMockdevTestbed*
  std::map<std::string, std::unique_ptr<Attached>> attached_;
};

/// "KEY=value" strings: the current environment with `overrides` applied (for posix_spawn / execve).
[[nodiscard]] std::vector<std::string> environment_with(const std::map<std::string, std::string>& overrides);

}  // namespace horizon::test
