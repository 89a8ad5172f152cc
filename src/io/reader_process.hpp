// src/io/reader_process.hpp — internal: a reader whose decoding runs in a helper process.
//
// Some formats are decoded by a third-party library that horizon cannot mend (libhdf5: a
// damaged file can make it divide by zero or read through a null pointer). Such a reader runs
// in a helper, a child process: the child opens the file with the in-process reader and streams everything it reports
// (the header, each batch, the counters and errors) over a pipe; the parent is an ordinary EventReader that replays it.
// If the library crashes or stops making progress, only the child dies and the file is refused with an error naming the
// signal and what the child was doing. A helper that answered a whole file is kept for the next one.
// docs/recordings.md, "Bad input".
#pragma once

#include <memory>

#include "horizon/io/event_reader.hpp"

namespace horizon::io::detail {

using InProcessReaderFactory = std::unique_ptr<EventReader> (*)(std::unique_ptr<ByteSource>, const ReaderOptions&);

struct HelperProcessOptions {
  const char* library = "the decoder";  ///< named in errors: "libhdf5 crashed ..."
  void (*prepare)() = nullptr;          ///< run in the parent before the fork (library set-up)
  int stall_timeout_ms = 60'000;        ///< no message from the child for this long: it is killed
};

/// A reader of `src` decoding with `make` in a helper process (format `f`). Header errors of
/// the in-process reader are thrown here with the same message; a crash of the child while it
/// opens the file throws InputError naming the signal.
std::unique_ptr<EventReader> make_reader_in_helper(InProcessReaderFactory make, std::unique_ptr<ByteSource> src,
                                                   const ReaderOptions& o, Format f, const HelperProcessOptions& h);

/// Stops the helpers kept for the next file (tests: then no child of this process is left).
void stop_idle_helpers();

/// In a helper process: what the decoder is about to do ("opening dataset /events/x"), named in
/// the parent's error if the child crashes there. Costs a string copy into shared memory; does
/// nothing outside a helper process.
void helper_step(const char* what, const char* name = "") noexcept;

}  // namespace horizon::io::detail
