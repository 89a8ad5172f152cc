// src/cli/command_files.hpp — the files a horizon command reads and writes, so that none
// of its outputs can be written over one of its inputs (docs/cli.md, "Output files").
//
// Every option or positional that names a file the command reads carries
// `->each(input_path)`; after parsing, its values are in command_inputs(). Every output
// (CFile logs, write_json, io::OutputFile users) refuses a target that is the
// same file (device and inode) as any of them, under any spelling. Outputs
// marked with `->each(output_path(option))` are checked before the command starts (on_run), so a
// refused target costs no work.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "horizon/error.hpp"
#include "horizon/io/safe_output.hpp"

namespace horizon::cli {

/// The input paths of the command being run (one process runs one command).
inline std::vector<std::filesystem::path>& command_inputs() {
  static std::vector<std::filesystem::path> inputs;
  return inputs;
}

/// For `->each(input_path)` on an option that names files the command reads.
inline void input_path(const std::string& value) {
  if (!value.empty() && value != "-") command_inputs().emplace_back(value);
}

/// Adds a path the command reads that no option names (e.g. one a config file names).
inline void add_command_input(const std::filesystem::path& p) {
  if (!p.empty()) command_inputs().push_back(p);
}

/// An output path of the command being run, with the option that names it.
struct CommandOutput {
  std::string option;
  std::filesystem::path path;
};

/// The outputs of the command being run that are replaced when they exist.
inline std::vector<CommandOutput>& command_outputs() {
  static std::vector<CommandOutput> outputs;
  return outputs;
}

/// For `->each(output_path("--log"))` on an option that names a file the command
/// writes and replaces.
inline std::function<void(const std::string&)> output_path(std::string option) {
  return [option = std::move(option)](const std::string& value) {
    if (!value.empty() && value != "-") command_outputs().push_back({option, value});
  };
}

/// Check of an option naming an output folder (created when missing): a path that
/// exists and is not a folder (a file, a FIFO, a device) is refused when parsing.
inline CLI::Validator output_folder() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::error_code ec;
        if (std::filesystem::exists(s, ec) && !std::filesystem::is_directory(s, ec))
          return "'" + s + "' exists and is not a folder; expected a folder (created when missing)";
        return {};
      },
      "DIR");
}

/// Refuses, before any work, an output that is an input, a directory, not a
/// regular file or in a missing folder (io::check_output_target): a UsageError
/// naming the option.
inline void check_command_outputs() {
  for (const auto& out : command_outputs()) {
    try {
      io::check_output_target(out.path, command_inputs(), true);
    } catch (const UsageError& e) {
      throw UsageError(out.option + " " + e.what());
    }
  }
}

}  // namespace horizon::cli
