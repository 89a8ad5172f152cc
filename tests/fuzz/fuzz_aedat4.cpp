// tests/fuzz/fuzz_aedat4.cpp — libFuzzer target: the aedat4 reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kAedat4);
  return 0;
}
