// src/io/compression.cpp — LZ4 frame / zstd / bzip2 wrappers.
#include "compression.hpp"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <memory>
#include <new>
#include <stdexcept>

namespace horizon::io::detail {

namespace {

/// Grows `out` (doubling, up to the cap) when `produced` has filled it; false at the cap.
bool grow(std::vector<std::byte>& out, std::size_t produced) {
  if (produced < out.size()) return true;
  if (out.size() >= kMaxDecompressedBytes) return false;
  out.resize(std::min(std::max<std::size_t>(out.size() * 2, 1 << 16), kMaxDecompressedBytes));
  return true;
}

}  // namespace

struct ZstdDecoder::Ctx {
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~Ctx() { ZSTD_freeDCtx(d); }
};

ZstdDecoder::ZstdDecoder() : ctx_(std::make_unique<Ctx>()) {
  if (!ctx_->d) throw std::bad_alloc();
}
ZstdDecoder::~ZstdDecoder() = default;

bool ZstdDecoder::decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::size_t& size,
                             std::string& why, std::size_t expected) {
  size = 0;
  ZSTD_DCtx* d = ctx_->d;
  // A previous failure may have left the context mid-frame.
  ZSTD_DCtx_reset(d, ZSTD_reset_session_only);
  if (expected > 0 && expected <= kMaxDecompressedBytes) {
    // Only the first frame, as the streaming path below (trailing bytes are ignored).
    const std::size_t frame = ZSTD_findFrameCompressedSize(in.data(), in.size());
    if (!ZSTD_isError(frame)) {
      if (out.size() < expected) out.resize(expected);
      const std::size_t r = ZSTD_decompressDCtx(d, out.data(), expected, in.data(), frame);
      if (ZSTD_isError(r)) {
        why = std::string("a valid zstd frame (") + ZSTD_getErrorName(r) + ")";
        return false;
      }
      size = r;
      return true;
    }
    // Incomplete or damaged frame: the streaming path gives the precise reason.
  }
  ZSTD_inBuffer ib{in.data(), in.size(), 0};
  std::size_t produced = 0;
  if (out.size() < std::max<std::size_t>(in.size() * 4, 1 << 16))
    out.resize(std::min(std::max<std::size_t>(in.size() * 4, 1 << 16), kMaxDecompressedBytes));
  for (;;) {
    if (!grow(out, produced)) {
      why = "zstd frame decompressing to at most 256 MiB";
      return false;
    }
    ZSTD_outBuffer ob{out.data() + produced, out.size() - produced, 0};
    const std::size_t r = ZSTD_decompressStream(d, &ob, &ib);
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
  size = produced;
  return true;
}

struct Lz4FrameDecoder::Ctx {
  LZ4F_dctx* d = nullptr;
  ~Ctx() {
    if (d) LZ4F_freeDecompressionContext(d);
  }
};

Lz4FrameDecoder::Lz4FrameDecoder() : ctx_(std::make_unique<Ctx>()) {
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx_->d, LZ4F_VERSION))) throw std::bad_alloc();
}
Lz4FrameDecoder::~Lz4FrameDecoder() = default;

bool Lz4FrameDecoder::decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::size_t& size,
                                 std::string& why) {
  size = 0;
  LZ4F_dctx* ctx = ctx_->d;
  LZ4F_resetDecompressionContext(ctx);  // a previous failure may have left it mid-frame
  std::size_t pos = 0;
  std::size_t produced = 0;
  if (out.size() < std::max<std::size_t>(in.size() * 4, 1 << 16))
    out.resize(std::min(std::max<std::size_t>(in.size() * 4, 1 << 16), kMaxDecompressedBytes));
  for (;;) {
    if (!grow(out, produced)) {
      why = "LZ4 frame decompressing to at most 256 MiB";
      return false;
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
  size = produced;
  return true;
}

bool lz4_frame_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  Lz4FrameDecoder d;
  std::size_t n = 0;
  out.clear();
  const bool ok = d.decompress(in, out, n, why);
  out.resize(ok ? n : 0);
  return ok;
}

bool zstd_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  ZstdDecoder d;
  std::size_t n = 0;
  out.clear();
  const bool ok = d.decompress(in, out, n, why);
  out.resize(ok ? n : 0);
  return ok;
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
