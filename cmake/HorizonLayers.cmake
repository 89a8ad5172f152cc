# Helpers that keep one library per layer (see docs/architecture.md).
#
# horizon_layer(<layer> DEPS <targets...>) builds every src/<layer>/**/*.cpp into
# horizon_<layer> (an INTERFACE library while the layer is header-only) with
# include/ public, and aliases it as horizon::<layer>.

add_library(horizon_warnings INTERFACE)
target_compile_options(horizon_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  $<$<BOOL:${HORIZON_WERROR}>:-Werror>)

function(horizon_layer name)
  cmake_parse_arguments(L "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(srcs)
    add_library(horizon_${name} STATIC ${srcs})
    target_include_directories(horizon_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(horizon_${name} PUBLIC ${L_DEPS} PRIVATE horizon_warnings)
  else()
    add_library(horizon_${name} INTERFACE)
    target_include_directories(horizon_${name} INTERFACE ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(horizon_${name} INTERFACE ${L_DEPS})
  endif()
  add_library(horizon::${name} ALIAS horizon_${name})
endfunction()

# horizon_test(<name> SOURCES <files...> DEPS <targets...> [LABELS ...] [PROPERTIES ...])
# adds one GoogleTest executable and registers its tests with CTest (PROPERTIES: extra
# CTest properties for every test in it, e.g. RUN_SERIAL TRUE).
function(horizon_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS;PROPERTIES" ${ARGN})
  if(NOT T_SOURCES)
    return()
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} horizon::test_support GTest::gtest GTest::gmock GTest::gtest_main horizon_warnings)
  target_compile_definitions(${name} PRIVATE
    HORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HORIZON_BINARY_DIR="${PROJECT_BINARY_DIR}"
    HORIZON_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}" ${T_PROPERTIES})
endfunction()
