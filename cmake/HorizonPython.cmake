# The Python module `horizon` (python/, docs/python.md): pybind11 bindings for
# the Debian Python (/usr/bin/python3 with python3-numpy), built with the rest.
#
# HORIZON_PYTHON is ON by default when Python 3 (interpreter + headers) and
# pybind11 are found (python/CMakeLists.txt builds it). Included from the
# top-level CMakeLists.txt before src/.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # The module is for the system Python (where python3-numpy lives), not whichever python3 is first on PATH.
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the horizon module is built for")
endif()
find_package(Python3 3.9 QUIET COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(_horizon_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND AND NOT HORIZON_FUZZ)
  set(_horizon_python_default ON)
endif()
option(HORIZON_PYTHON "Build the Python module horizon (pybind11; default ON when pybind11 and Python 3 headers are found)"
  ${_horizon_python_default})
if(HORIZON_PYTHON)
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "HORIZON_PYTHON=ON needs Python 3 with its headers and pybind11 "
      "(Debian: python3-dev pybind11-dev python3-pybind11); found Python3=${Python3_FOUND} pybind11=${pybind11_FOUND}")
  endif()
  message(STATUS "horizon Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")
endif()
