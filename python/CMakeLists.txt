# The Python module `horizon` (docs/python.md).
#
# Build tree: ${PROJECT_BINARY_DIR}/python/horizon/ holds the package (the pure
# Python part copied from python/horizon/, the extension horizon._horizon built
# next to it), so `PYTHONPATH=build/<preset>/python python3 -c "import horizon"`
# works without installing. `cmake --install` puts the same package into
# HORIZON_PYTHON_INSTALL_DIR under the prefix, a directory /usr/bin/python3
# searches for both /usr and /usr/local.
set(HORIZON_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/horizon)

# The layer libraries are linked into the module (a shared object) as well as the
# executables, so they are compiled position-independent; -fno-semantic-interposition
# keeps GCC inlining within a library as without -fPIC, so the executables stay as
# fast. Only the libraries: the executables and tests keep their flags.
get_property(horizon_src_targets DIRECTORY ${PROJECT_SOURCE_DIR}/src PROPERTY BUILDSYSTEM_TARGETS)
foreach(t ${horizon_src_targets})
  get_target_property(type ${t} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
      set_property(TARGET ${t} APPEND PROPERTY COMPILE_OPTIONS -fno-semantic-interposition)
    endif()
  endif()
endforeach()

file(GLOB horizon_python_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# horizon.simulate() builds its settings with the same code as `horizon sim` (the
# [sim] TOML loader and the flag checks of src/cli), compiled in rather than copied.
pybind11_add_module(horizon_python MODULE ${horizon_python_srcs} ${PROJECT_SOURCE_DIR}/src/cli/sim_config.cpp)
target_include_directories(horizon_python PRIVATE ${PROJECT_SOURCE_DIR}/src/cli)
target_link_libraries(horizon_python PRIVATE horizon::runtime horizon_warnings)
set_target_properties(horizon_python PROPERTIES
  OUTPUT_NAME _horizon
  LIBRARY_OUTPUT_DIRECTORY ${HORIZON_PYTHON_PACKAGE_DIR})
# A sanitizer build instruments the module too; it needs the sanitizer runtimes linked
# (the interpreter is not instrumented; tests/python preloads the ASan runtime).
string(REGEX MATCHALL "-fsanitize=[^ ]+" horizon_python_sanitizers "${CMAKE_CXX_FLAGS}")
if(horizon_python_sanitizers)
  target_link_options(horizon_python PRIVATE ${horizon_python_sanitizers})
endif()
# pybind11's headers trip the project's stricter warnings; they are system headers here.
target_include_directories(horizon_python SYSTEM PRIVATE ${pybind11_INCLUDE_DIRS})

# The pure Python part of the package, copied into the build tree whenever it changes.
file(GLOB horizon_python_files CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/horizon/*.py ${CMAKE_CURRENT_SOURCE_DIR}/horizon/*.pyi
  ${CMAKE_CURRENT_SOURCE_DIR}/horizon/py.typed)
set(horizon_python_copies "")
foreach(f ${horizon_python_files})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${HORIZON_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${HORIZON_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${f} COMMENT "horizon Python package: ${name}")
  list(APPEND horizon_python_copies ${HORIZON_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(horizon_python_files ALL DEPENDS ${horizon_python_copies})
add_dependencies(horizon_python horizon_python_files)

set(HORIZON_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where `cmake --install` puts the horizon package, relative to the prefix (default: a directory \
/usr/bin/python3 searches under /usr and /usr/local)")
install(TARGETS horizon_python LIBRARY DESTINATION ${HORIZON_PYTHON_INSTALL_DIR}/horizon COMPONENT python)
install(FILES ${horizon_python_files} DESTINATION ${HORIZON_PYTHON_INSTALL_DIR}/horizon COMPONENT python)

if(HORIZON_BUILD_TESTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${PROJECT_BINARY_DIR}/tests/python)
endif()
