// src/io/aedat4_format.cpp — DV infoNode XML: just enough to find stream types and sizes.
#include "aedat4_format.hpp"

#include <charconv>

namespace horizon::io::detail {
namespace {

std::string attr_value(const std::string& tag, const char* name) {
  const std::string key = std::string(name) + "=\"";
  const auto k = tag.find(key);
  if (k == std::string::npos) return {};
  const auto s = k + key.size();
  const auto e = tag.find('"', s);
  return e == std::string::npos ? std::string{} : tag.substr(s, e - s);
}

int to_int(const std::string& s) {
  int v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

}  // namespace

std::vector<Aedat4Stream> parse_aedat4_info_node(const std::string& xml) {
  std::vector<std::string> stack;
  std::map<int, Aedat4Stream> streams;
  std::size_t i = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    const auto e = xml.find('>', i);
    if (e == std::string::npos) break;
    const std::string tag = xml.substr(i, e - i + 1);
    i = e + 1;
    if (tag.rfind("</node", 0) == 0) {
      if (!stack.empty()) stack.pop_back();
    } else if (tag.rfind("<node", 0) == 0) {
      if (tag.size() < 2 || tag[tag.size() - 2] != '/') stack.push_back(attr_value(tag, "name"));
    } else if (tag.rfind("<attr", 0) == 0) {
      const auto close = xml.find("</attr>", i);
      if (close == std::string::npos) break;
      const std::string value = xml.substr(i, close - i);
      const std::string key = attr_value(tag, "key");
      i = close + 7;
      // Stream nodes are children of outInfo; their "info" child carries sizes.
      std::size_t k = stack.size();
      while (k > 0 && stack[k - 1] != "outInfo") --k;
      if (k == 0 || k >= stack.size()) continue;
      const std::string& sid = stack[k];
      if (sid.empty() || sid.find_first_not_of("0123456789") != std::string::npos) continue;
      auto& s = streams[to_int(sid)];
      s.id = to_int(sid);
      const bool in_info = stack.size() == k + 2 && stack[k + 1] == "info";
      const bool in_stream = stack.size() == k + 1;
      if (in_stream && key == "typeIdentifier") s.type = value;
      if (in_info && key == "sizeX") s.size_x = to_int(value);
      if (in_info && key == "sizeY") s.size_y = to_int(value);
      if (in_info && key == "source") s.source = value;
    }
  }
  std::vector<Aedat4Stream> out;
  for (auto& [id, s] : streams) out.push_back(s);
  return out;
}

}  // namespace horizon::io::detail
