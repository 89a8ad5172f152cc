// src/io/compression.cpp — LZ4 frame / zstd / bzip2 wrappers.
#include "compression.hpp"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <algorithm>
#include <memory>
#include <new>
#include <stdexcept>

#include "horizon/error.hpp"

namespace horizon::io::detail {

namespace {

/// Doubles `out` (keeping `produced` bytes, up to the cap) when it is full; false at the cap.
bool grow_full(ByteBuffer& out, std::size_t produced) {
  if (produced < out.capacity()) return true;
  if (out.capacity() >= kMaxDecompressedBytes) return false;
  out.grow(std::min(std::max<std::size_t>(out.capacity() * 2, 1 << 16), kMaxDecompressedBytes), produced);
  return true;
}

/// First guess for an unknown output size.
void initial_size(ByteBuffer& out, std::size_t in_size) {
  out.grow(std::min(std::max<std::size_t>(in_size * 4, 1 << 16), kMaxDecompressedBytes));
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

bool ZstdDecoder::decompress(std::span<const std::byte> in, ByteBuffer& out, std::size_t& size, std::string& why,
                             std::size_t expected) {
  size = 0;
  ZSTD_DCtx* d = ctx_->d;
  ZSTD_DCtx_reset(d, ZSTD_reset_session_only);  // a previous failure may have left it mid-frame
  if (expected == 0) {
    const auto content = ZSTD_getFrameContentSize(in.data(), in.size());
    if (content != ZSTD_CONTENTSIZE_UNKNOWN && content != ZSTD_CONTENTSIZE_ERROR && content > 0 &&
        content <= kMaxDecompressedBytes)
      expected = static_cast<std::size_t>(content);
  }
  if (expected > 0 && expected <= kMaxDecompressedBytes) {
    // Only the first frame, as the streaming path below (trailing bytes are ignored).
    const std::size_t frame = ZSTD_findFrameCompressedSize(in.data(), in.size());
    if (!ZSTD_isError(frame)) {
      out.grow(expected);
      const std::size_t r = ZSTD_decompressDCtx(d, out.data(), expected, in.data(), frame);
      if (!ZSTD_isError(r)) {
        size = r;
        return true;
      }
      ZSTD_DCtx_reset(d, ZSTD_reset_session_only);
      if (ZSTD_getErrorCode(r) != ZSTD_error_dstSize_tooSmall) {
        why = std::string("a valid zstd frame (") + ZSTD_getErrorName(r) + ")";
        return false;
      }
      // More than expected: the streaming path reports the true size (the caller checks it).
    }
    // Incomplete or damaged frame: the streaming path gives the precise reason.
  }
  ZSTD_inBuffer ib{in.data(), in.size(), 0};
  std::size_t produced = 0;
  initial_size(out, in.size());
  for (;;) {
    if (!grow_full(out, produced)) {
      why = "zstd frame decompressing to at most 256 MiB";
      return false;
    }
    ZSTD_outBuffer ob{out.data() + produced, out.capacity() - produced, 0};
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

void ZstdDecoder::begin_frame() { ZSTD_DCtx_reset(ctx_->d, ZSTD_reset_session_only); }

ZstdDecoder::Step ZstdDecoder::decompress_step(std::span<const std::byte> in, std::size_t& in_pos, std::byte* out,
                                               std::size_t out_cap, std::size_t& produced, std::size_t max_out,
                                               std::string& why) {
  if (produced >= out_cap) {
    why = "a zstd frame decompressing to at most " + std::to_string(out_cap) + " bytes";
    return Step::kFailed;
  }
  ZSTD_inBuffer ib{in.data(), in.size(), std::min(in_pos, in.size())};
  ZSTD_outBuffer ob{out + produced, std::min(std::max<std::size_t>(max_out, 1), out_cap - produced), 0};
  const std::size_t in_before = ib.pos;
  const std::size_t r = ZSTD_decompressStream(ctx_->d, &ob, &ib);
  in_pos = ib.pos;
  produced += ob.pos;
  if (ZSTD_isError(r)) {
    why = std::string("a valid zstd frame (") + ZSTD_getErrorName(r) + ")";
    return Step::kFailed;
  }
  if (r == 0) return Step::kDone;
  if (produced >= out_cap) {
    why = "a zstd frame decompressing to at most " + std::to_string(out_cap) + " bytes";
    return Step::kFailed;
  }
  // All input consumed and room left, yet the frame is not complete: it is cut short.
  // (No progress at all cannot happen with input left; treated the same, so a caller's loop ends.)
  if ((ib.pos >= ib.size && ob.pos < ob.size) || (ob.pos == 0 && ib.pos == in_before)) {
    why = "a complete zstd frame (input ended inside it)";
    return Step::kFailed;
  }
  return Step::kMore;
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

bool Lz4FrameDecoder::decompress(std::span<const std::byte> in, ByteBuffer& out, std::size_t& size, std::string& why) {
  size = 0;
  LZ4F_dctx* ctx = ctx_->d;
  LZ4F_resetDecompressionContext(ctx);  // a previous failure may have left it mid-frame
  std::size_t pos = 0;
  {
    // Size the output once when the frame header records the content size.
    LZ4F_frameInfo_t fi{};
    std::size_t hdr = in.size();
    if (LZ4F_isError(LZ4F_getFrameInfo(ctx, &fi, in.data(), &hdr))) {
      // Truncated or bad header: the plain loop below reports it as before.
      LZ4F_resetDecompressionContext(ctx);
      hdr = 0;
      fi.contentSize = 0;
    }
    pos = hdr;
    if (fi.contentSize > 0 && fi.contentSize <= kMaxDecompressedBytes)
      out.grow(static_cast<std::size_t>(fi.contentSize) + 1);  // +1: the end mark is seen without a full buffer
    else
      initial_size(out, in.size());
  }
  std::size_t produced = 0;
  for (;;) {
    if (!grow_full(out, produced)) {
      why = "LZ4 frame decompressing to at most 256 MiB";
      return false;
    }
    std::size_t dst = out.capacity() - produced;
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

namespace {
/// One-shot decompression into a vector with a fresh decoder (the free-function API).
template <class Decoder>
bool decompress_once(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  Decoder d;
  ByteBuffer buf;
  std::size_t n = 0;
  const bool ok = d.decompress(in, buf, n, why);
  out.assign(buf.data(), buf.data() + (ok ? n : 0));
  return ok;
}
}  // namespace

bool lz4_frame_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  return decompress_once<Lz4FrameDecoder>(in, out, why);
}

bool zstd_decompress(std::span<const std::byte> in, std::vector<std::byte>& out, std::string& why) {
  return decompress_once<ZstdDecoder>(in, out, why);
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
  if (LZ4F_isError(n)) throw RuntimeFailure(std::string("LZ4 compression failed: ") + LZ4F_getErrorName(n));
  out.resize(n);
}

void zstd_compress(std::span<const std::byte> in, std::vector<std::byte>& out, int level) {
  out.resize(ZSTD_compressBound(in.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), level);
  if (ZSTD_isError(n)) throw RuntimeFailure(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
}

}  // namespace horizon::io::detail
