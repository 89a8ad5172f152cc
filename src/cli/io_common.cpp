// src/cli/io_common.cpp — shared io CLI helpers.
#include "io_common.hpp"

#include <stdexcept>

#include "horizon/error.hpp"

namespace horizon::cli {

io::ReaderOptions reader_options(const std::string& format, bool keep_going) {
  io::ReaderOptions o;
  o.keep_going = keep_going;
  if (!format.empty()) {
    const auto f = io::parse_format(format);
    if (!f)
      throw UsageError(
          "--format " + format +
          ": expected one of aedat2, aedat3, aedat4, text, rosbag1, rosbag2, mcap, evt2, evt3, dat, hdf5, capture");
    o.format = *f;
  }
  return o;
}

}  // namespace horizon::cli
