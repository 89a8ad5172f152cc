// tests/cli/experiment_cli_test.cpp — `horizon experiment` end to end: numbers, plots, errors.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "cli_test_util.hpp"

namespace {

namespace fs = std::filesystem;

using horizon::test::cli::have_matplotlib;
using horizon::test::cli::Result;
Result run(const std::string& args) { return horizon::test::cli::horizon_stdout(args); }
Result run_err(const std::string& args) { return horizon::test::cli::horizon_stderr(args); }
/// The JSON a command printed (`--json -`); a command that fails ends the test with its output.
nlohmann::json run_json(const std::string& args) {
  const Result r = run(args);
  if (r.code != 0) throw std::runtime_error("horizon " + args + ": exit " + std::to_string(r.code) + "\n" + r.out);
  return nlohmann::json::parse(r.out);
}

fs::path temp_dir(const std::string& name) {
  // Per process: several builds of the suite may run at once on one machine.
  fs::path d = fs::path(::testing::TempDir()) / ("horizon_experiment_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void expect_png(const fs::path& p) {
  ASSERT_TRUE(fs::exists(p)) << p;
  EXPECT_GT(fs::file_size(p), 1000u) << p;
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG") << p;
}

/// The figures a command drew into d are PNGs; the test is skipped where /usr/bin/python3 lacks
/// matplotlib (the command then warns and draws none). Call it last.
void expect_plots(const fs::path& d, std::initializer_list<const char*> pngs) {
  if (!have_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 lacks matplotlib";
  for (const char* png : pngs) expect_png(d / png);
}

TEST(ExperimentCli, help_lists_every_subcommand) {
  const Result r = run("experiment --help");
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"rmse-speed", "step", "bode", "inertia", "thrust-map", "latency", "all"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
    EXPECT_EQ(run(std::string("experiment ") + s + " --help").code, 0) << s;
  }
}

TEST(ExperimentCli, thrust_map_fits_and_writes_config_section) {
  const fs::path d = temp_dir("thrust");
  {
    std::ofstream f(d / "lc.csv");
    f << "# load cell\nrotor,duty,thrust_n\n";
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k <= 10; ++k) {
        const double duty = k / 10.0;
        f << r << "," << duty << "," << (r ? 3.0 : 2.5) * duty * duty + 0.8 * duty + 0.05 << "\n";
      }
    }
  }
  const auto j = run_json("experiment thrust-map --json - --data " + (d / "lc.csv").string() + " --out " +
                          (d / "map.toml").string());
  EXPECT_NEAR(j["rotor0"]["a"].get<double>(), 2.5, 1e-6);
  EXPECT_NEAR(j["rotor1"]["a"].get<double>(), 3.0, 1e-6);
  EXPECT_NEAR(j["rotor1"]["b"].get<double>(), 0.8, 1e-6);
  EXPECT_NEAR(j["rotor1"]["c"].get<double>(), 0.05, 1e-6);
  std::ifstream toml(d / "map.toml");
  const std::string text((std::istreambuf_iterator<char>(toml)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("[thrust_map]"), std::string::npos);
  EXPECT_NE(text.find("rotor0 = [2.5, 0.8, 0.05]"), std::string::npos) << text;
  {
    std::ofstream f(d / "bad.csv");
    f << "duty,thrust_n\n0.1,0.2\n1.5,3\n";
  }
  const Result bad = run_err("experiment thrust-map --data " + (d / "bad.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("bad.csv:3"), std::string::npos) << bad.out;
}

// A tick log whose estimate lags the truth by `lag_s` during a speed ramp.
void write_lagged_log(const fs::path& p, double lag_s) {
  std::ofstream f(p);
  f << "t_us,est_angle_deg,est_rate_dps,meas_valid,votes,true_angle_deg,true_rate_dps\n";
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 0.5);
  const double accel = 400.0;  // °/s²
  for (int k = 0; k < 3000; ++k) {
    const double t = k * 1e-3;
    const double truth = 0.5 * accel * t * t;
    const double tl = std::max(0.0, t - lag_s);
    f << k * 1000 << "," << 0.5 * accel * tl * tl + n(rng) << "," << accel * tl << ",1,60," << truth << "," << accel * t
      << "\n";
  }
}

TEST(ExperimentCli, rmse_speed_on_a_log_recovers_the_lag_and_plots_it) {
  const fs::path d = temp_dir("rmse");
  write_lagged_log(d / "log.csv", 0.008);
  const auto j = run_json("experiment rmse-speed --json - --skip-s 0.1 --log-in " + (d / "log.csv").string() +
                          " --plot " + d.string());
  EXPECT_NEAR(j["bias"]["delay_ms"].get<double>(), 8.0, 0.3);
  ASSERT_TRUE(j["linear"]["ok"].get<bool>());
  EXPECT_NEAR(j["linear"]["delay_ms"].get<double>(), 8.0, 1.0);
  // The JSON behind the plot carries the same numbers.
  std::ifstream pj(d / "rmse_speed.json");
  const auto plotted = nlohmann::json::parse(pj);
  EXPECT_EQ(plotted["points"].size(), j["points"].size());
  EXPECT_DOUBLE_EQ(plotted["linear"]["delay_ms"].get<double>(), j["linear"]["delay_ms"].get<double>());
  expect_plots(d, {"rmse_speed.png", "angle.png"});
}

TEST(ExperimentCli, rmse_speed_rejects_a_log_without_truth) {
  const fs::path d = temp_dir("notruth");
  {
    std::ofstream f(d / "log.csv");
    f << "t_us,est_angle_deg\n1000,1\n2000,2\n";
  }
  const Result r = run_err("experiment rmse-speed --log-in " + (d / "log.csv").string());
  EXPECT_EQ(r.code, 2);  // bad input data (docs/cli.md)
  EXPECT_NE(r.out.find("horizon experiment rmse-speed: error: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("true_angle_deg"), std::string::npos) << r.out;
  {
    std::ofstream f(d / "broken.csv");
    f << "t_us,est_angle_deg,true_angle_deg\n1000,1,1\n2000,x,2\n";
  }
  const Result b = run_err("experiment rmse-speed --log-in " + (d / "broken.csv").string());
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.out.find("broken.csv:3"), std::string::npos) << b.out;
}

TEST(ExperimentCli, bode_on_a_known_model_recovers_parameters_within_5_percent) {
  const fs::path d = temp_dir("bode");
  const auto j = run_json(
      "experiment bode --plant model --model-wn 8 --model-zeta 0.6 --model-t-s 0.02 --model-td-s 0.01 "
      "--w-min 0.5 --w-max 60 --points 16 --json - --plot " +
      d.string());
  const auto& m = j["series"][0]["fit"]["model"];
  EXPECT_NEAR(m["wn_rad_s"].get<double>(), 8.0, 0.4);
  EXPECT_NEAR(m["zeta"].get<double>(), 0.6, 0.03);
  EXPECT_NEAR(m["T_s"].get<double>(), 0.02, 0.001);
  EXPECT_NEAR(m["Td_s"].get<double>(), 0.01, 0.0005);
  expect_plots(d, {"bode.png"});
}

TEST(ExperimentCli, bode_model_with_a_delayed_second_output_recovers_td_and_the_delay) {
  // The model plant with Td = 2.8 ms and a second output seen through an 11.1 ms
  // delay: the joint fit (K, ωn, ζ, T shared) and the model-free phase slope.
  const fs::path d = temp_dir("bode_joint");
  const auto j = run_json(
      "experiment bode --plant model --model-wn 6.69 --model-zeta 0.7 --model-t-s 0.03 --model-td-s 0.0028 "
      "--model-feedback-delay-s 0.0111 --json - --plot " +
      d.string());
  const auto& s = j["series"][0];
  EXPECT_NEAR(s["joint_weighted"]["Td_true_s"].get<double>(), 0.0028, 0.05 * 0.0028);
  EXPECT_NEAR(s["joint_weighted"]["Td_difference_s"].get<double>(), 0.0111, 0.05 * 0.0111);
  EXPECT_NEAR(s["ratio"]["delay_s"].get<double>(), 0.0111, 0.05 * 0.0111);
  // Every point has its batch-means σ and the SNR verdict.
  for (const auto& p : s["points"]) {
    EXPECT_GT(p["gain_sigma_db"].get<double>(), 0.0);
    EXPECT_TRUE(p["kept"].get<bool>());
  }
  EXPECT_EQ(s["feedback_output"]["points"].size(), s["points"].size());
  expect_plots(d, {"bode.png"});
}

TEST(ExperimentCli, bode_seeds_repeats_the_sweep_and_summarises_every_delay) {
  // Three seeds of the model plant (Td 2.8 ms, second output 11.1 ms behind):
  // one summary row per fitted delay, medians at the known values, and the
  // per-seed values really differ (the noise changes with the seed).
  const auto j = run_json(
      "experiment bode --plant model --model-wn 6.69 --model-zeta 0.7 --model-t-s 0.03 --model-td-s 0.0028 "
      "--model-feedback-delay-s 0.0111 --model-noise-deg 0.2 --seeds 3 --seed 7 --json -");
  ASSERT_EQ(j["repeat"].size(), 1u);
  const auto& rep = j["repeat"][0];
  EXPECT_EQ(rep["seeds"], nlohmann::json({7, 8, 9}));
  auto find = [&](const std::string& name) -> const nlohmann::json& {
    for (const auto& q : rep["quantities"])
      if (q["name"] == name) return q;
    ADD_FAILURE() << "no quantity " << name;
    return rep;
  };
  const auto& d = find("model-free D (feedback behind true) [ms]");
  ASSERT_EQ(d["values"].size(), 3u);
  EXPECT_NEAR(d["median"].get<double>(), 11.1, 0.05 * 11.1);
  EXPECT_LE(d["min"].get<double>(), d["median"].get<double>());
  EXPECT_GE(d["max"].get<double>(), d["median"].get<double>());
  EXPECT_NE(d["values"][0].get<double>(), d["values"][1].get<double>());
  const auto& td = find("plain fit Td, true angle [ms]");
  EXPECT_NEAR(td["median"].get<double>(), 2.8, 0.1 * 2.8);
  // The first seed's full result is the series, as without --seeds.
  EXPECT_NEAR(j["series"][0]["ratio"]["delay_s"].get<double>() * 1e3, d["values"][0].get<double>(), 1e-9);
  const Result bad = run_err("experiment bode --plant model --seeds 0");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("--seeds"), std::string::npos) << bad.out;
}

TEST(ExperimentCli, container_host_loop_puts_a_container_hold_on_the_encoder_loop) {
  // A control step once per 10 ms paper-era container: the reference is sampled
  // and the command held, so the true-angle output gains ≈ 5 ms of dead time
  // (half the container) and the held encoder reading lags the truth by ≈ 5 ms.
  // With a control step every tick neither happens.
  const std::string grid = " --points 6 --w-min 1 --w-max 20 --min-analysis-s 3 --settle-s 1 --json -";
  const Result per_tick = run("experiment bode --feedback encoder --driver paper-era" + grid);
  const Result cont = run("experiment bode --feedback encoder --driver paper-era --host-loop container" + grid);
  ASSERT_EQ(per_tick.code, 0) << per_tick.out;
  ASSERT_EQ(cont.code, 0) << cont.out;
  const auto a = nlohmann::json::parse(per_tick.out)["series"][0], b = nlohmann::json::parse(cont.out)["series"][0];
  const double td_a = a["fit"]["model"]["Td_s"].get<double>() * 1e3,
               td_b = b["fit"]["model"]["Td_s"].get<double>() * 1e3;
  EXPECT_NEAR(td_b - td_a, 5.0, 1.5) << td_a << " → " << td_b;
  EXPECT_NEAR(a["ratio"]["delay_s"].get<double>() * 1e3, 0.0, 0.3);
  EXPECT_NEAR(b["ratio"]["delay_s"].get<double>() * 1e3, 5.0, 1.0);
  const Result bad = run_err("experiment bode --host-loop sometimes");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.out.find("container"), std::string::npos) << bad.out;
}

TEST(ExperimentCli, all_quick_writes_every_section_plot_and_the_numbers_behind_them) {
  // The whole report on the --quick grid (about a minute): every section, the
  // results.json the tables come from, and the plots.
  const fs::path d = temp_dir("all");
  const Result r = run("experiment all --quick --quiet --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream md_in(d / "report.md");
  const std::string md((std::istreambuf_iterator<char>(md_in)), std::istreambuf_iterator<char>());
  for (const char* h : {"## 1. RMSE vs angular speed", "## 2. 90° step", "## 3. Closed-loop Bode fit", "### 3c.",
                        "### 3d. Repeatability", "## 4. Inertia", "## 5. Latency budget", "## 6. Summary",
                        "## 7. What the paper's own numbers imply", "Reading A", "Reading B"}) {
    EXPECT_NE(md.find(h), std::string::npos) << h;
  }
  std::ifstream js(d / "results.json");
  const auto j = nlohmann::json::parse(js);
  ASSERT_GE(j["summary"].size(), 5u);
  ASSERT_EQ(j["bode_repeat"].size(), 2u);
  EXPECT_EQ(j["bode_repeat"][0]["seeds"].size(), 2u);
  const auto& pi = j["paper_implied"];
  const double fwd = pi["forward_td_horizon_ms"].get<double>();
  EXPECT_GT(fwd, 0.3);
  EXPECT_LT(fwd, 3.0);
  EXPECT_NEAR(pi["forward_td_from_paper_ms"].get<double>(), 13.8 - 12.0, 1e-9);
  EXPECT_NEAR(pi["encoder_feedback_delay_required_ms"].get<double>(), 5.9 - fwd, 1e-9);
  // The container host loop adds about half a container (5 ms) of forward delay.
  EXPECT_NEAR(pi["encoder_container_loop_td_true_ms"].get<double>() - fwd, 5.0, 1.5);
  EXPECT_NEAR(pi["encoder_model_free_d_ms"].get<double>(), 0.0, 0.3);
  // The paced vision loop's estimate lags the truth by the paced lag plus the estimator's own lag.
  EXPECT_GT(pi["vision_model_free_d_ms"].get<double>(), 11.0);
  EXPECT_LT(pi["vision_model_free_d_ms"].get<double>(), 17.0);
  // Honest statistics (docs/figures.md): no RMSE-slope fit from fewer than 4 points (the quick grid has at
  // most 3 above the floor), the step table's lag behind the encoder run, no negative stage drawn.
  for (const auto& [key, sweep] : j["rmse_speed"].items()) {
    if (sweep["linear"]["points_used"].get<int>() < 4) {
      EXPECT_FALSE(sweep["linear"]["ok"].get<bool>()) << key;
      EXPECT_NE(sweep["linear"]["status"].get<std::string>().find("too few points"), std::string::npos) << key;
    }
  }
  EXPECT_EQ(md.find(" ± 0.00 |"), std::string::npos) << "a fit without uncertainty is reported";
  EXPECT_NE(md.find("not reported: too few points"), std::string::npos);
  ASSERT_EQ(j["step"].size(), 3u);
  EXPECT_FALSE(j["step"][0].contains("lag_behind_encoder"));
  // The low-latency vision response rises as fast as the encoder's but about 0.25 s later.
  EXPECT_NEAR(j["step"][1]["lag_behind_encoder"]["lag_ms"].get<double>(), 250.0, 60.0);
  for (const auto& b : j["latency"]) {
    for (const auto& st : b["stages"]) {
      EXPECT_EQ(st["resolved"].get<bool>(), st["mean_ms"].get<double>() >= 0.0) << st["name"];
      if (!st["resolved"].get<bool>()) {
        const std::string cell = "| " + st["name"].get<std::string>() + " | not resolved (";
        EXPECT_NE(md.find(cell), std::string::npos) << cell;
      }
    }
  }
  if (!have_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 lacks matplotlib";
  // Exit code 0 above: every figure passed its layout check (a failure exits 3 and is named here).
  EXPECT_EQ(md.find("skipped"), std::string::npos);
  EXPECT_EQ(md.find("FAILED its layout check"), std::string::npos);
  for (const char* png :
       {"rmse_speed.png", "step.png", "bode.png", "bode_ff.png", "latency.png", "angle_0.png", "angle_1.png",
        "bode_paper_era_vision.png", "bode_paper_era_encoder.png", "bode_repeat.png"}) {
    expect_png(d / png);
  }
  // The paper's numbers are on the figures of its Figs. 6 and 8.
  std::ifstream bj(d / "bode.json");
  const auto bode = nlohmann::json::parse(bj);
  EXPECT_DOUBLE_EQ(bode["paper"]["wn_rad_s"].get<double>(), 6.69);
  EXPECT_DOUBLE_EQ(bode["paper"]["td_ms"]["vision"].get<double>(), 13.8);
  std::ifstream rj(d / "rmse_speed.json");
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(rj)["paper"]["delay_ms"].get<double>(), 12.0);
}

TEST(ExperimentCli, a_layout_failure_of_a_figure_fails_the_command) {
  // A plot script whose figure fails its layout check (here: a stand-in tools directory
  // whose plot_latency.py exits with the check's code) makes the command fail with 3.
  if (!have_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 lacks matplotlib";
  const fs::path d = temp_dir("layout_fail");
  fs::create_directories(d / "tools");
  std::ofstream(d / "tools" / "plot_common.py") << "\n";
  std::ofstream(d / "tools" / "plot_latency.py")
      << "import sys\nsys.stderr.write('plot_latency.py: layout check failed: legend covers plotted data\\n')\n"
         "open(sys.argv[2], 'wb').write(b'x')\nsys.exit(4)\n";
  ::setenv("HORIZON_TOOLS_DIR", (d / "tools").c_str(), 1);
  const Result r =
      run_err("experiment latency --rates-dps 300,600,900 --duration-s 0.3 --quiet --plot " + (d / "out").string());
  ::unsetenv("HORIZON_TOOLS_DIR");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("failed its layout check"), std::string::npos) << r.out;
}

TEST(ExperimentCli, sim_lists_a_speed_bin_of_too_few_ticks_instead_of_its_rmse) {
  // The ramp to 800 °/s ends with one tick in the 800–900 °/s bin: not an RMSE (docs/figures.md).
  const fs::path d = temp_dir("sim_bins");
  const Result r =
      run("sim --scenario ramp --max-rate-dps 800 --duration-s 2 --quiet --json " + (d / "sum.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("too few ticks (< 20) to report, bin centre (ticks): 850 ("), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(" 850:"), std::string::npos) << r.out;
  std::ifstream js(d / "sum.json");
  const auto j = nlohmann::json::parse(js);
  ASSERT_FALSE(j["rmse_by_speed"].empty());
  for (const auto& b : j["rmse_by_speed"]) EXPECT_GE(b["ticks"].get<int>(), 20) << b;
  ASSERT_EQ(j["rmse_by_speed_too_few"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["rmse_by_speed_too_few"][0]["speed_dps"].get<double>(), 850.0);
  EXPECT_LT(j["rmse_by_speed_too_few"][0]["ticks"].get<int>(), 20);
  EXPECT_FALSE(j["rmse_by_speed_too_few"][0].contains("rmse_deg"));
}

TEST(ExperimentCli, inertia_from_paper_natural_frequency) {
  const auto j = run_json("experiment inertia --wn 6.69 --json -");
  EXPECT_NEAR(j["inertia_kg_m2"].get<double>(), 0.00788, 0.00001);
  EXPECT_NEAR(j["tau_s"].get<double>(), 0.149, 0.001);
}

TEST(ExperimentCli, inertia_by_the_papers_method_on_the_simulated_pd_loop) {
  // α̇_des = 0 (the default for bode/inertia), encoder feedback, 6 frequencies.
  const fs::path d = temp_dir("inertia");
  const auto j = run_json("experiment inertia --w-min 1 --points 6 --quiet --json - --plot " + d.string());
  EXPECT_FALSE(j["bode"]["rate_feedforward"].get<bool>());
  EXPECT_EQ(j["wn_from"], "paper model fit");
  // kp/ωn² alone is biased low by the 30 ms motor lag inside the loop ...
  EXPECT_LT(j["inertia_error_pct"].get<double>(), -20.0);
  // ... the same fit's lag T corrects it: J = kp(1 + 2ζωnT)/ωn² within 5 %.
  EXPECT_LT(std::abs(j["third_order"]["inertia_error_pct"].get<double>()), 5.0);
  EXPECT_NEAR(j["third_order"]["kd_implied"].get<double>(), 0.071, 0.005);
  EXPECT_LT(std::abs(j["loop_fit_inertia_error_pct"].get<double>()), 5.0);
  // The plotted JSON carries the same fit.
  std::ifstream pj(d / "inertia_bode.json");
  const auto plotted = nlohmann::json::parse(pj);
  EXPECT_DOUBLE_EQ(plotted["series"][0]["fit"]["model"]["wn_rad_s"].get<double>(), j["wn_rad_s"].get<double>());
  EXPECT_FALSE(plotted["series"][0]["fit_loop"]["rate_feedforward"].get<bool>());
  expect_plots(d, {"inertia_bode.png"});
}

TEST(ExperimentCli, paced_host_loop_lags_by_the_worst_case_delivery_delay) {
  // Paper-era driver + a host loop paced in camera time: 10 ms containers +
  // 1 ms early packet + 50 µs USB + 205 µs bus time of an 8 KiB transfer.
  const Result r =
      run("experiment rmse-speed --driver paper-era --host-loop paced --rates-dps 200,500,800 --duration-s 0.7 --quiet "
          "--json -");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["bias"]["delay_ms"].get<double>(), 11.255, 0.5) << r.out;
}

TEST(ExperimentCli, step_in_simulation_reports_metrics_and_plot) {
  const fs::path d = temp_dir("step");
  const auto j = run_json("experiment step --feedback encoder --duration-s 2.5 --quiet --json - --plot " + d.string());
  ASSERT_EQ(j["runs"].size(), 1u);
  const auto& m = j["runs"][0]["metrics"];
  EXPECT_TRUE(m["rose"].get<bool>());
  EXPECT_GT(m["rise_time_s"].get<double>(), 0.05);
  EXPECT_LT(m["rise_time_s"].get<double>(), 1.0);
  std::ifstream pj(d / "step.json");
  const auto plotted = nlohmann::json::parse(pj);
  EXPECT_DOUBLE_EQ(plotted["series"][0]["metrics"]["rise_time_s"].get<double>(), m["rise_time_s"].get<double>());
  expect_plots(d, {"step.png"});
}

TEST(ExperimentCli, latency_budget_sums_its_stages) {
  const fs::path d = temp_dir("latency");
  const auto j =
      run_json("experiment latency --rates-dps 300,600,900 --duration-s 0.6 --quiet --json - --plot " + d.string());
  const auto& b = j["budgets"][0];
  double sum = 0;
  for (const auto& s : b["stages"]) {
    if (s["path"] == "estimation") sum += s["mean_ms"].get<double>();
  }
  EXPECT_NEAR(sum, b["estimation_budget_ms"].get<double>(), 1e-9);
  EXPECT_GE(b["stages"].size(), 5u);
  expect_plots(d, {"latency.png"});
}

TEST(ExperimentCli, bad_flags_give_clear_errors) {
  // Exit codes of docs/cli.md: 1 for what was typed, 2 for a file that cannot be read; one line naming the flag.
  struct Case {
    const char* args;
    int code;
    const char* needle;
  };
  for (const Case& c : {
           Case{"experiment rmse-speed --driver warp-drive", 1, "warp-drive"},
           Case{"experiment bode --plant sim --feedback telepathy", 1, "telepathy"},
           Case{"experiment rmse-speed --host-loop sometimes", 1, "sometimes"},
           Case{"experiment bode --actuator pigeon", 1, "pigeon"},
           Case{"experiment bode --plant model --model-feedback-delay-s -1", 1, "--model-feedback-delay-s"},
           Case{"experiment bode --plant model --segments 1", 1, "--segments"},
           Case{"experiment bode --w-min 10 --w-max 1", 1, "horizon experiment bode: error: "},
           Case{"experiment bode --no-such-flag", 1, "--no-such-flag"},  // CLI11's own parse error
           Case{"experiment thrust-map --data /nonexistent/file.csv", 2, "/nonexistent/file.csv"},
       }) {
    const Result r = run_err(c.args);
    EXPECT_EQ(r.code, c.code) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
  }
}

TEST(ExperimentCli, accuracy_quick_holds_one_spoke_among_eight_and_reports_every_mode) {
  // The CI form of the accuracy suite (docs/estimator.md, "Accuracy suite"), with its plot.
  const fs::path d = temp_dir("accuracy");
  const bool plots = have_matplotlib();
  const Result r = run("experiment accuracy --quick --json -" + (plots ? " --plot " + d.string() : std::string()));
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["sim"].size(), 4U);
  bool saw_spokes = false;
  for (const auto& row : j["sim"]) {
    for (const char* m : {"paper", "refined", "refined-gated"}) {
      ASSERT_TRUE(row["modes"].contains(m)) << row.dump();
      EXPECT_GT(row["modes"][m]["ticks"].get<int>(), 500);
    }
    const auto& ref = row["modes"]["refined"];
    if (row["scene"] == "spokes8") {
      saw_spokes = true;
      EXPECT_EQ(ref["line_switches"].get<int>(), 0);
      EXPECT_EQ(ref["hops"].get<int>(), 0);
      EXPECT_LT(ref["orientation_rmse_deg"].get<double>(), 1.0);
      // The paper's 40-vote rule cannot see four lines of 20 events each.
      EXPECT_LT(row["modes"]["paper"]["valid_fraction"].get<double>(), 0.2);
    }
    if (row["scene"] == "disk") {
      EXPECT_LT(ref["orientation_rmse_deg"].get<double>(), 0.2);
      EXPECT_LT(ref["rmse_360_deg"].get<double>(), 0.2);  // the dark side found
      EXPECT_GT(ref["valid_fraction"].get<double>(), 0.95);
    }
  }
  EXPECT_TRUE(saw_spokes);
  if (plots) expect_png(d / "accuracy.png");
  EXPECT_EQ(run("experiment accuracy --quick --scenes nowhere").code, 1);
  EXPECT_EQ(run("experiment accuracy --quick --seeds 0").code, 1);
}

}  // namespace
