// tests/fuzz/fuzz_hdf5.cpp — libFuzzer target: the hdf5 reader on arbitrary bytes.
#include <cstdlib>

#include "fuzz_reader_common.hpp"
#include "io/readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  horizon::fuzz::run_reader(data, size, horizon::io::Format::kHdf5);
#ifdef HORIZON_LIBFUZZER
  // libhdf5 divided by zero on this input: the reader refused it (the guard of hdf5_reader.cpp),
  // and libhdf5's state is unknown now, so the process refuses every later HDF5 input. Under
  // libFuzzer the process ends here instead (-fork=N -ignore_crashes=1 goes on in a fresh one);
  // the replay of the committed corpus only checks that the input is refused, not a crash.
  if (horizon::io::detail::hdf5_library_faulted()) std::abort();
#endif
  return 0;
}
