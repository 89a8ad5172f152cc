// src/io/hdf5_id.hpp — internal: what the HDF5 reader and writer share over libhdf5.
#pragma once

#include <hdf5.h>

namespace horizon::io::detail {

/// Owns one HDF5 identifier and closes it with the function it was opened for.
struct Id {
  hid_t id = H5I_INVALID_HID;
  herr_t (*close)(hid_t) = nullptr;
  Id() = default;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Id(Id&& o) noexcept : id(o.id), close(o.close) { o.id = H5I_INVALID_HID; }
  Id& operator=(Id&& o) noexcept {
    reset();
    id = o.id;
    close = o.close;
    o.id = H5I_INVALID_HID;
    return *this;
  }
  ~Id() { reset(); }
  void reset() {
    if (id >= 0 && close) close(id);
    id = H5I_INVALID_HID;
  }
  explicit operator bool() const { return id >= 0; }
  operator hid_t() const { return id; }  // NOLINT: an Id is used where libhdf5 takes a hid_t
};

/// libhdf5 prints nothing: horizon reports every failure itself.
inline void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

}  // namespace horizon::io::detail
