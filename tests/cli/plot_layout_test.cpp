// tests/cli/plot_layout_test.cpp — the layout check of the plot scripts (tools/plot_common.py) can fail.
//
// Small figures drawn through plot_common.save(): a clean one passes; one with a
// deliberately overlapping label, one with a legend over the data, one with a
// clipped title and one with crowded tick labels each fail with exit code 4 and
// a message naming the problem (docs/figures.md). The check on every real
// figure runs in experiment_cli_test (every plot of `experiment all --quick`).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_test_util.hpp"

namespace {

namespace fs = std::filesystem;

using horizon::test::cli::have_matplotlib;
using horizon::test::cli::Result;
Result run(const std::string& cmd) { return horizon::test::cli::capture(cmd + " 2>&1"); }  // stdout and stderr

// The staged copy of tools/plot_*.py next to the horizon executable (cmake/HorizonInstall.cmake).
const fs::path kTools = fs::path(HORIZON_BINARY_DIR) / "share" / "horizon" / "plot";

class PlotLayout : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 lacks matplotlib";
    ASSERT_TRUE(fs::exists(kTools / "plot_common.py")) << kTools;
    dir_ = fs::path(::testing::TempDir()) / ("horizon_plot_layout_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "figure.py") << R"(import sys
sys.path.insert(0, sys.argv[1])
from plot_common import figure, legend_right, save
case, out = sys.argv[2], sys.argv[3]
sys.argv[0] = "layout_" + case
fig, ax = figure(5.0, 3.5)
ax.plot([0, 1, 2, 3], [0, 1, 2, 3], "o-", label="data")
ax.set_xlabel("time [s]")
ax.set_ylabel("angle [°]")
ax.set_title("a figure")
if case == "clean":
    legend_right(ax)
elif case == "overlap":
    legend_right(ax)
    ax.annotate("first label", (0.05, 0.9), xycoords="axes fraction")
    ax.annotate("second label", (0.12, 0.9), xycoords="axes fraction")  # deliberately on top of the first
elif case == "legend_on_data":
    ax.legend(loc="center")  # the line runs through the middle of the axes
elif case == "clipped":
    fig.set_layout_engine("none")
    ax.set_title("a title far too long for this figure, running off both of its edges " * 2)
elif case == "crowded_ticks":
    legend_right(ax)
    ax.set_xticks([0, 1, 2, 3])
    ax.set_xticklabels(["paper_era_newest", "paper_era_paced", "low_latency", "paper_era"], fontsize=12)
save(fig, out)
)";
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  Result draw(const std::string& name) {
    const fs::path png = dir_ / (name + ".png");
    Result r = run("/usr/bin/python3 " + (dir_ / "figure.py").string() + " " + kTools.string() + " " + name + " " +
                   png.string());
    // The figure is written either way, to be looked at.
    EXPECT_TRUE(fs::exists(png)) << name << "\n" << r.out;
    return r;
  }
  // The layout check refuses the figure: exit 4, and `why` in its report.
  void expect_refused(const std::string& name, const std::string& why) {
    const Result r = draw(name);
    EXPECT_EQ(r.code, 4) << r.out;
    EXPECT_NE(r.out.find(why), std::string::npos) << r.out;
  }
  fs::path dir_;
};

TEST_F(PlotLayout, a_clean_figure_passes) {
  const Result r = draw("clean");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("layout check failed"), std::string::npos) << r.out;
}

TEST_F(PlotLayout, a_deliberately_overlapping_label_fails) {
  const Result r = draw("overlap");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("layout_overlap"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("text 'first label' overlaps text 'second label'"), std::string::npos) << r.out;
}

TEST_F(PlotLayout, a_legend_over_the_data_fails) { expect_refused("legend_on_data", "legend covers plotted data"); }

TEST_F(PlotLayout, a_clipped_title_fails) { expect_refused("clipped", "is clipped"); }

TEST_F(PlotLayout, crowded_tick_labels_fail) { expect_refused("crowded_ticks", "overlaps text 'paper_era_paced'"); }

}  // namespace
