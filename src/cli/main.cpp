// src/cli/main.cpp — the `horizon` executable: dispatches to subcommands.
//
// Every subcommand's callback runs in cli::guarded() (guarded.hpp), so a failure
// reaches main() only from CLI11 itself: a parse error exits 1 (bad usage) with
// one line, "horizon <command>: error: <what> (see horizon <command> --help)".
// An unknown subcommand is named with the nearest known one (docs/cli.md).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "command.hpp"
#include "flag_values.hpp"
#include "guarded.hpp"
#include "horizon/error.hpp"

namespace horizon::cli {
std::vector<CommandSetup>& command_registry() {
  static std::vector<CommandSetup> registry;
  return registry;
}

namespace {

/// Levenshtein distance (names are short).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// The "unknown command" message for `word` below `app`, or "" when `word` names a subcommand.
std::string unknown_command(const CLI::App& app, const std::string& word) {
  std::string names, nearest;
  std::size_t best = std::string::npos;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string& n = sub->get_name();
    if (n == word) return {};
    names += (names.empty() ? "" : ", ") + n;
    const std::size_t d = edit_distance(word, n);
    if (d < best) best = d, nearest = n;
  }
  const std::string path = command_path(&app);
  std::string msg = "horizon" + (path.empty() ? "" : " " + path) + ": error: unknown command '" + word + "'";
  if (best <= std::max<std::size_t>(2, word.size() / 2)) msg += " (did you mean '" + nearest + "'?)";
  return msg + "; commands: " + names;
}

/// Walks argv down the subcommand tree; the message for the first word that names no subcommand.
std::string check_commands(CLI::App& app, int argc, char** argv) {
  CLI::App* at = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') return {};  // an option: CLI11 parses the rest
    if (at->get_subcommands([](CLI::App*) { return true; }).empty()) return {};
    std::string msg = unknown_command(*at, word);
    if (!msg.empty()) return msg;
    at = at->get_subcommand(word);
  }
  return {};
}

/// The deepest subcommand CLI11 had reached when parsing stopped.
const CLI::App* parsed_command(const CLI::App* app) {
  while (!app->get_subcommands().empty()) app = app->get_subcommands().back();
  return app;
}

}  // namespace
}  // namespace horizon::cli

int main(int argc, char** argv) {
  CLI::App app{"horizon — event-camera horizon tracking and roll control"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "horizon " HORIZON_VERSION);  // project(VERSION), CMakeLists.txt
  int exit_code = 0;
  for (auto& setup : horizon::cli::command_registry()) setup(app, exit_code);
  horizon::cli::check_every_number(app);
  horizon::cli::show_every_default(app);
  app.failure_message([](const CLI::App* top, const CLI::Error& e) {
    const std::string path = horizon::cli::command_path(horizon::cli::parsed_command(top));
    const std::string cmd = "horizon" + (path.empty() ? "" : " " + path);
    return cmd + ": error: " + e.what() + " (see " + cmd + " --help)\n";
  });
  if (const std::string msg = horizon::cli::check_commands(app, argc, argv); !msg.empty()) {
    std::fprintf(stderr, "%s\n", msg.c_str());
    return static_cast<int>(horizon::ErrorKind::kUsage);
  }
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
