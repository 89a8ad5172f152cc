// tests/io/fast_path_test.cpp — the capture fast path: slicing-by-16 CRC-32, reused
// zstd / LZ4 contexts and the copy-free EventReader::next_view give the same values
// and events as the straightforward code.
#include <gtest/gtest.h>

#include <zstd.h>
#include <array>
#include <random>

#include "horizon/io/aedat4_writer.hpp"
#include "horizon/io/capture.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "io/compression.hpp"
#include "test_util.hpp"

namespace {

namespace io = horizon::io;
using iotest::Event;

std::uint32_t crc32_bytewise(std::span<const std::byte> data, std::uint32_t crc = 0) {
  crc = ~crc;
  for (auto b : data) {
    crc ^= std::to_integer<std::uint32_t>(b);
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  return ~crc;
}

std::vector<std::byte> random_bytes(std::mt19937_64& rng, std::size_t n) {
  std::vector<std::byte> b(n);
  for (auto& x : b) x = static_cast<std::byte>(rng() & 0xFF);
  return b;
}

TEST(Crc32, KnownVectors) {
  const std::string s = "123456789";
  EXPECT_EQ(io::crc32(std::as_bytes(std::span(s))), 0xCBF43926u);  // the IEEE / zlib check value
  EXPECT_EQ(io::crc32({}), 0u);
  const std::array<std::byte, 32> zeros{};
  EXPECT_EQ(io::crc32(zeros), 0x190A55ADu);
}

TEST(Crc32, EqualsBytewiseReferenceOnRandomLengthsAndAlignments) {
  std::mt19937_64 rng(7);
  const auto buf = random_bytes(rng, 20'000);
  for (int i = 0; i < 1000; ++i) {
    const std::size_t off = rng() % 64;  // every alignment of the 16-byte blocks
    const std::size_t len = i < 200 ? static_cast<std::size_t>(i) : rng() % (buf.size() - off);
    const std::span<const std::byte> s(buf.data() + off, len);
    const std::uint32_t seed = (i % 3 == 0) ? 0u : static_cast<std::uint32_t>(rng());
    ASSERT_EQ(io::crc32(s, seed), crc32_bytewise(s, seed)) << "offset " << off << " length " << len;
  }
}

TEST(Crc32, ContinuesAcrossSplits) {
  std::mt19937_64 rng(11);
  const auto buf = random_bytes(rng, 4099);
  const std::span<const std::byte> all(buf);
  for (std::size_t cut : {std::size_t{0}, std::size_t{1}, std::size_t{15}, std::size_t{16}, std::size_t{17},
                          std::size_t{2048}, buf.size()})
    EXPECT_EQ(io::crc32(all.subspan(cut), io::crc32(all.first(cut))), io::crc32(all)) << cut;
}

// A DAVIS-like event stream (bursts on rows, ~1 µs per 8 events) as wire transfers.
std::vector<std::vector<std::byte>> wire_transfers(std::size_t events, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Event> ev(events);
  std::int64_t t = 1000;
  int y = 0;
  for (auto& e : ev) {
    const auto r = rng();
    if (r % 8 == 0) t += 1 + static_cast<std::int64_t>((r >> 50) % 3);
    if (r % 5 == 0) y = static_cast<int>((r >> 8) % 180);
    e = {t, static_cast<std::int16_t>((r >> 20) % 240), static_cast<std::int16_t>(y),
         static_cast<std::uint8_t>((r >> 40) & 1)};
  }
  horizon::protocol::DavisWireEncoder enc;
  std::vector<std::vector<std::byte>> out;
  std::span<const Event> rest(ev);
  while (!rest.empty()) {
    std::vector<std::byte> buf(512 + rng() % 7000);  // transfers of varying size
    const auto r = enc.encode(rest, std::span<std::byte>(buf));
    buf.resize(r.bytes_written);
    out.push_back(std::move(buf));
    rest = rest.subspan(r.items_consumed);
  }
  return out;
}

TEST(CaptureFastPath, MultiChunkZstdCaptureDecodesTheSameEventsWithContextReuse) {
  const auto dir = iotest::temp_dir();
  const auto transfers = wire_transfers(200'000, 3);
  // Reference: every transfer through one decoder, as the device stream.
  std::vector<Event> want;
  {
    horizon::protocol::DavisWireDecoder dec(240, 180);
    std::vector<Event> buf;
    for (const auto& t : transfers) {
      buf.resize(t.size() / 2 + 2);
      const auto r = dec.decode(std::span<const std::byte>(t), std::span<Event>(buf));
      want.insert(want.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.events));
    }
  }
  ASSERT_GT(want.size(), 150'000u);
  io::CaptureHeader h;
  for (bool zstd : {true, false}) {
    const auto p = dir / (zstd ? "z.hcap" : "raw.hcap");
    {
      // 16 KiB chunks: many chunks, so the reader reuses one zstd context many times.
      io::CaptureWriter w(p, h, {zstd, 3, std::size_t{16} << 10});
      std::int64_t arrival = 5'000'000;
      for (const auto& t : transfers) w.write_transfer(arrival += 1000, t);
      w.close();
    }
    {
      io::CaptureReader cap(p);
      ASSERT_TRUE(cap.indexed());
      EXPECT_GT(cap.chunk_count_indexed(), 20u);
    }
    // next(): copies; next_view(): borrowed; both equal the reference, transfer by transfer.
    auto r1 = io::open_reader(p);
    const auto a = iotest::read_all(*r1);
    EXPECT_EQ(a.last, io::ReadStatus::kEnd);
    EXPECT_EQ(a.events, want) << p;
    auto r2 = io::open_reader(p);
    std::vector<Event> got;
    std::size_t batches = 0;
    io::BatchView v;
    std::int64_t arrival = 5'000'000;
    while (r2->next_view(v) == io::ReadStatus::kOk) {
      EXPECT_EQ(v.arrival_ns, arrival += 1000);
      got.insert(got.end(), v.events.begin(), v.events.end());
      ++batches;
    }
    EXPECT_EQ(batches, transfers.size());
    EXPECT_EQ(got, want) << p;
    EXPECT_TRUE(r2->errors().empty());
  }
}

TEST(CaptureFastPath, TransferViewEqualsCopiedTransfer) {
  const auto dir = iotest::temp_dir();
  const auto transfers = wire_transfers(20'000, 5);
  const auto p = dir / "v.hcap";
  iotest::write_capture(p, transfers, {true, 3, std::size_t{8} << 10});
  io::CaptureReader a(p), b(p);
  io::Transfer t;
  io::TransferView v;
  std::size_t n = 0;
  while (a.next_transfer(t)) {
    ASSERT_TRUE(b.next_transfer_view(v));
    EXPECT_EQ(v.arrival_ns, t.arrival_ns);
    ASSERT_EQ(std::vector<std::byte>(v.bytes.begin(), v.bytes.end()), t.bytes);
    EXPECT_EQ(t.bytes, transfers[n]);
    ++n;
  }
  EXPECT_FALSE(b.next_transfer_view(v));
  EXPECT_EQ(n, transfers.size());
}

TEST(CaptureFastPath, CorruptChunkKeepGoingStillDecodesTheRestWithTheReusedContext) {
  const auto dir = iotest::temp_dir();
  const auto transfers = wire_transfers(50'000, 9);
  const auto p = dir / "c.hcap";
  iotest::write_capture(p, transfers, {true, 3, std::size_t{8} << 10});
  auto bytes = iotest::read_file(p);
  {
    io::CaptureReader r(p);
    ASSERT_GT(r.chunk_count_indexed(), 4u);
  }
  // Flip a byte inside the third chunk's payload (chunks start with "HCHK").
  std::size_t seen = 0, at = 0;
  for (std::size_t i = 0; i + 4 <= bytes.size(); ++i)
    if (std::memcmp(bytes.data() + i, "HCHK", 4) == 0 && ++seen == 3) {
      at = i;
      break;
    }
  ASSERT_GT(at, 0u);
  bytes[at + 40 + 10] ^= std::byte{0x5A};
  const auto q = dir / "c_bad.hcap";
  iotest::write_file(q, bytes);
  io::CaptureReader strict(q), lenient(q, true);
  io::TransferView v;
  std::size_t n_strict = 0, n_lenient = 0;
  while (strict.next_transfer_view(v)) ++n_strict;
  while (lenient.next_transfer_view(v)) {
    // Every transfer after the bad chunk is intact (the reused context was reset).
    const auto i = static_cast<std::size_t>(v.arrival_ns);
    ASSERT_LT(i, transfers.size());
    EXPECT_EQ(std::vector<std::byte>(v.bytes.begin(), v.bytes.end()), transfers[i]);
    ++n_lenient;
  }
  ASSERT_EQ(strict.errors().size(), 1u);
  EXPECT_EQ(strict.errors()[0].offset, at);
  EXPECT_GT(n_lenient, n_strict);
  EXPECT_LT(n_lenient, transfers.size());
}

TEST(Aedat4FastPath, NextViewGivesTheSameBatchesAsNextForEveryCodec) {
  const auto dir = iotest::temp_dir();
  std::mt19937_64 rng(21);
  std::vector<Event> ev(120'000);
  std::int64_t t = 10;
  for (auto& e : ev) {
    const auto r = rng();
    t += static_cast<std::int64_t>(r % 3);
    // A few out-of-sensor events and polarity bytes other than 0/1 exercise the in-place filter.
    e = {t, static_cast<std::int16_t>(r % 16 == 0 ? 300 : (r >> 8) % 240), static_cast<std::int16_t>((r >> 20) % 180),
         static_cast<std::uint8_t>((r >> 40) & 1)};
  }
  for (auto codec : {io::Aedat4Codec::kNone, io::Aedat4Codec::kLz4, io::Aedat4Codec::kZstd}) {
    // Appended piecewise: GCC 12 at -O3 reports a false -Wrestrict for "f" + std::to_string(...).
    std::string name = "f";
    name += std::to_string(static_cast<int>(codec));
    name += ".aedat4";
    const auto p = dir / name;
    io::Aedat4WriterOptions o;
    o.codec = codec;
    o.packet_events = 50'000;
    {
      io::Aedat4Writer w(p, o);
      w.write(ev);
      w.close();
    }
    io::ReaderOptions ro;
    ro.batch_events = 7000;  // several slices per packet
    auto a = io::open_reader(p, ro);
    auto b = io::open_reader(p, ro);
    io::Batch bb;
    io::BatchView v;
    std::size_t batches = 0, total = 0;
    for (;;) {
      const auto sa = a->next(bb);
      const auto sb = b->next_view(v);
      ASSERT_EQ(sa, sb);
      if (sa != io::ReadStatus::kOk) break;
      ASSERT_EQ(std::vector<Event>(v.events.begin(), v.events.end()), bb.events) << batches;
      ASSERT_EQ(v.imu.size(), bb.imu.size());
      total += bb.events.size();
      ++batches;
    }
    EXPECT_GT(batches, 17u);
    EXPECT_GT(total, 100'000u);
    EXPECT_LT(total, ev.size());  // the out-of-sensor ones were dropped
    EXPECT_EQ(a->violations(), b->violations());
  }
}

// Compressible input of up to 300,000 bytes: runs of random bytes.
std::vector<std::byte> compressible(std::mt19937_64& rng) {
  std::vector<std::byte> raw;
  const std::size_t n = rng() % 300'000;
  while (raw.size() < n) raw.insert(raw.end(), 1 + rng() % 50, static_cast<std::byte>(rng() & 0xFF));
  return raw;
}

// Half of a frame: what a damaged frame between good ones gives the decoder.
std::vector<std::byte> cut_in_half(std::vector<std::byte> z) {
  z.resize(z.size() / 2);
  return z;
}

TEST(Compression, ZstdDecoderReusedAcrossFramesAndAfterAFailure) {
  std::mt19937_64 rng(13);
  io::detail::ZstdDecoder d;
  io::ByteBuffer out;
  for (int i = 0; i < 40; ++i) {
    const std::vector<std::byte> raw = compressible(rng);
    std::vector<std::byte> z;
    io::detail::zstd_compress(raw, z, 3);
    std::size_t got = 0;
    std::string why;
    if (i % 5 == 4) {
      // A damaged frame between good ones must fail and leave the context usable.
      EXPECT_FALSE(d.decompress(cut_in_half(z), out, got, why, raw.size()));
      EXPECT_FALSE(why.empty());
    }
    // The size from the container, from the frame header, or (a frame without one) streamed.
    const std::size_t expected = (i % 2) ? raw.size() : 0;
    if (i % 4 == 2) {
      // A frame without a content size (a streaming writer's): the decoder grows its buffer.
      std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> c(ZSTD_createCCtx(), ZSTD_freeCCtx);
      ZSTD_CCtx_setParameter(c.get(), ZSTD_c_contentSizeFlag, 0);
      z.resize(ZSTD_compressBound(raw.size()) + 64);
      ZSTD_inBuffer ib{raw.data(), raw.size(), 0};
      ZSTD_outBuffer ob{z.data(), z.size(), 0};
      ASSERT_EQ(ZSTD_compressStream2(c.get(), &ob, &ib, ZSTD_e_end), 0u);
      z.resize(ob.pos);
      ASSERT_EQ(ZSTD_getFrameContentSize(z.data(), z.size()), ZSTD_CONTENTSIZE_UNKNOWN);
    }
    ASSERT_TRUE(d.decompress(z, out, got, why, expected)) << why;
    ASSERT_EQ(got, raw.size());
    ASSERT_TRUE(std::equal(raw.begin(), raw.end(), out.data())) << i;
  }
}

TEST(Compression, Lz4FrameDecoderReusedAcrossFramesAndAfterAFailure) {
  std::mt19937_64 rng(17);
  io::detail::Lz4FrameDecoder d;
  io::ByteBuffer out;
  for (int i = 0; i < 40; ++i) {
    const std::vector<std::byte> raw = compressible(rng);
    std::vector<std::byte> z;
    io::detail::lz4_frame_compress(raw, z);
    std::size_t got = 0;
    std::string why;
    if (i % 5 == 4) {
      EXPECT_FALSE(d.decompress(cut_in_half(z), out, got, why));
    }
    ASSERT_TRUE(d.decompress(z, out, got, why)) << why;
    ASSERT_EQ(got, raw.size());
    ASSERT_TRUE(std::equal(raw.begin(), raw.end(), out.data())) << i;
  }
}

}  // namespace
