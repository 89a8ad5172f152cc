# tests/badinput — every subcommand against generated bad input (badinput.py; docs/building.md).
#
# make_inputs writes one small file of every format horizon reads (the generator of
# the fuzz seeds, tests/fuzz/make_corpus.cpp, built here for the normal test build);
# badinput.py cuts, scrambles and misnames them and runs the table of cases. One
# CTest test per group, so `ctest -j2` runs two groups at once.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  add_test(NAME badinput_skipped COMMAND sh -c "echo 'python3 not found: tests/badinput not run'; exit 77")
  set_tests_properties(badinput_skipped PROPERTIES SKIP_RETURN_CODE 77 LABELS badinput)
  return()
endif()

add_executable(badinput_make_inputs ${PROJECT_SOURCE_DIR}/tests/fuzz/make_corpus.cpp)
target_link_libraries(badinput_make_inputs PRIVATE horizon::io horizon::test_support horizon_warnings)

# Under ASan a group takes several times longer (the files group about 15 min on 2 loaded
# cores, its slowest case 10 s): longer limits there, so a slow case is not read as a hang.
set(badinput_case_timeout 20)
set(badinput_group_timeout 300)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  set(badinput_case_timeout 120)
  set(badinput_group_timeout 2400)
endif()
foreach(group files formats paths options coverage)
  add_test(NAME badinput.${group}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/badinput.py --horizon $<TARGET_FILE:horizon>
                   --make-inputs $<TARGET_FILE:badinput_make_inputs> --work ${CMAKE_CURRENT_BINARY_DIR}/${group}
                   --data ${PROJECT_SOURCE_DIR}/../shared/data --group ${group} --timeout ${badinput_case_timeout})
  set_tests_properties(badinput.${group} PROPERTIES LABELS badinput TIMEOUT ${badinput_group_timeout})
endforeach()
