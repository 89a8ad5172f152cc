// tests/fuzz/fuzz_hdf5.cpp — libFuzzer target: the hdf5 reader on arbitrary bytes.
//
// The reader decodes in a helper process (src/io/reader_process.hpp), so an input that crashes
// libhdf5 ends that child and is refused, and this process goes on. The child's coverage is not
// seen by libFuzzer: the target checks the reader as users run it (every input read or refused,
// never a crash, a hang or a leak here) on a corpus grown by earlier in-process runs.
#include "fuzz_reader_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kHdf5);
  return 0;
}
