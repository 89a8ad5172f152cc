// src/io/compression.hpp — internal: LZ4 frame / zstd / bzip2 helpers with output caps.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace horizon::io::detail {

/// Hard cap on any decompressed packet/chunk, so corrupt input cannot exhaust memory.
inline constexpr std::size_t kMaxDecompressedBytes = std::size_t{256} << 20;

/// Decompress one LZ4 frame (magic 0x184D2204). On failure returns false and sets `why`.
bool lz4_frame_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why);
/// Decompress one zstd frame.
bool zstd_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why);
/// Decompress bzip2 data whose decompressed size is known.
bool bz2_decompress(std::span<const std::byte> in, std::size_t size, std::vector<std::byte>& out, std::string& why);

void lz4_frame_compress(std::span<const std::byte> in, std::vector<std::byte>& out, int level = 0);
void zstd_compress(std::span<const std::byte> in, std::vector<std::byte>& out, int level = 3);

}  // namespace horizon::io::detail
