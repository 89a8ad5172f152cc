// src/io/aedat4_format.hpp — internal: AEDAT 4.0 constants and infoNode XML parsing.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace horizon::io::detail {

inline constexpr char kAedat4Version[] = "#!AER-DAT4.0\r\n";
inline constexpr std::size_t kAedat4VersionLen = 14;

enum class Aedat4Compression : std::int32_t { kNone = 0, kLz4 = 1, kLz4High = 2, kZstd = 3, kZstdHigh = 4 };

struct Aedat4Stream {
  int id = -1;
  std::string type;  ///< typeIdentifier: EVTS, IMUS, TRIG, FRME
  int size_x = 0, size_y = 0;
  std::string source;
};

/// Extracts the outInfo streams from DV's config-tree XML. Tolerant: unknown
/// nodes/attributes are ignored; malformed XML yields fewer streams.
std::vector<Aedat4Stream> parse_aedat4_info_node(const std::string& xml);

}  // namespace horizon::io::detail
