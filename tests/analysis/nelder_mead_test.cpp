// tests/analysis/nelder_mead_test.cpp — the simplex finds known minima.
#include "horizon/analysis/nelder_mead.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace horizon::analysis {
namespace {

TEST(NelderMead, finds_rosenbrock_minimum_at_one_one) {
  const Objective rosen = [](const Eigen::VectorXd& x) {
    return 100.0 * std::pow(x(1) - x(0) * x(0), 2) + std::pow(1.0 - x(0), 2);
  };
  const NelderMeadResult r = nelder_mead(rosen, Eigen::Vector2d(-1.2, 1.0));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x(0), 1.0, 1e-5);
  EXPECT_NEAR(r.x(1), 1.0, 1e-5);
  EXPECT_LT(r.f, 1e-10);
}

TEST(NelderMead, finds_shifted_quadratic_bowl_in_five_dimensions) {
  Eigen::VectorXd centre(5);
  centre << 1.0, -2.0, 3.0, 0.5, -0.25;
  const Objective bowl = [&](const Eigen::VectorXd& x) {
    double s = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) s += static_cast<double>(i + 1) * std::pow(x(i) - centre(i), 2);
    return s + 7.0;
  };
  const NelderMeadResult r = nelder_mead(bowl, Eigen::VectorXd::Zero(5));
  for (Eigen::Index i = 0; i < 5; ++i) EXPECT_NEAR(r.x(i), centre(i), 1e-4) << i;
  EXPECT_NEAR(r.f, 7.0, 1e-8);
}

TEST(NelderMead, minimises_l1_cost_with_kink) {
  const Objective l1 = [](const Eigen::VectorXd& x) { return std::abs(x(0) - 0.3) + 2.0 * std::abs(x(1) + 0.7); };
  const NelderMeadResult r = nelder_mead(l1, Eigen::Vector2d(2.0, 2.0));
  EXPECT_NEAR(r.x(0), 0.3, 1e-5);
  EXPECT_NEAR(r.x(1), -0.7, 1e-5);
}

TEST(NelderMead, treats_non_finite_values_as_infinitely_bad) {
  // log barrier: undefined for x ≤ 0; minimum of x − log x at x = 1.
  const Objective f = [](const Eigen::VectorXd& x) { return x(0) > 0 ? x(0) - std::log(x(0)) : std::nan(""); };
  const NelderMeadResult r = nelder_mead(f, Eigen::VectorXd::Constant(1, 0.05));
  EXPECT_NEAR(r.x(0), 1.0, 1e-4);
}

TEST(NelderMead, multistart_escapes_local_minimum_of_double_well) {
  // f = (x² − 1)² + 0.3·x: global minimum near x = −1.04, local one near +0.96.
  const Objective well = [](const Eigen::VectorXd& x) { return std::pow(x(0) * x(0) - 1.0, 2) + 0.3 * x(0); };
  NelderMeadOptions o;
  o.initial_step = 0.05;
  const NelderMeadResult local = nelder_mead(well, Eigen::VectorXd::Constant(1, 1.2), o);
  EXPECT_GT(local.x(0), 0.0);
  std::vector<Eigen::VectorXd> starts{Eigen::VectorXd::Constant(1, 1.2)};
  for (auto& s : random_starts(Eigen::VectorXd::Constant(1, -2.0), Eigen::VectorXd::Constant(1, 2.0), 8, 42)) {
    starts.push_back(s);
  }
  const NelderMeadResult global = nelder_mead_multistart(well, starts, o);
  EXPECT_LT(global.x(0), -1.0);
  EXPECT_LT(global.f, local.f);
}

TEST(NelderMead, random_starts_are_deterministic_and_inside_box) {
  const Eigen::Vector2d lo(-1, 10), hi(1, 20);
  const auto a = random_starts(lo, hi, 20, 7), b = random_starts(lo, hi, 20, 7);
  ASSERT_EQ(a.size(), 20u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]);
    EXPECT_TRUE((a[i].array() >= lo.array()).all() && (a[i].array() <= hi.array()).all());
  }
}

TEST(NelderMead, rejects_empty_start) {
  const Objective f = [](const Eigen::VectorXd&) { return 0.0; };
  EXPECT_THROW((void)nelder_mead(f, Eigen::VectorXd()), std::invalid_argument);
  EXPECT_THROW((void)nelder_mead_multistart(f, std::span<const Eigen::VectorXd>()), std::invalid_argument);
}

}  // namespace
}  // namespace horizon::analysis
