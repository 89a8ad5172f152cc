// src/cli/flag_values.hpp — checking the value of a command-line flag, written once.
//
// A numeric flag is declared with its rule: `->check(number({"seconds", 0}))`.
// The rule says what the flag counts and its range, and the message says it in
// those words: "--duration-s: expected a finite number of seconds ≥ 0, got nan".
// check_every_number() gives every numeric option of the app that has no rule of
// its own the generic one (finite; whole numbers ≥ 0 for unsigned options), so
// no option takes nan, inf or a negative count silently. docs/cli.md, "Numbers".
#pragma once

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <limits>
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
    if (!choices.empty()) choices += ", ";  // appended in place: "" + string warns under GCC 12 -O3 LTO
    choices += name;
  }
  throw UsageError(fmt::format("{}: '{}' is not one of: {}", flag, value, choices));
}

/// What a numeric flag accepts: a finite number of `unit` in [lo, hi] (lo excluded when lo_open).
/// `why_hi` says why the upper bound is where it is; it is printed when a value exceeds it.
struct NumberRule {
  const char* unit = "";  ///< "seconds", "Hz", "deg/s" ... ("" = a plain number)
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  const char* why_hi = nullptr;
};

/// --duration-s of the daemon commands (run, record); the same bound as the key daemon.duration_s.
inline constexpr NumberRule kDaemonDuration{"seconds", 0.0, 1e7, false,
                                            "1e7 s is 116 days; 0 runs until SIGINT/SIGTERM"};

/// A simulated roll rate (`horizon sim --max-rate-dps`, the experiments' --rates-dps).
inline constexpr NumberRule kSimRate{
    "deg/s", 0.0, 20000.0, false,
    "above 20000 deg/s the simulated DAVIS240C emits about 10 M events/s, all that the modelled 40 MB/s USB link "
    "carries, and simulating it takes minutes per simulated second"};
/// Simulated time of one run.
inline constexpr NumberRule kSimSeconds{"seconds", 0.0, 3600.0, true,
                                        "an hour of simulated time already takes hours of wall time"};

/// "" when `v` satisfies `r`; else "expected a finite number of seconds ≥ 0, got nan".
inline std::string number_problem(double v, const NumberRule& r) {
  const bool lo_ok = r.lo_open ? v > r.lo : v >= r.lo;
  if (std::isfinite(v) && lo_ok && v <= r.hi) return {};
  std::string want = "a finite number";
  if (*r.unit != '\0') want += fmt::format(" of {}", r.unit);
  const bool has_lo = std::isfinite(r.lo), has_hi = std::isfinite(r.hi);
  if (has_lo) want += fmt::format(" {} {:g}", r.lo_open ? ">" : "≥", r.lo);
  if (has_hi) want += fmt::format("{} ≤ {:g}", has_lo ? " and" : "", r.hi);
  std::string msg = fmt::format("expected {}, got {:g}", want, v);
  if (std::isfinite(v) && v > r.hi && r.why_hi != nullptr) msg += fmt::format(" ({})", r.why_hi);
  return msg;
}

/// `value` if it satisfies `r`; else a UsageError "flag: expected ..., got ...".
inline double checked(const char* flag, double value, const NumberRule& r) {
  const std::string p = number_problem(value, r);
  if (!p.empty()) throw UsageError(fmt::format("{}: {}", flag, p));
  return value;
}

/// `value` if it is ≥ lo (> lo when `open`); else a UsageError naming the flag (NaN fails too).
inline double at_least(const char* flag, double value, double lo, bool open = false) {
  NumberRule r;
  r.lo = lo;
  r.lo_open = open;
  return checked(flag, value, r);
}

namespace detail {
inline constexpr const char* kNumberValidator = "horizon-number";

/// Parses the whole of `s` as a double; false when it is not a number.
inline bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}
}  // namespace detail

/// A CLI11 check of a numeric flag against `r` (the message is CLI11's "--flag: " + number_problem()).
inline CLI::Validator number(NumberRule r) {
  return CLI::Validator(
      [r](std::string& s) -> std::string {
        double v = 0;
        if (!detail::parse_number(s, v))
          return fmt::format("expected a number{}, got '{}'", *r.unit ? fmt::format(" of {}", r.unit) : "", s);
        return number_problem(v, r);
      },
      fmt::format("{}{}", *r.unit ? r.unit : "NUMBER", std::isfinite(r.lo) || std::isfinite(r.hi) ? " (range)" : ""),
      detail::kNumberValidator);
}

/// A CLI11 check of a whole-number flag: digits only (no sign wrap-around for unsigned
/// options: "-1" is refused), within [lo, hi].
inline CLI::Validator integer(const char* unit, long long lo, long long hi = std::numeric_limits<long long>::max(),
                              const char* why_hi = nullptr) {
  return CLI::Validator(
      [unit, lo, hi, why_hi](std::string& s) -> std::string {
        std::string want = fmt::format("a whole number{}", *unit ? fmt::format(" of {}", unit) : "");
        constexpr auto kMin = std::numeric_limits<long long>::min(), kMax = std::numeric_limits<long long>::max();
        if (lo != kMin && hi == kMax)
          want += fmt::format(" ≥ {}", lo);
        else if (lo != kMin || hi != kMax)
          want += fmt::format(" in [{}, {}]", lo, hi);
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(s.c_str(), &end, 10);
        const bool whole = !s.empty() && end == s.c_str() + s.size() && errno != ERANGE;
        if (!whole || v < lo || v > hi) {
          std::string msg = fmt::format("expected {}, got {}", want, s);
          if (whole && v > hi && why_hi != nullptr) msg += fmt::format(" ({})", why_hi);
          return msg;
        }
        return {};
      },
      "", detail::kNumberValidator);
}

/// Gives every numeric option below `app` that has no number()/integer() rule the generic one:
/// FLOAT options must be finite, UINT options whole numbers ≥ 0, INT options whole numbers.
inline void check_every_number(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    bool has_rule = true;
    try {
      (void)opt->get_validator(detail::kNumberValidator);
    } catch (const CLI::OptionNotFound&) {
      has_rule = false;
    }
    if (has_rule) continue;
    const std::string type = opt->get_type_name();
    if (type == "FLOAT") {
      opt->check(number({}));
    } else if (type == "UINT") {
      opt->check(integer("", 0));
    } else if (type == "INT") {
      opt->check(integer("", std::numeric_limits<long long>::min()));
    }
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) check_every_number(*sub);
}

/// Shows the current value of every value option below `app` as its default in
/// --help ("[1000]") unless the option already has one; an option that is unset by
/// default (std::optional, empty string) shows nothing and says its default in its text.
inline void show_every_default(CLI::App& app) {
  for (CLI::Option* opt : app.get_options())
    if (opt->get_expected_min() > 0 && opt->get_default_str().empty()) opt->capture_default_str();
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) show_every_default(*sub);
}

}  // namespace horizon::cli
