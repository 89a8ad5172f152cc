// src/cli/main.cpp — the `horizon` executable: dispatches to subcommands.
//
// Every subcommand's callback runs in cli::guarded() (guarded.hpp), so a failure
// reaches main() only from CLI11 itself: a parse error exits 1 (bad usage).
#include <cstdio>
#include <exception>

#include "command.hpp"
#include "horizon/error.hpp"

namespace horizon::cli {
std::vector<CommandSetup>& command_registry() {
  static std::vector<CommandSetup> registry;
  return registry;
}
}  // namespace horizon::cli

int main(int argc, char** argv) {
  CLI::App app{"horizon — event-camera horizon tracking and roll control"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "horizon " HORIZON_VERSION);  // project(VERSION), CMakeLists.txt
  int exit_code = 0;
  for (auto& setup : horizon::cli::command_registry()) setup(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Prints the help, the version or the parse error; help and version are successes.
    return app.exit(e) == 0 ? 0 : static_cast<int>(horizon::ErrorKind::kUsage);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "horizon: error: %s\n", e.what());
    return static_cast<int>(horizon::ErrorKind::kRuntime);
  }
  return exit_code;
}
