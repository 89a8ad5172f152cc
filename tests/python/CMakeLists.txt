# pytest suite of the Python module (docs/python.md): one CTest test per test file,
# run by the interpreter the module is built for, against the build tree's package
# and `horizon` executable. Label "python".
#
# In a sanitizer build the module needs the ASan runtime loaded before the
# interpreter (which is not instrumented): LD_PRELOAD of the compiler's libasan and
# libstdc++, leak checking off (the interpreter keeps its allocations at exit by design).
file(GLOB horizon_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
set(horizon_python_env
  "PYTHONPATH=${HORIZON_PYTHON_PACKAGE_DIR}/.."
  "HORIZON_EXE=$<TARGET_FILE:horizon>"
  "HORIZON_SHARED_DATA_DIR=${PROJECT_SOURCE_DIR}/../shared/data"
  "MPLBACKEND=Agg"
  "PYTHONDONTWRITEBYTECODE=1")
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE horizon_libasan OUTPUT_STRIP_TRAILING_WHITESPACE)
  # libstdc++ too: ASan intercepts __cxa_throw by looking the real one up when it starts,
  # and the interpreter does not link libstdc++, so without it the first C++ exception
  # thrown in the module stops the process ("CHECK failed: ... real___cxa_throw").
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6
                  OUTPUT_VARIABLE horizon_libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND horizon_python_env "LD_PRELOAD=${horizon_libasan}:${horizon_libstdcxx}"
       "ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:halt_on_error=1")
endif()
foreach(test_file ${horizon_python_tests})
  get_filename_component(name ${test_file} NAME_WE)
  string(REPLACE "test_" "" name ${name})
  add_test(NAME python.${name}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider --rootdir=${CMAKE_CURRENT_SOURCE_DIR}
                   --basetemp=${CMAKE_CURRENT_BINARY_DIR}/tmp_${name} ${test_file}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${name} PROPERTIES LABELS python ENVIRONMENT "${horizon_python_env}" TIMEOUT 300)
endforeach()
