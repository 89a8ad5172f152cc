// python/src/common.hpp — shared pieces of the horizon Python bindings (docs/python.md).
//
// The NumPy dtypes of events, IMU samples, triggers and ticks (built once, field
// offsets taken from the C++ structs so an array of events is the C++ memory),
// arrays that own a std::vector (no copy), the checks that turn a NumPy array
// into a span of events, and the error translation (horizon::Error kinds and
// std exceptions to ValueError / OSError with the C++ message unchanged).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/io/event_reader.hpp"

namespace horizon::python {

namespace py = pybind11;

/// One field of a record dtype: name, NumPy format ("<i8", "?", ...), byte offset.
using DtypeField = std::tuple<const char*, const char*, std::size_t>;
/// A structured dtype of `fields` at their offsets in a C++ struct of `itemsize` bytes.
py::dtype record_dtype(std::initializer_list<DtypeField> fields, std::size_t itemsize);

/// dtype of horizon.EVENT_DTYPE: t int64 µs, x, y uint16, p uint8 at the offsets of events::Event (16 bytes).
py::dtype event_dtype();
/// dtype of IMU samples: t int64 µs, ax ay az [g], gx gy gz [°/s], temperature [°C] (float32).
py::dtype imu_dtype();
/// dtype of triggers: t int64 µs, channel uint8, edge uint8.
py::dtype trigger_dtype();

/// A 1-D array over `v`'s memory that keeps `v` alive (moved into the array's base; no copy).
template <class T>
py::array owning_array(std::vector<T>&& v, const py::dtype& dt) {
  auto* holder = new std::vector<T>(std::move(v));
  py::capsule base(holder, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array(dt, {static_cast<py::ssize_t>(holder->size())}, {static_cast<py::ssize_t>(sizeof(T))},
                   holder->data(), base);
}

/// A 1-D array over elements [first, first + n) of a shared buffer, keeping the buffer alive.
template <class T>
py::array shared_slice(const std::shared_ptr<std::vector<T>>& buf, std::size_t first, std::size_t n,
                       const py::dtype& dt) {
  auto* holder = new std::shared_ptr<std::vector<T>>(buf);
  py::capsule base(holder, [](void* p) { delete static_cast<std::shared_ptr<std::vector<T>>*>(p); });
  return py::array(dt, {static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(T))}, buf->data() + first, base);
}

/// The events of `a` as a span (no copy). `a` must be a 1-D C-contiguous array of event_dtype()
/// (horizon.as_events() converts anything else); otherwise TypeError. `what` names the argument.
std::span<const events::Event> event_span(const py::array& a, const char* what);
/// The same for IMU samples and triggers (None gives an empty span).
std::span<const io::ImuSample> imu_span(const py::object& a, const char* what);
std::span<const io::TriggerEvent> trigger_span(const py::object& a, const char* what);

/// Raises the Python exception for the C++ exception being handled (call inside catch(...)):
/// horizon::UsageError / InputError, std::invalid_argument, std::out_of_range → ValueError;
/// horizon::RuntimeFailure, std::system_error → OSError; other std::runtime_error →
/// `fallback` (ValueError when reading input, OSError when writing); bad_alloc → MemoryError.
[[noreturn]] void rethrow_as_python(PyObject* fallback);

/// A recording opened by horizon.open() (reading.cpp).
class Reader;
/// The Reader behind a horizon.Reader object, or nullptr if `o` is not one (GIL held).
Reader* as_reader(const py::handle& o);
/// Hands every batch left in `r` to `fn`, serialised with r's other calls; call it without
/// the GIL. Returns "" at the end of the file, else the message of the fault that ended it
/// (after every batch before the fault was handed on).
std::string drain_reader(Reader& r, const std::function<void(std::span<const events::Event>)>& fn);

void bind_reading(py::module_& m);
void bind_writing(py::module_& m);
void bind_estimator(py::module_& m);
void bind_simulator(py::module_& m);
void bind_analysis(py::module_& m);

}  // namespace horizon::python
