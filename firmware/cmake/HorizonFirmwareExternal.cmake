# Included by the top-level tests/CMakeLists.txt: builds the STM32F405 firmware
# as an ExternalProject (its own toolchain) when arm-none-eabi-g++ is on PATH,
# and tells test_integration where the ELF is (HORIZON_FW_ELF). Without the
# cross compiler the QEMU tests skip with a message.
find_program(HORIZON_ARM_GXX arm-none-eabi-g++)
set(HORIZON_FW_BINARY_DIR ${PROJECT_BINARY_DIR}/firmware)
set(HORIZON_FW_ELF ${HORIZON_FW_BINARY_DIR}/horizon_fw.elf)
if(HORIZON_ARM_GXX)
  include(ExternalProject)
  ExternalProject_Add(horizon_firmware
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/firmware
    BINARY_DIR ${HORIZON_FW_BINARY_DIR}
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/firmware/cmake/arm-none-eabi.cmake
               -DCMAKE_BUILD_TYPE=MinSizeRel
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    BUILD_BYPRODUCTS ${HORIZON_FW_ELF})
  if(TARGET test_integration)
    add_dependencies(test_integration horizon_firmware)
  endif()
else()
  message(STATUS "arm-none-eabi-g++ not found: firmware not built, QEMU tests will skip")
endif()
if(TARGET test_integration)
  target_compile_definitions(test_integration PRIVATE HORIZON_FW_ELF="${HORIZON_FW_ELF}")
endif()
