// tests/fuzz/fuzz_capture.cpp — libFuzzer target: the capture reader on arbitrary bytes.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kCapture);
  return 0;
}
