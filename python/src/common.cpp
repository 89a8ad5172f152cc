// python/src/common.cpp — dtypes, array checks and error translation of the bindings.
#include "common.hpp"

#include <cstddef>
#include <new>
#include <stdexcept>
#include <system_error>

#include "horizon/error.hpp"

namespace horizon::python {

using namespace pybind11::literals;  // "name"_a
namespace {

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

// The dtypes live as long as the process: created once under the GIL, never destroyed
// (destroying a py::object after the interpreter has finalised would crash at exit).
py::dtype record_dtype(std::initializer_list<DtypeField> fields, std::size_t itemsize) {
  py::list names, formats, offsets;
  for (const auto& [n, f, o] : fields) {
    names.append(n);
    formats.append(f);
    offsets.append(o);
  }
  return py::dtype::from_args(
      py::dict("names"_a = names, "formats"_a = formats, "offsets"_a = offsets, "itemsize"_a = itemsize));
}

py::dtype event_dtype() {
  using events::Event;
  static auto* dt = new py::dtype(record_dtype({{"t", "<i8", offsetof(Event, t_us)},
                                                {"x", "<u2", offsetof(Event, x)},
                                                {"y", "<u2", offsetof(Event, y)},
                                                {"p", "u1", offsetof(Event, polarity)}},
                                               sizeof(Event)));
  return *dt;
}

py::dtype imu_dtype() {
  using io::ImuSample;
  constexpr std::size_t a = offsetof(ImuSample, accel_g), g = offsetof(ImuSample, gyro_dps);
  static auto* dt = new py::dtype(record_dtype({{"t", "<i8", offsetof(ImuSample, t_us)},
                                                {"ax", "<f4", a},
                                                {"ay", "<f4", a + 4},
                                                {"az", "<f4", a + 8},
                                                {"gx", "<f4", g},
                                                {"gy", "<f4", g + 4},
                                                {"gz", "<f4", g + 8},
                                                {"temperature", "<f4", offsetof(ImuSample, temperature_c)}},
                                               sizeof(ImuSample)));
  return *dt;
}

py::dtype trigger_dtype() {
  using io::TriggerEvent;
  static auto* dt = new py::dtype(record_dtype({{"t", "<i8", offsetof(TriggerEvent, t_us)},
                                                {"channel", "u1", offsetof(TriggerEvent, channel)},
                                                {"edge", "u1", offsetof(TriggerEvent, edge)}},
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
