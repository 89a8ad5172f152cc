// tests/fuzz/fuzz_aedat2.cpp — libFuzzer target: the aedat2 reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kAedat2);
  return 0;
}
