// tests/fuzz/fuzz_aedat31.cpp — libFuzzer target: the aedat31 reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kAedat31);
  return 0;
}
