# tests/<layer>/ mirrors src/<layer>/; one GoogleTest executable per folder,
# linked only against its own layer (and, transitively, the layers below it) so
# one layer's tests build without the layers above.
# A folder's own layer is horizon::<layer>, except these three.
set(deps_firmware horizon::fwcore)
set(deps_cli horizon::runtime)
set(deps_integration horizon::runtime)

foreach(layer events estimate control protocol firmware sim io analysis runtime view cli integration)
  if(NOT DEFINED deps_${layer})
    set(deps_${layer} horizon::${layer})
  endif()
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "_umockdev_test\\.cpp$")
  horizon_test(test_${layer} SOURCES ${srcs} DEPS ${deps_${layer}} LABELS ${layer})
endforeach()

# Tests against devices emulated with umockdev (docs/umockdev.md): the
# *_umockdev_test.cpp files of a folder form test_<folder>_umockdev, which CTest
# runs under umockdev-wrapper (the preload library then serves the test process
# and every program it starts). Without libumockdev they are one skipped test.
foreach(layer runtime integration)
  file(GLOB_RECURSE usrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_umockdev_test.cpp)
  if(NOT usrcs)
    continue()
  endif()
  if(TARGET horizon_umockdev_support)
    set(CMAKE_CROSSCOMPILING_EMULATOR ${UMOCKDEV_WRAPPER})
    if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")  # the preload library comes before the ASan runtime
      set(CMAKE_CROSSCOMPILING_EMULATOR env ASAN_OPTIONS=verify_asan_link_order=0 ${UMOCKDEV_WRAPPER})
    endif()
    # The integration ones fly a real-time loop through the emulation: alone, not beside another test.
    set(serial "")
    if(layer STREQUAL "integration")
      set(serial RUN_SERIAL TRUE)
    endif()
    horizon_test(test_${layer}_umockdev SOURCES ${usrcs} DEPS ${deps_${layer}} horizon_umockdev_support
                 LABELS ${layer}_umockdev PROPERTIES ${serial})
    unset(CMAKE_CROSSCOMPILING_EMULATOR)
  else()
    add_test(NAME test_${layer}_umockdev_skipped
             COMMAND sh -c "echo 'libumockdev / umockdev-wrapper not found: the emulated-device tests in tests/${layer}/*_umockdev_test.cpp were not built (tools/setup installs umockdev and libumockdev-dev)'; exit 77")
    set_tests_properties(test_${layer}_umockdev_skipped PROPERTIES SKIP_RETURN_CODE 77 LABELS ${layer}_umockdev)
  endif()
endforeach()

# Tests that run the horizon executable (CLI, pty, QEMU, daemon runs).
foreach(layer cli integration integration_umockdev)
  if(TARGET test_${layer})
    add_dependencies(test_${layer} horizon)
    target_compile_definitions(test_${layer} PRIVATE HORIZON_EXE="$<TARGET_FILE:horizon>")
  endif()
endforeach()

# Every subcommand against generated bad input (tests/badinput/badinput.py).
add_subdirectory(badinput)
# The live view (docs/view.md): a scripted bad-input client and fuzz against `horizon run --view`,
# and headless Chromium (DevTools protocol) against `horizon replay --view` of a real recording.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME view.bad_input
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/view_bad_input_test.py
                   --horizon $<TARGET_FILE:horizon>)
  add_test(NAME view.browser
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/view_browser_test.py
                   --horizon $<TARGET_FILE:horizon> --data ${PROJECT_SOURCE_DIR}/../shared/data
                   --screenshot ${PROJECT_BINARY_DIR}/view-screenshot.png)
  set_tests_properties(view.bad_input view.browser PROPERTIES LABELS "integration;view" TIMEOUT 180
                       SKIP_RETURN_CODE 77)
  # The daemon's helper threads (view server, trace writer) off the real-time reactor's CPU and priority.
  add_test(NAME integration.rt_threads
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integration/rt_threads_test.py
                   --horizon $<TARGET_FILE:horizon>)
  set_tests_properties(integration.rt_threads PROPERTIES LABELS "integration" TIMEOUT 90 SKIP_RETURN_CODE 77)
endif()

# STM32F405 firmware ELF for the QEMU integration tests (see firmware/).
include(${PROJECT_SOURCE_DIR}/firmware/cmake/HorizonFirmwareExternal.cmake)

# The install tree and the .deb, used as a user would (docs/building.md): both
# need only the horizon executable, built as part of every test build.
add_test(NAME install.tree
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION})
add_test(NAME install.deb
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check_deb.sh ${CMAKE_CPACK_COMMAND} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION})
# RUN_SERIAL: cpack and the install build the tree first; anything they relink (the Python module,
# the executable) must not be in use by another test at that moment ("file too short").
set_tests_properties(install.tree install.deb PROPERTIES LABELS install TIMEOUT 300 RUN_SERIAL TRUE)
set_tests_properties(install.deb PROPERTIES SKIP_RETURN_CODE 77)
