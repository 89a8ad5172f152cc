# tests/<layer>/ mirrors src/<layer>/; one GoogleTest executable per folder.
set(all_layers horizon::runtime horizon::sim horizon::io horizon::analysis
  horizon::estimate horizon::control horizon::protocol horizon::events horizon::fwcore)

foreach(layer events estimate control protocol sim io analysis runtime cli firmware)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  horizon_test(test_${layer} SOURCES ${srcs} DEPS ${all_layers} LABELS ${layer})
endforeach()

# Integration tests (pty, QEMU, daemon runs) need the horizon executable.
file(GLOB_RECURSE integ_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp)
horizon_test(test_integration SOURCES ${integ_srcs} DEPS ${all_layers} LABELS integration)
if(TARGET test_integration)
  add_dependencies(test_integration horizon)
  target_compile_definitions(test_integration PRIVATE HORIZON_EXE="$<TARGET_FILE:horizon>")
endif()
foreach(layer cli)
  if(TARGET test_${layer})
    add_dependencies(test_${layer} horizon)
    target_compile_definitions(test_${layer} PRIVATE HORIZON_EXE="$<TARGET_FILE:horizon>")
  endif()
endforeach()
