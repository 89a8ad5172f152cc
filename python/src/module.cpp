// python/src/module.cpp — the extension module horizon._horizon (wrapped by python/horizon/__init__.py).
#include "common.hpp"

PYBIND11_MODULE(_horizon, m) {
  namespace hp = horizon::python;
  m.doc() = "horizon's C++ layers for Python (use the package `horizon`, which documents every function)";
  m.attr("EVENT_DTYPE") = hp::event_dtype();
  m.attr("IMU_DTYPE") = hp::imu_dtype();
  m.attr("TRIGGER_DTYPE") = hp::trigger_dtype();
  hp::bind_reading(m);
  hp::bind_writing(m);
  hp::bind_estimator(m);
  hp::bind_simulator(m);
  hp::bind_analysis(m);
}
