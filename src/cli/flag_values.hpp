// src/cli/flag_values.hpp — checking the value of a command-line flag (throws UsageError).
#pragma once

#include <fmt/format.h>

#include <initializer_list>
#include <string>
#include <utility>

#include "horizon/error.hpp"

namespace horizon::cli {

/// The value named `value` among `names`; else a UsageError naming the flag and the choices.
template <class T>
T choose(const char* flag, const std::string& value, std::initializer_list<std::pair<const char*, T>> names) {
  std::string choices;
  for (const auto& [name, v] : names) {
    if (value == name) return v;
    choices += (choices.empty() ? "" : ", ") + std::string(name);
  }
  throw UsageError(fmt::format("{}: '{}' is not one of: {}", flag, value, choices));
}

/// `value` if it is ≥ lo (> lo when `open`); else a UsageError naming the flag (NaN fails too).
inline double at_least(const char* flag, double value, double lo, bool open = false) {
  if (open ? value > lo : value >= lo) return value;
  throw UsageError(fmt::format("{}: expected a number {} {}, got {}", flag, open ? ">" : "≥", lo, value));
}

}  // namespace horizon::cli
