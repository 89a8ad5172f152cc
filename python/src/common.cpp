// python/src/common.cpp — dtypes, array checks and error translation of the bindings.
#include "common.hpp"

#include <cstddef>
#include <new>
#include <stdexcept>
#include <system_error>

#include "horizon/error.hpp"

namespace horizon::python {
namespace {

// The dtypes live as long as the process: created once under the GIL, never destroyed
// (destroying a py::object after the interpreter has finalised would crash at exit).
py::dtype make_dtype(py::list names, py::list formats, py::list offsets, std::size_t itemsize) {
  py::dict d;
  d["names"] = std::move(names);
  d["formats"] = std::move(formats);
  d["offsets"] = std::move(offsets);
  d["itemsize"] = itemsize;
  return py::dtype::from_args(d);
}

template <class T>
bool same_dtype(const py::array& a, const py::dtype& dt) {
  return a.dtype().equal(dt) && static_cast<std::size_t>(a.itemsize()) == sizeof(T);
}

template <class T>
std::span<const T> checked_span(const py::array& a, const py::dtype& dt, const char* what, const char* dtype_name) {
  if (!same_dtype<T>(a, dt))
    throw py::type_error(std::string(what) + ": expected an array of horizon." + dtype_name + " (got dtype " +
                         py::str(a.dtype()).cast<std::string>() + "); convert it with horizon.as_" +
                         (std::string(dtype_name) == "EVENT_DTYPE" ? "events" : "records") + "()");
  if (a.ndim() != 1) throw py::type_error(std::string(what) + ": expected a 1-D array");
  if (a.size() > 0 && a.strides(0) != static_cast<py::ssize_t>(sizeof(T)))
    throw py::type_error(std::string(what) + ": expected a contiguous array (use numpy.ascontiguousarray)");
  return {static_cast<const T*>(a.data()), static_cast<std::size_t>(a.size())};
}

}  // namespace

py::dtype event_dtype() {
  static auto* dt = new py::dtype(
      make_dtype(py::list(py::make_tuple("t", "x", "y", "p")), py::list(py::make_tuple("<i8", "<u2", "<u2", "u1")),
                 py::list(py::make_tuple(offsetof(events::Event, t_us), offsetof(events::Event, x),
                                         offsetof(events::Event, y), offsetof(events::Event, polarity))),
                 sizeof(events::Event)));
  return *dt;
}

py::dtype imu_dtype() {
  using io::ImuSample;
  static auto* dt = new py::dtype(
      make_dtype(py::list(py::make_tuple("t", "ax", "ay", "az", "gx", "gy", "gz", "temperature")),
                 py::list(py::make_tuple("<i8", "<f4", "<f4", "<f4", "<f4", "<f4", "<f4", "<f4")),
                 py::list(py::make_tuple(offsetof(ImuSample, t_us), offsetof(ImuSample, accel_g),
                                         offsetof(ImuSample, accel_g) + 4, offsetof(ImuSample, accel_g) + 8,
                                         offsetof(ImuSample, gyro_dps), offsetof(ImuSample, gyro_dps) + 4,
                                         offsetof(ImuSample, gyro_dps) + 8, offsetof(ImuSample, temperature_c))),
                 sizeof(ImuSample)));
  return *dt;
}

py::dtype trigger_dtype() {
  using io::TriggerEvent;
  static auto* dt = new py::dtype(
      make_dtype(py::list(py::make_tuple("t", "channel", "edge")), py::list(py::make_tuple("<i8", "u1", "u1")),
                 py::list(py::make_tuple(offsetof(TriggerEvent, t_us), offsetof(TriggerEvent, channel),
                                         offsetof(TriggerEvent, edge))),
                 sizeof(TriggerEvent)));
  return *dt;
}

std::span<const events::Event> event_span(const py::array& a, const char* what) {
  return checked_span<events::Event>(a, event_dtype(), what, "EVENT_DTYPE");
}

std::span<const io::ImuSample> imu_span(const py::object& a, const char* what) {
  if (a.is_none()) return {};
  return checked_span<io::ImuSample>(py::cast<py::array>(a), imu_dtype(), what, "IMU_DTYPE");
}

std::span<const io::TriggerEvent> trigger_span(const py::object& a, const char* what) {
  if (a.is_none()) return {};
  return checked_span<io::TriggerEvent>(py::cast<py::array>(a), trigger_dtype(), what, "TRIGGER_DTYPE");
}

void rethrow_as_python(PyObject* fallback) {
  PyObject* type = fallback;
  std::string what;
  try {
    throw;
  } catch (const py::error_already_set&) {
    throw;
  } catch (const py::builtin_exception&) {
    throw;
  } catch (const Error& e) {
    type = e.kind() == ErrorKind::kRuntime ? PyExc_OSError : PyExc_ValueError;
    what = e.what();
  } catch (const std::invalid_argument& e) {
    type = PyExc_ValueError;
    what = e.what();
  } catch (const std::out_of_range& e) {
    type = PyExc_ValueError;
    what = e.what();
  } catch (const std::system_error& e) {
    type = PyExc_OSError;
    what = e.what();
  } catch (const std::bad_alloc&) {
    type = PyExc_MemoryError;
    what = "out of memory";
  } catch (const std::exception& e) {
    what = e.what();
  } catch (...) {
    type = PyExc_RuntimeError;
    what = "unknown C++ exception";
  }
  PyErr_SetString(type, what.c_str());
  throw py::error_already_set();
}

}  // namespace horizon::python
