// tests/integration/process_util.hpp — spawning the horizon executable and reading its output files.
#pragma once

#include <fcntl.h>
#include <pty.h>
#include <spawn.h>
#include <termios.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pty.hpp"

extern char** environ;

namespace horizon::test {

/// A raw pseudo-terminal standing in for the flight controller's UART: the
/// daemon opens slave_name itself; master is non-blocking and not inherited.
/// master stays -1 when no pty is available.
struct Pty {
  int master = -1;
  std::string slave_name;
  Pty() {
    int slave = -1;
    if (!open_raw_pty(master, slave, slave_name)) return;
    ::close(slave);                        // the daemon opens it by name
    ::fcntl(master, F_SETFD, FD_CLOEXEC);  // the daemon must not inherit the FC end
  }
  ~Pty() {
    if (master >= 0) ::close(master);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
};

/// Whole file as a string ("" when unreadable).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Starts args[0] with stdout/stderr redirected to the given files; -1 on failure.
inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& out,
                   const std::filesystem::path& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

}  // namespace horizon::test
