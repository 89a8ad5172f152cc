// horizon/io/aedat4_writer.hpp — AEDAT 4.0 writer (interchange with iniVation DV).
//
// Writes the version line, a hand-built IOHeader flatbuffer (compression,
// dataTablePosition, infoNode XML with one EVTS stream "0" and its sizeX/sizeY/
// source; IMUS stream "1" and TRIG stream "2" too), EVTS packets of up to
// packet_events events, IMUS and TRIG packets (LZ4 frame, zstd or none) and a FileDataTable whose ByteOffsets point at
// packet payloads (DV convention); dataTablePosition is patched in at close(). Single-threaded.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/events/sensor_geometry.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/io/file_sink.hpp"

namespace horizon::io {

enum class Aedat4Codec { kNone = 0, kLz4 = 1, kZstd = 3 };

struct Aedat4WriterOptions {
  Aedat4Codec codec = Aedat4Codec::kLz4;
  events::SensorGeometry geometry = events::kDavis240;
  std::string source = "DAVIS240C_horizon";  ///< camera name + serial, as DV writes it
  std::size_t packet_events = 8192;
  std::int64_t ts_offset_us = 0;  ///< infoNode tsOffset (Unix µs at time 0)
};

class Aedat4Writer {
 public:
  /// Creates/truncates `path`; throws std::runtime_error naming the file.
  Aedat4Writer(const std::filesystem::path& path, Aedat4WriterOptions options = {});
  ~Aedat4Writer();  ///< close()s if needed; never throws
  Aedat4Writer(const Aedat4Writer&) = delete;
  Aedat4Writer& operator=(const Aedat4Writer&) = delete;

  /// Buffers events (time order expected, not enforced) and writes full packets.
  void write(std::span<const events::Event> events);
  /// Buffers IMU samples / triggers; written as IMUS / TRIG packets whenever an EVTS packet is
  /// written (so packets stay roughly in time order) and at close(). Trigger edge 1 →
  /// EXTERNAL_SIGNAL_RISING_EDGE, 0 → EXTERNAL_SIGNAL_FALLING_EDGE (channels are not stored).
  void write_imu(std::span<const ImuSample> imu);
  void write_triggers(std::span<const TriggerEvent> triggers);
  /// Writes the last packet, the FileDataTable, patches the IOHeader; throws on IO errors.
  void close();

  [[nodiscard]] std::uint64_t events_written() const noexcept { return events_; }

 private:
  struct TableEntry {
    std::int64_t byte_offset;
    std::int32_t stream_id, size;
    std::int64_t elements, t_start, t_end;
  };
  void write_packet();
  void write_side_packets();
  void emit(std::int32_t stream, std::size_t elements, std::int64_t t0, std::int64_t t1);
  void put(const void* p, std::size_t n);
  FileSink f_;
  Aedat4WriterOptions options_;
  std::vector<events::Event> pending_;
  std::vector<ImuSample> pending_imu_;
  std::vector<TriggerEvent> pending_trig_;
  std::vector<std::byte> fb_, packed_;
  std::vector<TableEntry> table_;
  std::uint64_t patch_at_ = 0;
  std::uint64_t events_ = 0;
};

}  // namespace horizon::io
