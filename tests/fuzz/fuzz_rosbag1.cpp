// tests/fuzz/fuzz_rosbag1.cpp — libFuzzer target: the rosbag1 reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kRosBag1);
  return 0;
}
