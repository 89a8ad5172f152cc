// src/cli/json_out.hpp — the one `--json` rule of every horizon command (docs/cli.md, "JSON").
//
// `--json FILE` writes the command's result as JSON to FILE, beside its usual
// text on stdout; `--json -` writes the JSON to stdout instead of the text. The
// file is written to a temporary beside it and renamed on success
// (io::OutputFile), so a failed write leaves the old file. A FILE whose folder
// does not exist is refused when the command line is parsed, before any work.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>

#include "command_files.hpp"
#include "horizon/error.hpp"
#include "horizon/io/safe_output.hpp"

namespace horizon::cli {

/// True for `--json -`: the JSON replaces the text on stdout.
inline bool json_to_stdout(const std::string& target) { return target == "-"; }

/// Adds `--json FILE` (`-` = stdout instead of the text); `what` says what the JSON holds.
inline CLI::Option* add_json_option(CLI::App* cmd, std::string& target, const std::string& what) {
  return cmd
      ->add_option("--json", target,
                   "write " + what + " as JSON to FILE (- = to stdout instead of the text; default: none)")
      ->type_name("FILE|-")
      ->each(output_path("--json"))
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == "-") return {};
            if (s.empty()) return "expected a FILE or -";
            const std::filesystem::path dir = std::filesystem::path(s).parent_path();
            std::error_code ec;
            if (std::filesystem::is_directory(s, ec)) return "'" + s + "' is a directory, expected a FILE or -";
            if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
              return "cannot write '" + s + "': folder '" + dir.string() + "' does not exist";
            return {};
          },
          "FILE|-"));
}

/// Writes `json` (with a final newline) to `target`: stdout for "-", else the file,
/// atomically, never over one of the command's `inputs`. Nothing for "". Throws
/// UsageError for a refused target, RuntimeFailure when the file cannot be written.
inline void write_json(const std::string& target, const std::string& json,
                       std::span<const std::filesystem::path> inputs = command_inputs()) {
  if (target.empty()) return;
  if (json_to_stdout(target)) {
    std::fputs(json.c_str(), stdout);
    if (json.empty() || json.back() != '\n') std::fputc('\n', stdout);
    std::fflush(stdout);
    return;
  }
  try {
    io::OutputFile out(target, inputs, true);
    {
      std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
      f << json;
      if (json.empty() || json.back() != '\n') f << '\n';
      f.flush();
      if (!f) throw RuntimeFailure("--json " + target + ": write failed");
    }
    out.commit();
  } catch (const UsageError& e) {
    throw UsageError(std::string("--json ") + e.what());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw RuntimeFailure("--json " + target + ": " + e.what());
  }
}

}  // namespace horizon::cli
