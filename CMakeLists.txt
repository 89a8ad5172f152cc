# horizon — event-camera horizon tracking and roll control (host build).
cmake_minimum_required(VERSION 3.25)
project(horizon VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HORIZON_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HORIZON_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HORIZON_IO_URING "Build the reactor on io_uring instead of epoll" OFF)
option(HORIZON_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# Off for users (a newer compiler's new warning must not break their build); the
# CMake presets, and so CI and developers, turn it on.
option(HORIZON_WERROR "Treat warnings as errors on horizon targets" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(HorizonDeps)
include(HorizonLayers)
include(HorizonPython)

add_subdirectory(src)
if(HORIZON_BUILD_TESTS OR HORIZON_BUILD_BENCH OR HORIZON_FUZZ)
  add_subdirectory(tests/support)
endif()
if(HORIZON_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HORIZON_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HORIZON_PYTHON)
  add_subdirectory(python)   # the Python module (and, with the tests, tests/python)
endif()
# libFuzzer targets (HORIZON_FUZZ, clang), or in a normal test build the replay
# of their committed corpora through the same entry points (tests/fuzz).
if(HORIZON_FUZZ)
  enable_testing()   # the short fuzz runs are CTest tests (testPreset "fuzz")
endif()
if(HORIZON_FUZZ OR HORIZON_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()

include(HorizonPackage)   # CPack: the .deb (docs/building.md)
