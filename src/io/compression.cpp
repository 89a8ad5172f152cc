// src/io/compression.cpp — LZ4 frame / zstd / bzip2 wrappers.
#include "compression.hpp"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <memory>
#include <stdexcept>

namespace horizon::io::detail {

bool lz4_frame_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  out.clear();
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
    why = "LZ4 context";
    return false;
  }
  std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(ctx, LZ4F_freeDecompressionContext);
  std::size_t pos = 0;
  std::size_t produced = 0;
  out.resize(std::max<std::size_t>(in.size() * 4, 1 << 16));
  for (;;) {
    if (produced == out.size()) {
      if (out.size() >= kMaxDecompressedBytes) {
        why = "LZ4 frame decompressing to at most 256 MiB";
        return false;
      }
      out.resize(std::min(out.size() * 2, kMaxDecompressedBytes));
    }
    std::size_t dst = out.size() - produced;
    std::size_t src = in.size() - pos;
    const std::size_t r = LZ4F_decompress(ctx, out.data() + produced, &dst, in.data() + pos, &src, nullptr);
    if (LZ4F_isError(r)) {
      why = std::string("a valid LZ4 frame (") + LZ4F_getErrorName(r) + ")";
      return false;
    }
    pos += src;
    produced += dst;
    if (r == 0) break;  // frame complete
    if (pos >= in.size() && dst == 0) {
      why = "a complete LZ4 frame (input ended inside it)";
      return false;
    }
  }
  out.resize(produced);
  return true;
}

bool zstd_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  out.clear();
  std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  ZSTD_inBuffer ib{in.data(), in.size(), 0};
  std::size_t produced = 0;
  out.resize(std::max<std::size_t>(in.size() * 4, 1 << 16));
  for (;;) {
    if (produced == out.size()) {
      if (out.size() >= kMaxDecompressedBytes) {
        why = "zstd frame decompressing to at most 256 MiB";
        return false;
      }
      out.resize(std::min(out.size() * 2, kMaxDecompressedBytes));
    }
    ZSTD_outBuffer ob{out.data() + produced, out.size() - produced, 0};
    const std::size_t r = ZSTD_decompressStream(ctx.get(), &ob, &ib);
    if (ZSTD_isError(r)) {
      why = std::string("a valid zstd frame (") + ZSTD_getErrorName(r) + ")";
      return false;
    }
    produced += ob.pos;
    if (r == 0) break;
    if (ib.pos >= ib.size && ob.pos < ob.size) {
      why = "a complete zstd frame (input ended inside it)";
      return false;
    }
  }
  out.resize(produced);
  return true;
}

bool bz2_decompress(std::span<const std::byte> in, std::size_t size, std::vector<std::byte>& out, std::string& why) {
  if (size > kMaxDecompressedBytes) {
    why = "a bzip2 chunk of at most 256 MiB";
    return false;
  }
  out.resize(size);
  auto dst_len = static_cast<unsigned int>(size);
  // bzlib takes non-const pointers but does not modify the source.
  const int r = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &dst_len,
                                           const_cast<char*>(reinterpret_cast<const char*>(in.data())),
                                           static_cast<unsigned int>(in.size()), 0, 0);
  if (r != BZ_OK || dst_len != size) {
    why = "valid bzip2 data of " + std::to_string(size) + " bytes (bzlib error " + std::to_string(r) + ")";
    return false;
  }
  return true;
}

void lz4_frame_compress(std::span<const std::byte> in, std::vector<std::byte>& out, int level) {
  LZ4F_preferences_t prefs{};
  prefs.compressionLevel = level;
  prefs.frameInfo.contentSize = in.size();
  out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("LZ4 compression failed: ") + LZ4F_getErrorName(n));
  out.resize(n);
}

void zstd_compress(std::span<const std::byte> in, std::vector<std::byte>& out, int level) {
  out.resize(ZSTD_compressBound(in.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), level);
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
}

}  // namespace horizon::io::detail
