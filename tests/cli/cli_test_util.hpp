// tests/cli/cli_test_util.hpp — running the horizon executable from the CLI tests.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace horizon::test::cli {

namespace fs = std::filesystem;

struct Result {
  int code = -1;      ///< exit status, -1 if the command did not exit normally
  std::string out;    ///< what the command line wrote to its stdout (its redirections decide what that holds)
  double wall_s = 0;  ///< wall-clock time of the run
};

/// Runs a shell command line and captures its standard output.
inline Result capture(const std::string& command) {
  Result r;
  const auto t0 = std::chrono::steady_clock::now();
  FILE* p = popen(command.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

/// The horizon executable under test followed by `args` (shell words, unquoted).
inline std::string horizon_line(const std::string& args) { return std::string(HORIZON_EXE) + " " + args; }

/// `horizon ARGS`: its stdout and stderr together.
inline Result horizon(const std::string& args) { return capture(horizon_line(args) + " 2>&1"); }
/// `horizon ARGS`: its stdout only (stderr discarded).
inline Result horizon_stdout(const std::string& args) { return capture(horizon_line(args) + " 2>/dev/null"); }
/// `horizon ARGS`: its stderr only (stdout discarded).
inline Result horizon_stderr(const std::string& args) { return capture(horizon_line(args) + " 2>&1 >/dev/null"); }

/// Runs a shell command line whose output goes where its redirections say; its exit status.
inline int exit_code(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// `horizon ARGS` with stdout and stderr written to the given files (empty: discarded).
inline int horizon_to(const std::string& args, const fs::path& out = {}, const fs::path& err = {}) {
  return exit_code(horizon_line(args) + " > " + (out.empty() ? std::string("/dev/null") : out.string()) + " 2> " +
                   (err.empty() ? std::string("/dev/null") : err.string()));
}

/// A scratch directory of this test process, horizon_<tag>_<pid> under the temporary folder
/// (several builds of the suite may run at once on one machine), created if missing.
inline fs::path scratch_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("horizon_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// `horizon info --json -` of a recording, its output kept in `scratch`; the exit code is checked.
inline nlohmann::json info_json(const fs::path& file, const fs::path& scratch, int expect_rc = 0) {
  EXPECT_EQ(horizon_to("info --json - '" + file.string() + "'", scratch), expect_rc) << file;
  std::ifstream f(scratch);
  return nlohmann::json::parse(f);
}

inline bool have_matplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }

}  // namespace horizon::test::cli
