// Known answers of the conditions from the thesis: the five-bar determinant (4.12),
// (5.20) for the flexible five-bar (with the sign of errata 2), Examples 3.3.2, 3.3.3 and
// 3.3.5, and the along-path search finding failures between samples.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "pfgen/analysis/check.hpp"
#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::RandomStates;

double det_dh_gv(const Derived& d, const Eigen::VectorXd& q) {
  const Evaluation e = d.evaluator->evaluate(q, Eigen::VectorXd::Zero(q.size()));
  const long n = q.size();
  return (e.dh * e.g.bottomRows(n)).determinant();
}

TEST(ConditionsTest, FiveBarDeterminantSymbolicAndAtRandomStates) {
  Derived d = testing::derive("models/five_bar.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value());
  EXPECT_EQ(*c326.expression, "l1*l4*sin(q1-q2)/(M11*M22)");
  EXPECT_EQ(c326.form, "det(dh*g_v)");
  EXPECT_TRUE(c315.sufficient_only);
  RandomStates rng(3);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = rng.vector(2, -M_PI, M_PI);
    const double expected = 0.3 * 0.593 * std::sin(q[0] - q[1]) / (0.32 * 0.05);  // (4.12)
    EXPECT_NEAR(det_dh_gv(d, q), expected, 1e-13 * std::abs(expected) + 1e-14);
  }
}

TEST(ConditionsTest, SymbolicFormIsTheSameInSeparateRuns) {
  // GiNaC's term order follows memory addresses; the canonical printer must not.
  std::string first;
  for (int run = 0; run < 3; ++run) {
    std::string out, err;
    ASSERT_EQ(testing::run_pfgen({"check", "models/flexible_five_bar.toml", "--json"}, out, err),
              0);
    if (run == 0) first = out;
    EXPECT_EQ(out, first);
  }
}

TEST(ConditionsTest, FlexibleFiveBarDeterminantIsMinus5_20) {
  Derived d = testing::derive("models/flexible_five_bar.toml");
  const Model& m = d.model;
  auto param = [&](const std::string& name) {
    for (const auto& p : m.parameters) {
      if (p.name == name) return p.value;
    }
    return std::nan("");
  };
  const double M11 = param("M11"), M22 = param("M22"), I0 = param("I0"), l1 = param("l1"),
               l = param("l"), rho = param("rho");
  const double Phi[3] = {param("Phi4"), param("Phi5"), param("Phi6")};
  const double Phia[3] = {param("Phi4a"), param("Phi5a"), param("Phi6a")};
  const double phil[3] = {param("phi4l"), param("phi5l"), param("phi6l")};
  RandomStates rng(17);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd q = rng.vector(6, -1.5, 1.5);
    const double c1 = std::cos(q[0]), c2 = std::cos(q[1]);
    double sum_psi2 = 0, sum_psi_phi = 0;
    for (int j = 0; j < 3; ++j) {
      const double psi = l1 * Phi[j] * c1 - Phia[j] * c2;
      sum_psi2 += psi * psi;
      sum_psi_phi += psi * phil[j];
    }
    const double mprime = M11 * c1 * c1 + M22 * c2 * c2 + I0 - rho * rho * sum_psi2;
    const double printed = l * l1 / (M11 * M22 * mprime) * std::sin(q[0] - q[1]) *
                           (l1 * c1 - l * c2 - rho * sum_psi_phi);  // (5.20)
    EXPECT_NEAR(det_dh_gv(d, q), -printed, 1e-12 * (1 + std::abs(printed))) << "state " << k;
  }
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  ASSERT_TRUE(c326.expression.has_value());
  EXPECT_NE(c326.expression->find("sin(q1-q2)"), std::string::npos) << *c326.expression;
}

TEST(ConditionsTest, Example3_3_2FailsExactlyAtTheTwoPoles) {
  Derived d = testing::derive("models/puck_one_force_circle.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  EXPECT_EQ(c315.expression.value_or(""), "2*x1/M");
  EXPECT_FALSE(c326.applies);
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_FALSE(a.transversal_ok);
  EXPECT_FALSE(a.tangential_ok);
  EXPECT_TRUE(a.ik_failures.empty());
  ASSERT_EQ(a.failures.size(), 2u);
  EXPECT_NEAR(a.failures[0].theta, M_PI / 2, 1e-12);
  EXPECT_NEAR(a.failures[1].theta, 3 * M_PI / 2, 1e-12);
  EXPECT_NEAR(a.failures[0].y[0], 0.0, 1e-12);
  EXPECT_NEAR(a.failures[0].y[1], 1.0, 1e-12);
  EXPECT_NEAR(a.failures[1].y[1], -1.0, 1e-12);
  EXPECT_EQ(a.failures[0].condition, "3.15");
  EXPECT_EQ(a.failures[0].sample, 64);
  EXPECT_EQ(a.failures[1].sample, 192);
  EXPECT_LT(a.min_margin_3_15, 1e-12);
}

TEST(ConditionsTest, FailuresBetweenSamplesAreLocatedByBisection) {
  // 7 samples of the unit circle miss both poles of Example 3.3.2.
  std::string text = testing::read_file(testing::source_path("models/puck_one_force_circle.toml"));
  text.replace(text.find("samples = 256"), 13, "samples = 7");
  const Model model = load_model_from_string(text, "seven.toml");
  const Mechanics mech = derive_mechanics(model);
  const ControlQuantities control = derive_control(model);
  const Evaluator ev(model, mech, control);
  const AlongPathResult a = check_along_path(model, ev);
  ASSERT_EQ(a.failures.size(), 2u);
  EXPECT_NEAR(a.failures[0].theta, M_PI / 2, 1e-9);
  EXPECT_NEAR(a.failures[1].theta, 3 * M_PI / 2, 1e-9);
  EXPECT_EQ(a.failures[0].sample, -1);  // located between samples
  EXPECT_LT(a.min_margin_3_15, 1e-8);
}

TEST(ConditionsTest, Example3_3_3HoldsAlongTheWholeLine) {
  Derived d = testing::derive("models/puck_one_force_line.toml");
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_TRUE(a.transversal_ok);
  EXPECT_TRUE(a.failures.empty());
  EXPECT_EQ(a.samples, 101);
  // [dh g_v | kappa] = [[1/M, 1], [0, 1]]/normalized: smallest singular value of
  // [[1, 1/sqrt2], [0, 1/sqrt2]] is 0.5411961...
  EXPECT_NEAR(a.min_margin_3_15, 0.54119610014619701, 1e-12);
}

TEST(ConditionsTest, Example3_3_5HasRankOneAndNoTangentialLinearization) {
  Derived d = testing::derive("models/puck_rotation_line.toml");
  const auto [c315, c326] = symbolic_conditions(d.model, d.mechanics, d.control);
  EXPECT_TRUE(c326.identically_zero);
  EXPECT_FALSE(c315.expression.has_value());
  const AlongPathResult a = check_along_path(d.model, *d.evaluator);
  EXPECT_TRUE(a.transversal_ok);
  EXPECT_FALSE(a.tangential_ok);
  ASSERT_TRUE(a.min_margin_3_26.has_value());
  EXPECT_EQ(*a.min_margin_3_26, 0.0);
  EXPECT_EQ(a.failures.size(), 101u);
  const Evaluation e =
      d.evaluator->evaluate(Eigen::Vector3d(0.3, 0.3, 1.0), Eigen::Vector3d(0.1, 0.2, 0.3));
  Eigen::FullPivLU<Eigen::MatrixXd> lu(e.dh * e.g.bottomRows(3));
  EXPECT_EQ(lu.rank(), 1);
}

TEST(ConditionsTest, ThesisSystemsHoldAlongTheirPaths) {
  for (const char* file : {"models/five_bar.toml", "models/flexible_five_bar.toml",
                           "models/puck_circle.toml", "models/three_link_arm.toml"}) {
    SCOPED_TRACE(file);
    Derived d = testing::derive(file);
    const AlongPathResult a = check_along_path(d.model, *d.evaluator);
    EXPECT_TRUE(a.transversal_ok);
    EXPECT_TRUE(a.tangential_ok);
    EXPECT_TRUE(a.ik_failures.empty());
    EXPECT_LT(a.max_constraint_residual, 1e-12);
    EXPECT_GT(a.min_margin_3_15, 0.1);
  }
}

}  // namespace
}  // namespace pfgen
