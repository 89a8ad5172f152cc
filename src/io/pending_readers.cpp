// src/io/pending_readers.cpp — temporary: formats not implemented yet report so.
#include <stdexcept>
#include "readers.hpp"
namespace horizon::io::detail {
std::unique_ptr<EventReader> make_aedat31_reader(std::unique_ptr<ByteSource>, const ReaderOptions&) { throw std::runtime_error("format reader not implemented yet"); }
std::unique_ptr<EventReader> make_rosbag1_reader(std::unique_ptr<ByteSource>, const ReaderOptions&) { throw std::runtime_error("format reader not implemented yet"); }
std::unique_ptr<EventReader> make_capture_reader(std::unique_ptr<ByteSource>, const ReaderOptions&) { throw std::runtime_error("format reader not implemented yet"); }
}
