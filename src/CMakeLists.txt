# One library per layer, lowest first; DEPS encode the allowed arrows of
# docs/architecture.md (A -> B: A may include B).
horizon_layer(events)
horizon_layer(protocol)
horizon_layer(estimate DEPS horizon::events Eigen3::Eigen)
horizon_layer(control DEPS horizon::protocol)

# Flight-controller firmware core, built for the host too (tests, simulator).
file(GLOB_RECURSE fwcore_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/firmware/core/*.cpp)
if(fwcore_srcs)
  add_library(horizon_fwcore STATIC ${fwcore_srcs})
  target_include_directories(horizon_fwcore PUBLIC ${PROJECT_SOURCE_DIR}/firmware/core/include ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(horizon_fwcore PUBLIC horizon::protocol PRIVATE horizon_warnings)
else()
  add_library(horizon_fwcore INTERFACE)
  target_include_directories(horizon_fwcore INTERFACE ${PROJECT_SOURCE_DIR}/firmware/core/include ${PROJECT_SOURCE_DIR}/include)
endif()
add_library(horizon::fwcore ALIAS horizon_fwcore)

horizon_layer(sim DEPS horizon::events horizon::control horizon::protocol horizon::fwcore)
horizon_layer(io DEPS horizon::events horizon::protocol PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::SQLITE3 BZip2::BZip2
  PkgConfig::HDF5)
horizon_layer(analysis DEPS Eigen3::Eigen)

set(runtime_deps horizon::events horizon::estimate horizon::control horizon::protocol
  horizon::sim horizon::io horizon::analysis Boost::headers spdlog::spdlog fmt::fmt
  PkgConfig::LIBUSB PkgConfig::TOMLPP PkgConfig::SYSTEMD nlohmann_json::nlohmann_json Threads::Threads)
if(HORIZON_IO_URING)
  list(APPEND runtime_deps PkgConfig::LIBURING)
endif()
horizon_layer(runtime DEPS ${runtime_deps})
if(HORIZON_IO_URING)
  target_compile_definitions(horizon_runtime PUBLIC BOOST_ASIO_HAS_IO_URING BOOST_ASIO_DISABLE_EPOLL HORIZON_IO_URING=1)
endif()

# The live view (docs/view.md): a web server above the runtime, its page embedded at build time.
set(view_page index.html view.js view.css)
list(JOIN view_page "," view_page_csv)
set(view_page_paths ${view_page})
list(TRANSFORM view_page_paths PREPEND ${PROJECT_SOURCE_DIR}/src/view/page/)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/view_page_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/view_page_assets.cpp
          -DDIR=${PROJECT_SOURCE_DIR}/src/view/page -DFILES=${view_page_csv} -P ${PROJECT_SOURCE_DIR}/src/view/embed.cmake
  DEPENDS ${view_page_paths} ${PROJECT_SOURCE_DIR}/src/view/embed.cmake
  COMMENT "Embedding the live view's page"
  VERBATIM)
horizon_layer(view DEPS horizon::runtime Boost::headers fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
target_sources(horizon_view PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/view_page_assets.cpp)
target_include_directories(horizon_view PRIVATE ${PROJECT_SOURCE_DIR}/src/view)

file(GLOB_RECURSE cli_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(horizon ${cli_srcs})
target_link_libraries(horizon PRIVATE horizon::runtime horizon::view CLI11::CLI11 horizon_warnings)
set_target_properties(horizon PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

include(HorizonInstall)   # install rules, data staged beside the executable
