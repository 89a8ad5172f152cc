# horizon_test_support — what tests, benchmarks and fuzz targets share:
#  * the helpers in tests/support/ (generators, emulated devices, ...), built
#    into a static library once any .cpp file exists here;
#  * the only sanctioned access to private headers under src/ (for example
#    "io/compression.hpp"). Nothing outside tests/, bench/ and tests/fuzz/
#    links this target, and no code includes private headers by a ../src path.
file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER support_srcs EXCLUDE REGEX "/umockdev_[^/]*\\.cpp$")
if(support_srcs)
  add_library(horizon_test_support STATIC ${support_srcs})
  target_include_directories(horizon_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(horizon_test_support PUBLIC horizon::runtime PRIVATE horizon_warnings)
else()
  add_library(horizon_test_support INTERFACE)
  target_include_directories(horizon_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
endif()
add_library(horizon::test_support ALIAS horizon_test_support)

# horizon_umockdev_support — the umockdev_*.cpp helpers (testbed, emulated
# spidev, ...), for the *_umockdev_test.cpp executables only (docs/umockdev.md).
# libumockdev is a test-only dependency: without it the project still builds and
# those tests are reported as skipped.
if(HORIZON_BUILD_TESTS)
  pkg_check_modules(UMOCKDEV QUIET IMPORTED_TARGET umockdev-1.0)
  find_program(UMOCKDEV_WRAPPER umockdev-wrapper)
  file(GLOB umockdev_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/umockdev_*.cpp)
  if(UMOCKDEV_FOUND AND UMOCKDEV_WRAPPER AND umockdev_srcs)
    add_library(horizon_umockdev_support STATIC ${umockdev_srcs})
    target_link_libraries(horizon_umockdev_support PUBLIC horizon::test_support PkgConfig::UMOCKDEV
                          PRIVATE horizon_warnings)
    message(STATUS "umockdev ${UMOCKDEV_VERSION}: emulated-device tests enabled (${UMOCKDEV_WRAPPER})")
  else()
    message(STATUS "umockdev not found (libumockdev-dev, umockdev): emulated-device tests will be skipped")
  endif()
endif()
