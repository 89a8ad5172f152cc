// tests/fuzz/fuzz_evt3.cpp — libFuzzer target: the evt3 reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kEvt3);
  return 0;
}
