// src/cli/io_common.hpp — option parsing shared by `horizon info|convert|replay`.
#pragma once

#include <string>

#include "horizon/io/event_reader.hpp"

namespace horizon::cli {

/// Reader options from the common flags; throws std::runtime_error on an unknown --format.
io::ReaderOptions reader_options(const std::string& format, bool keep_going);

}  // namespace horizon::cli
