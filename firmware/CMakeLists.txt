# horizon flight-controller firmware for the STM32F405 (its own CMake project).
#   cmake --preset stm32f405 && cmake --build --preset stm32f405
# or: cmake -S firmware -B build/fw-arm -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake
# Produces horizon_fw.elf, horizon_fw.bin and prints arm-none-eabi-size.
cmake_minimum_required(VERSION 3.25)
if(NOT CMAKE_TOOLCHAIN_FILE)
  set(CMAKE_TOOLCHAIN_FILE ${CMAKE_CURRENT_LIST_DIR}/cmake/arm-none-eabi.cmake)
endif()
project(horizon_firmware VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel)
endif()

set(HORIZON_ROOT ${CMAKE_CURRENT_LIST_DIR}/..)
file(GLOB core_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/core/*.cpp)
file(GLOB board_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/board/*.cpp)

set(mcu_flags -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
add_executable(horizon_fw ${core_srcs} ${board_srcs})
set_target_properties(horizon_fw PROPERTIES SUFFIX ".elf")
target_include_directories(horizon_fw PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/core/include ${CMAKE_CURRENT_LIST_DIR}/board ${HORIZON_ROOT}/include)
target_compile_options(horizon_fw PRIVATE ${mcu_flags}
  -ffreestanding -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit
  -ffunction-sections -fdata-sections
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wold-style-cast -Werror)
target_link_options(horizon_fw PRIVATE ${mcu_flags}
  -nostartfiles --specs=nano.specs --specs=nosys.specs
  -T${CMAKE_CURRENT_LIST_DIR}/board/stm32f405.ld
  -Wl,--gc-sections -Wl,-Map=$<TARGET_FILE_DIR:horizon_fw>/horizon_fw.map -Wl,--print-memory-usage)
set_target_properties(horizon_fw PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/board/stm32f405.ld)
add_custom_command(TARGET horizon_fw POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:horizon_fw> $<TARGET_FILE_DIR:horizon_fw>/horizon_fw.bin
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:horizon_fw>
  COMMENT "horizon_fw.bin + size")
