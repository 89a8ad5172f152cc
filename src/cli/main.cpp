// src/cli/main.cpp — the `horizon` executable: dispatches to subcommands.
#include <cstdio>
#include <exception>

#include "command.hpp"

namespace horizon::cli {
std::vector<CommandSetup>& command_registry() {
  static std::vector<CommandSetup> registry;
  return registry;
}
}  // namespace horizon::cli

int main(int argc, char** argv) {
  CLI::App app{"horizon — event-camera horizon tracking and roll control"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "horizon 0.1.0");
  int exit_code = 0;
  for (auto& setup : horizon::cli::command_registry()) setup(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "horizon: error: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
