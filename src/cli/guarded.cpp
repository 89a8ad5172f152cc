// src/cli/guarded.cpp — guarded(): one place that maps failures to exit codes.
#include "guarded.hpp"

#include <cstdio>
#include <exception>
#include <utility>

namespace horizon::cli {

int guarded(const std::string& command, const std::function<int()>& body, ErrorKind unclassified) noexcept {
  const auto report = [&command](const char* what) {
    std::fprintf(stderr, "horizon %s: error: %s\n", command.c_str(), what);
  };
  try {
    return body();
  } catch (const Error& e) {
    report(e.what());
    return static_cast<int>(e.kind());
  } catch (const std::exception& e) {
    report(e.what());
    return static_cast<int>(unclassified);
  } catch (...) {
    report("unknown exception");
    return static_cast<int>(unclassified);
  }
}

std::string command_path(const CLI::App* cmd) {
  std::string path;
  for (; cmd && cmd->get_parent(); cmd = cmd->get_parent())
    path = path.empty() ? cmd->get_name() : cmd->get_name() + " " + path;
  return path;
}

void on_run(CLI::App* cmd, int& exit_code, std::function<int()> body, ErrorKind unclassified) {
  cmd->callback([name = command_path(cmd), &exit_code, body = std::move(body), unclassified] {
    exit_code = guarded(
        name,
        [&body] {
          check_command_outputs();  // a refused output costs no work
          return body();
        },
        unclassified);
  });
}

}  // namespace horizon::cli
