// tests/cli/sim_cli_test.cpp — `horizon sim` end to end: outputs and bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_test_util.hpp"

namespace {

using horizon::test::cli::Result;
Result run(const std::string& args) { return horizon::test::cli::horizon("sim " + args); }  // stdout and stderr
std::filesystem::path tmp(const std::string& name) { return horizon::test::cli::scratch_dir("sim_cli") / name; }

}  // namespace

TEST(SimCli, writes_csv_log_and_json_summary) {
  const auto csv = tmp("log.csv"), json = tmp("sum.json");
  const Result r = run("--scenario spin --max-rate-dps 200 --duration-s 0.3 --quiet --log " + csv.string() +
                       " --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("RMSE"), std::string::npos);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  for (const char* col : {"t_us", "est_angle_deg", "est_rate_dps", "meas_valid", "votes", "true_angle_deg",
                          "true_rate_dps", "torque_nm", "duty0", "duty1"}) {
    EXPECT_NE(header.find(col), std::string::npos) << col;
  }
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 300);
  std::ifstream js(json);
  const nlohmann::json j = nlohmann::json::parse(js);
  for (const char* key :
       {"ticks", "valid_fraction", "rmse_deg", "max_abs_error_deg", "rmse_by_speed", "events", "wall_s"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_TRUE(j["rmse_by_speed"].is_array());
  ASSERT_FALSE(j["rmse_by_speed"].empty());
  EXPECT_TRUE(j["rmse_by_speed"][0].contains("speed_dps"));
  EXPECT_TRUE(j["rmse_by_speed"][0].contains("ticks"));
  std::filesystem::remove(csv);
  std::filesystem::remove(json);
}

TEST(SimCli, unknown_scenario_fails_with_a_message) {
  const Result r = run("--scenario twirl");
  EXPECT_EQ(r.code, 1);  // bad usage (docs/cli.md)
  EXPECT_NE(r.out.find("horizon sim: error: --scenario"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("twirl"), std::string::npos) << r.out;
}

TEST(SimCli, negative_rate_fails_with_a_message) {
  const Result r = run("--scenario spin --max-rate-dps -10");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("max-rate-dps"), std::string::npos) << r.out;
}

TEST(SimCli, unreadable_config_fails_naming_the_file) {
  const Result r = run("--config /nonexistent/dir/sim.toml");
  EXPECT_EQ(r.code, 2);  // bad input data
  EXPECT_NE(r.out.find("/nonexistent/dir/sim.toml"), std::string::npos) << r.out;
}

TEST(SimCli, invalid_config_names_the_key) {
  const auto cfg = tmp("bad.toml");
  { std::ofstream(cfg) << "[camera]\ncontrast_on = -0.2\n"; }
  Result r = run("--config " + cfg.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("camera.contrast_on"), std::string::npos) << r.out;
  { std::ofstream(cfg) << "[camera]\ncontrast = 0.2\n"; }
  r = run("--config " + cfg.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("camera.contrast"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unknown key"), std::string::npos) << r.out;
  { std::ofstream(cfg) << "[camera\n"; }
  r = run("--config " + cfg.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find(cfg.string()), std::string::npos) << r.out;
  std::filesystem::remove(cfg);
}

TEST(SimCli, usage_errors_exit_1_with_one_line_naming_the_flag) {
  struct Case {
    const char* args;
    const char* needle;
  };
  for (const Case& c : {
           Case{"--scenario hold --events-out x.hcap", "--events-out"},  // needs an estimation-only run
           Case{"--scenario spin --mode fancy", "--mode: 'fancy' is not one of: paper, refined"},
           Case{"--scenario spin --duration-s nan", "--duration-s"},
           Case{"--no-such-flag", "--no-such-flag"},  // CLI11's own parse error
           // An output path that cannot be created is refused before the run.
           Case{"--scenario spin --duration-s 0.1 --quiet --log /nonexistent/dir/log.csv", "/nonexistent/dir/log.csv"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
  }
}

TEST(SimCli, default_config_file_is_accepted) {
  const Result r =
      run(std::string("--config ") + HORIZON_SOURCE_DIR + "/tools/sim-default.toml --duration-s 0.2 --quiet");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(SimCli, help_lists_the_flags) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* f : {"--scenario", "--mode", "--loop", "--feedback", "--max-rate-dps", "--json", "--config"}) {
    EXPECT_NE(r.out.find(f), std::string::npos) << f;
  }
}
