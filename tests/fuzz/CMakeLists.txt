# tests/fuzz — libFuzzer targets and the replay of their corpora (docs/building.md, "Fuzzing").
#
# Every fuzz_<name>.cpp defines LLVMFuzzerTestOneInput; one horizon_fuzz_target()
# line at the end of this file registers it, with the libraries it needs, for
# both kinds of build:
#  * HORIZON_FUZZ (preset `fuzz`, clang): the libFuzzer executable fuzz_<name>,
#    and a short run of it as the CTest test fuzz_short_<name>
#    (`cmake --preset fuzz && cmake --build --preset fuzz && ctest --preset fuzz`),
#    seeded from the generated seeds (fuzz_make_corpus) and corpus/<name>/,
#    with the libFuzzer dictionary <name>.dict when there is one.
#  * the normal test build (any compiler, no libFuzzer): fuzz_replay_<name>
#    (the same fuzz_<name>.cpp + replay_main.cpp) and the CTest test
#    fuzz_replay.<name>, which feeds every file of the committed, minimised
#    corpus/<name>/ to the same entry point. Every target with a committed
#    corpus is replayed; one without corpus/<name>/ is not.

set(horizon_libfuzzer OFF)
if(HORIZON_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(horizon_libfuzzer ON)
  else()
    message(WARNING "HORIZON_FUZZ needs clang (libFuzzer); fuzz targets skipped")
  endif()
endif()

if(horizon_libfuzzer)
  # The code under test lives in the libraries, not in the fuzz_*.cpp harnesses: give them
  # libFuzzer's coverage instrumentation too (without it the fuzzer only sees the harness's
  # own edges and mutates blindly). Only in this fuzz-only build tree.
  foreach(lib horizon_events horizon_protocol horizon_io horizon_fwcore horizon_runtime)
    if(TARGET ${lib})
      get_target_property(lib_type ${lib} TYPE)
      if(lib_type STREQUAL "STATIC_LIBRARY")
        target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
      endif()
    endif()
  endforeach()

  set(HORIZON_FUZZ_SECONDS 3 CACHE STRING "seconds per fuzz target in the short ctest run")
  set(corpus_dir ${CMAKE_CURRENT_BINARY_DIR}/corpus)

  add_executable(fuzz_make_corpus make_corpus.cpp)
  target_link_libraries(fuzz_make_corpus PRIVATE horizon::io horizon::test_support horizon_warnings)

  add_custom_target(fuzz_all)
  add_test(NAME fuzz_corpus COMMAND fuzz_make_corpus ${corpus_dir} ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(fuzz_corpus PROPERTIES FIXTURES_SETUP fuzz_corpus LABELS fuzz)
  add_dependencies(fuzz_all fuzz_make_corpus)
endif()

# horizon_fuzz_target(<name> <libraries...>): see the top of this file.
function(horizon_fuzz_target name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  set(committed ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  # <name>.lsan: LeakSanitizer suppressions for leaks inside a third-party library (see the file).
  set(lsan)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.lsan)
    set(lsan ";LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/${name}.lsan:print_suppressions=0")
  endif()
  if(horizon_libfuzzer)
    add_executable(fuzz_${name} ${src})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN} horizon_warnings)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${name})
    # The first corpus directory is libFuzzer's writable one (in the build tree).
    file(MAKE_DIRECTORY ${corpus_dir}/${name})
    set(seeds ${corpus_dir}/${name})
    if(IS_DIRECTORY ${committed})
      list(APPEND seeds ${committed})
    endif()
    set(dict)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
      set(dict -dict=${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
    endif()
    add_test(NAME fuzz_short_${name}
             COMMAND fuzz_${name} -max_total_time=${HORIZON_FUZZ_SECONDS} -rss_limit_mb=2048 -timeout=20
                     -print_final_stats=1 ${dict} ${seeds})
    # UBSan recovers by default (the preset has no -fno-sanitize-recover): make a report fatal.
    set_tests_properties(fuzz_short_${name} PROPERTIES FIXTURES_REQUIRED fuzz_corpus LABELS fuzz TIMEOUT 120
                         ENVIRONMENT "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1${lsan}")
  endif()
  if(HORIZON_BUILD_TESTS)
    file(GLOB committed_files CONFIGURE_DEPENDS ${committed}/*)
    if(committed_files)
      add_executable(fuzz_replay_${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
      target_link_libraries(fuzz_replay_${name} PRIVATE ${ARGN} horizon_warnings)
      add_test(NAME fuzz_replay.${name} COMMAND fuzz_replay_${name} ${committed})
      set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz_replay TIMEOUT 120
                           ENVIRONMENT "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1${lsan}")
    endif()
  endif()
endfunction()

# One line per target: name (fuzz_<name>.cpp, corpus/<name>/) and the libraries it links.
horizon_fuzz_target(davis_wire horizon::io horizon::test_support)
horizon_fuzz_target(aedat2 horizon::io horizon::test_support)
horizon_fuzz_target(aedat31 horizon::io horizon::test_support)
horizon_fuzz_target(aedat4 horizon::io horizon::test_support)
horizon_fuzz_target(ecd horizon::io horizon::test_support)
horizon_fuzz_target(rosbag1 horizon::io horizon::test_support)
horizon_fuzz_target(rosbag2 horizon::io horizon::test_support)
horizon_fuzz_target(evt2 horizon::io horizon::test_support)
horizon_fuzz_target(evt3 horizon::io horizon::test_support)
horizon_fuzz_target(capture horizon::io horizon::test_support)
horizon_fuzz_target(mcap horizon::io horizon::test_support)
horizon_fuzz_target(dat horizon::io horizon::test_support)
horizon_fuzz_target(hdf5 horizon::io horizon::test_support)
horizon_fuzz_target(event_packet horizon::io horizon::test_support)
horizon_fuzz_target(frame_parser horizon::protocol)
horizon_fuzz_target(fw_core horizon::fwcore)
horizon_fuzz_target(config horizon::runtime)
horizon_fuzz_target(trace horizon::runtime)
