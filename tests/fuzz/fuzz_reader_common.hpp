// tests/fuzz/fuzz_reader_common.hpp — drive one EventReader over fuzzer bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>

#include "horizon/io/event_reader.hpp"

namespace horizon::fuzz {

/// Opens the bytes as `format` (header errors are expected and fine) and reads
/// to the end, alternately strict and keep-going, checking basic invariants.
inline void run_reader(const std::uint8_t* data, std::size_t size, io::Format format) {
  for (bool keep_going : {false, true}) {
    io::ReaderOptions o;
    o.format = format;
    o.keep_going = keep_going;
    o.batch_events = 4096;
    try {
      auto src = std::make_unique<io::MemorySource>(
          std::span<const std::byte>(reinterpret_cast<const std::byte*>(data), size), "fuzz-input");
      auto r = io::open_reader(std::move(src), o);
      io::Batch b;
      for (int i = 0; i < 100000; ++i) {
        const auto st = r->next(b);
        if (st != io::ReadStatus::kOk) break;
        if (r->info().geometry_known)
          for (const auto& e : b.events)
            // AEDAT 2.0 and ECD text may only assume their size; they keep such events by design.
            if (!r->info().geometry.contains(e.x, e.y) && format != io::Format::kAedat2 &&
                format != io::Format::kEcdText)
              __builtin_trap();
      }
      for (const auto& e : r->errors())
        if (e.offset > size) __builtin_trap();  // an error must point inside the input
    } catch (const std::runtime_error&) {
      // Invalid header: reported as an exception naming the offset, by contract.
    }
  }
}

}  // namespace horizon::fuzz
