// tests/cli/options_cli_test.cpp — the command-line conventions of docs/cli.md end to end:
// presets (run, sim, replay), numeric options checked in their own words before any
// work, config files that are directories / duplicate keys, unknown commands.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_util.hpp"

namespace fs = std::filesystem;

namespace {

using horizon::test::cli::Result;
Result run(const std::string& args) {  // stdout and stderr; stopped after 60 s
  return horizon::test::cli::capture("timeout 60 " + horizon::test::cli::horizon_line(args) + " 2>&1");
}

fs::path tmp(const std::string& name) { return horizon::test::cli::scratch_dir("options_cli") / name; }

std::size_t lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n' ? 1 : 0;
  return n;
}

}  // namespace

// The rows of the bad-input table that concern options: each ends at once with exit 1
// and one line naming the option, its unit or range, and the value.
TEST(OptionsCli, bad_numbers_are_refused_in_the_options_own_words_before_any_work) {
  struct Case {
    const char* args;
    const char* needle;
  };
  for (const Case& c : {
           Case{"run --duration-s nan", "--duration-s: expected a finite number of seconds ≥ 0 and ≤ 1e+07, got nan"},
           Case{"run --duration-s 1e10", "got 1e+10 (1e7 s is 116 days"},
           Case{"run --duration-s -1", "--duration-s: expected a finite number of seconds ≥ 0 and ≤ 1e+07, got -1"},
           Case{"run --duration-s inf", "got inf"},
           Case{"run --duration-s 1e300", "got 1e+300"},
           Case{"record --out x.hcap --duration-s nan", "--duration-s: expected a finite number of seconds"},
           Case{"sim --scenario ramp --max-rate-dps 1e9", "--max-rate-dps: expected a finite number of deg/s"},
           Case{"sim --scenario sine --freq-hz 1e6",
                "--freq-hz: expected a finite number of Hz ≥ 0 and ≤ 100, got 1e+06"},
           Case{"sim --scenario sine --freq-hz 90 --amplitude-deg 90", "peak rate"},
           Case{"sim --seed -1", "--seed: expected a whole number ≥ 0, got -1"},
           Case{"sim --scenario spin --duration-s 1e9", "--duration-s: expected a finite number of seconds"},
           Case{"sim --scenario spin --extra-delay-us nan", "--extra-delay-us"},
           Case{"experiment bode --w-min -1", "--w-min: expected a finite number of rad/s ≥ 0.1"},
           Case{"experiment bode --w-min 10 --w-max 1", "--w-min 10 must be below --w-max 1"},
           Case{"experiment step --step-deg nan", "--step-deg: expected a finite number of degrees"},
           Case{"experiment step --step-deg 1e9", "(a step of at most one turn)"},
           Case{"replay --rate-hz 0 x.aedat", "--rate-hz: expected a finite number of Hz > 0"},
           Case{"replay --max-gap-s nan x.aedat", "--max-gap-s"},
           // An option no rule names still takes no nan (the generic check).
           Case{"experiment bode --plant model --model-wn nan", "--model-wn: expected a finite number of rad/s > 0"},
           Case{"experiment bode --plant model --points -3", "--points: expected a whole number of frequencies"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(lines(r.out), 1u) << c.args << "\n" << r.out;
    EXPECT_LT(r.wall_s, 10.0) << c.args;  // refused before any work
  }
}

TEST(OptionsCli, unknown_command_is_named_with_the_nearest_one) {
  Result r = run("frobnicate");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("unknown command 'frobnicate'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("commands: "), std::string::npos) << r.out;
  r = run("rnu");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("did you mean 'run'?"), std::string::npos) << r.out;
  r = run("experiment bodee");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("horizon experiment: error: unknown command 'bodee' (did you mean 'bode'?)"), std::string::npos)
      << r.out;
}

TEST(OptionsCli, a_config_that_is_a_directory_or_has_a_duplicate_key_names_the_file) {
  const fs::path dir = tmp("cfgdir");
  fs::create_directories(dir);
  for (const std::string cmd : {"run --duration-s 0.1 -c ", "sim --duration-s 0.1 --config "}) {
    const Result r = run(cmd + dir.string());
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find(dir.string() + ": is a directory"), std::string::npos) << r.out;
  }
  const fs::path dup = tmp("dup.toml");
  std::ofstream(dup) << "[daemon]\ntick_hz = 1000\n\ntick_hz = 500\n";
  Result r = run("run --print-config -c " + dup.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(dup.string() + ":4:"), std::string::npos) << r.out;  // file and line
  std::ofstream(dup) << "[sim]\nseed = 1\nseed = 2\n";
  r = run("sim --config " + dup.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(dup.string() + ":3:"), std::string::npos) << r.out;
  std::ofstream(dup) << "[sim]\nduration_s = -1\n";
  r = run("sim --config " + dup.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(dup.string() + ":2: sim.duration_s"), std::string::npos) << r.out;
  fs::remove_all(dir);
  fs::remove(dup);
}

// The default is horizon's best setup; --preset paper the paper's; the printed config,
// the summary and the JSON name the preset, the estimator mode and the trigger.
TEST(OptionsCli, run_defaults_to_the_best_preset_and_paper_is_one_flag_away) {
  Result r = run("run --print-config");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("# preset best: refined estimator, packet trigger\npreset = \"best\""), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("mode = \"refined\""), std::string::npos);
  EXPECT_NE(r.out.find("trigger = \"packet\""), std::string::npos);
  EXPECT_NE(r.out.find("[rt]\nenabled = false"), std::string::npos);  // safe default: no SCHED_FIFO, no mlockall
  r = run("run --print-config --preset paper");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("preset = \"paper\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mode = \"paper\""), std::string::npos);
  EXPECT_NE(r.out.find("trigger = \"tick\""), std::string::npos);
  EXPECT_NE(r.out.find("early_packet_slices = 8"), std::string::npos);  // the paper-era DAVIS driver
  EXPECT_NE(run("run --print-config --rt").out.find("[rt]\nenabled = true"), std::string::npos);
  EXPECT_EQ(run("run --print-config --rt --no-rt").code, 1);
  EXPECT_EQ(run("run --print-config --preset fancy").code, 1);
  // The printed config reads back as the same config, preset included.
  const fs::path printed = tmp("printed.toml");
  std::ofstream(printed) << run("run --print-config --preset paper").out;
  EXPECT_EQ(run("run --print-config -c " + printed.string()).out.find("preset = \"paper\"") != std::string::npos, true);
  // A key the file sets wins over the preset; --preset overrides the file's preset.
  std::ofstream(printed) << "preset = \"paper\"\n[estimator]\nmode = \"refined\"\n";
  r = run("run --print-config -c " + printed.string());
  EXPECT_NE(r.out.find("# preset paper: refined estimator, tick trigger"), std::string::npos) << r.out;
  r = run("run --print-config --preset best -c " + printed.string());
  EXPECT_NE(r.out.find("# preset best: refined estimator, packet trigger"), std::string::npos) << r.out;
  fs::remove(printed);

  const fs::path json = tmp("run.json");
  r = run("run --duration-s 1.2 --preset paper --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("] paper paper/tick angle"), std::string::npos) << r.out;  // the status line
  EXPECT_NE(r.out.find("  preset paper: paper estimator, tick trigger\n"), std::string::npos) << r.out;
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["preset"], "paper");
  EXPECT_EQ(j["estimator_mode"], "paper");
  EXPECT_EQ(j["trigger"], "tick");
  fs::remove(json);
}

TEST(OptionsCli, sim_and_replay_default_to_the_refined_estimator_and_name_the_preset) {
  Result r = run("sim --scenario spin --print-config");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("preset = \"best\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mode = \"refined\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("early_packet_slices = 1\n"), std::string::npos) << r.out;
  r = run("sim --scenario spin --preset paper --print-config");
  EXPECT_NE(r.out.find("mode = \"paper\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("early_packet_slices = 8\n"), std::string::npos) << r.out;  // paper-era driver
  EXPECT_NE(r.out.find("container_interval_us = 10000\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("uart_delay_us = 250\n"), std::string::npos) << r.out;  // paper-era UART chain
  // --mode still overrides the preset's estimator.
  EXPECT_NE(run("sim --scenario spin --preset paper --mode refined --print-config").out.find("mode = \"refined\""),
            std::string::npos);
  r = run("sim --scenario spin --max-rate-dps 200 --duration-s 0.3 --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("preset best: refined estimator, tick trigger"), std::string::npos) << r.out;

  r = run("replay --print-config x.aedat");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("preset = \"best\"\nmode = \"refined\"\ntrigger = \"tick\""), std::string::npos) << r.out;
  r = run("replay --preset paper --print-config x.aedat");
  EXPECT_NE(r.out.find("preset = \"paper\"\nmode = \"paper\""), std::string::npos) << r.out;
}

// A recording whose timestamps jump by an hour is not ticked through millisecond by
// millisecond: the gap is skipped with one warning, and the ticks stay bounded by the data.
TEST(OptionsCli, replay_skips_a_timestamp_gap_with_a_warning) {
  const fs::path txt = tmp("gap.txt"), json = tmp("gap.json");
  {
    std::ofstream f(txt);
    f.setf(std::ios::fixed);
    f.precision(6);
    for (int i = 0; i < 2000; ++i) f << (i * 0.0001) << " " << (i % 240) << " " << (i % 180) << " " << (i % 2) << "\n";
    for (int i = 0; i < 2000; ++i)
      f << (3600.0 + i * 0.0001) << " " << (i % 240) << " " << (i % 180) << " " << (i % 2) << "\n";
  }
  Result r = run("replay --format text " + txt.string() + " --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("warning: the timestamps jump forward 1 times by more than --max-gap-s 1"), std::string::npos)
      << r.out;
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["gaps"], 1);
  EXPECT_LT(j["ticks"].get<int>(), 500);  // 0.4 s of data at 1 kHz, not 3.6 M ticks
  EXPECT_GT(j["gap_skipped_s"].get<double>(), 3599.0);
  // With a larger bound the gap is ticked through (and takes its 3.6 M ticks).
  r = run("replay --format text " + txt.string() + " --max-gap-s 4000 --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in2(json);
  EXPECT_GT(nlohmann::json::parse(in2)["ticks"].get<int>(), 3'000'000);
  fs::remove(txt);
  fs::remove(json);
}
