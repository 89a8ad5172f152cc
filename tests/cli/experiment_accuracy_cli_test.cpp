// tests/cli/experiment_accuracy_cli_test.cpp — `horizon experiment accuracy --quick`
// (the CI form of the accuracy suite): one row per scene × speed with every mode,
// the refined estimator holding one spoke among eight, bad flags refused.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace {

struct Result {
  int code = -1;
  std::string out;
};

Result run(const std::string& args) {
  Result r;
  const std::string cmd = std::string(HORIZON_EXE) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST(ExperimentAccuracy, GIVEN_the_quick_suite_WHEN_run_THEN_refined_holds_one_spoke_and_every_mode_is_reported) {
  // The plot too, when matplotlib is there: a figure failing its layout check exits with 3.
  const bool plots = std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("horizon_accuracy_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const Result r = run("experiment accuracy --quick --json -" + (plots ? " --plot " + dir.string() : std::string()));
  ASSERT_EQ(r.code, 0) << r.out;
  if (plots) {
    EXPECT_TRUE(std::filesystem::exists(dir / "accuracy.png"));
  }
  std::filesystem::remove_all(dir);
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
}

TEST(ExperimentAccuracy, GIVEN_an_unknown_scene_or_bad_seeds_WHEN_run_THEN_it_is_a_usage_error) {
  EXPECT_EQ(run("experiment accuracy --quick --scenes nowhere").code, 1);
  EXPECT_EQ(run("experiment accuracy --quick --seeds 0").code, 1);
}

}  // namespace
