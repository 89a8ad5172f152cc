// src/cli/guarded.hpp — the one wrapper every `horizon` subcommand runs in.
//
// The error convention (docs/conventions.md, "Errors"): a body throws
// horizon::Error (UsageError 1, InputError 2, RuntimeFailure 3) or returns its
// own exit code (0, or 2 when a stream it read had faults). guarded() turns a
// throw into "horizon <command>: error: <what>" on stderr and the kind's exit
// code; any other exception is a runtime failure (3). Exit codes: docs/cli.md.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "command_files.hpp"  // input_path / output_path for the options of every command
#include "horizon/error.hpp"

namespace horizon::cli {

/// Runs `body` and returns its exit code, or the code of the exception it threw
/// (after printing "horizon <command>: error: <what>" on stderr). An exception
/// that is not a horizon::Error exits with `unclassified` (kRuntime by the
/// convention; `info` and `convert` pass kUsage, their exit code from before the
/// convention, until the io code they call throws horizon::Error).
int guarded(const std::string& command, const std::function<int()>& body,
            ErrorKind unclassified = ErrorKind::kRuntime) noexcept;

/// "run", "experiment all": the subcommand path of `cmd` below the `horizon` app.
std::string command_path(const CLI::App* cmd);

/// Sets the callback of `cmd`: guarded(command_path(cmd), body, unclassified), the result in `exit_code`.
void on_run(CLI::App* cmd, int& exit_code, std::function<int()> body, ErrorKind unclassified = ErrorKind::kRuntime);

}  // namespace horizon::cli
