// Lie derivatives of the virtual outputs against finite differences along f and along
// the columns of g (central differences), and known forms from the thesis.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::matrices_near;
using testing::RandomStates;

const char* const kModels[] = {
    "models/five_bar.toml", "models/flexible_five_bar.toml", "models/three_link_arm.toml",
    "models/puck_one_force_circle.toml", "models/puck_rotation_line.toml",
    "tests/models/spatial_arm.toml", "tests/models/acrobot.toml", "bench/models/chain6.toml",
    // Sets of dimension 2 (docs/sets.md): lambda has one component, pi two.
    "models/spatial_arm_sphere.toml", "tests/models/spatial_arm_plane.toml",
    "tests/models/spatial_arm_tilted_plane.toml"};

class LieDerivativeTest : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override { d_ = testing::derive(GetParam()); }
  Evaluation at(const Eigen::VectorXd& x) const {
    const long n = static_cast<long>(d_.model.dof());
    return d_.evaluator->evaluate(x.head(n), x.tail(n));
  }
  // Central difference of a function of the state along direction v.
  template <typename F>
  Eigen::VectorXd along(const Eigen::VectorXd& x, const Eigen::VectorXd& v, F&& f, double h) const {
    return (f(at(x + h * v)) - f(at(x - h * v))) / (2 * h);
  }
  Derived d_;
};

TEST_P(LieDerivativeTest, LambdaAndPiDerivativesMatchDifferencesAlongFAndG) {
  RandomStates rng(2024);
  SCOPED_TRACE("seed 2024");
  const Model& m = d_.model;
  const long n = static_cast<long>(m.dof()), nu = static_cast<long>(m.inputs());
  const double h = 1e-6, rel = 1e-6;
  auto lambda = [](const Evaluation& e) -> Eigen::VectorXd { return e.lambda; };
  auto lf_lambda = [](const Evaluation& e) -> Eigen::VectorXd { return e.Lf_lambda; };
  auto pi = [](const Evaluation& e) -> Eigen::VectorXd { return e.pi; };
  auto lf_pi = [](const Evaluation& e) -> Eigen::VectorXd { return e.Lf_pi; };
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd x(2 * n);
    x << rng.configuration(m), rng.vector(n, -1, 1);
    const Evaluation e = at(x);
    EXPECT_TRUE(matrices_near(e.Lf_lambda, along(x, e.f, lambda, h), rel, 1e-9)) << k;
    EXPECT_TRUE(matrices_near(e.Lf2_lambda, along(x, e.f, lf_lambda, h), rel, 1e-8)) << k;
    for (long j = 0; j < nu; ++j) {
      EXPECT_TRUE(matrices_near(along(x, e.g.col(j), lambda, h),
                                Eigen::VectorXd::Zero(e.lambda.size()), 0.0, 1e-9));
      EXPECT_TRUE(
          matrices_near(e.LgLf_lambda.col(j), along(x, e.g.col(j), lf_lambda, h), rel, 1e-9))
          << k;
    }
    ASSERT_EQ(e.lambda.size(), static_cast<long>(m.outputs() - m.set_dimension()));
    if (!e.has_pi) continue;
    ASSERT_EQ(e.pi.size(), static_cast<long>(m.set_dimension()));
    for (long i = 0; i < e.pi.size(); ++i) {
      EXPECT_NEAR(e.Lf_pi[i], along(x, e.f, pi, h)[i], rel * (1 + std::abs(e.Lf_pi[i]))) << i;
      EXPECT_NEAR(e.Lf2_pi[i], along(x, e.f, lf_pi, h)[i], rel * (1 + std::abs(e.Lf2_pi[i]))) << i;
      for (long j = 0; j < nu; ++j) {
        EXPECT_NEAR(e.LgLf_pi(i, j), along(x, e.g.col(j), lf_pi, h)[i],
                    rel * (1 + std::abs(e.LgLf_pi(i, j))));
      }
      EXPECT_EQ(e.eta[2 * i], e.pi[i]);
      EXPECT_EQ(e.eta[2 * i + 1], e.Lf_pi[i]);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, LieDerivativeTest, ::testing::ValuesIn(kModels));

TEST(ControlTest, FiveBarLambdaIsTheThesisExpression) {
  Derived d = testing::derive("models/five_bar.toml");
  const double l1 = 0.3, l4 = 0.593, r = 0.05;
  RandomStates rng(11);
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd q = rng.vector(2, -3, 3);
    const Evaluation e = d.evaluator->evaluate(q, Eigen::Vector2d::Zero());
    // lambda = (l1 cos q1 - l4 cos q2 - l4)^2 + (l1 sin q1 - l4 sin q2 - l1)^2 - r^2 (section 4.2)
    const double expected = std::pow(l1 * std::cos(q[0]) - l4 * std::cos(q[1]) - l4, 2) +
                            std::pow(l1 * std::sin(q[0]) - l4 * std::sin(q[1]) - l1, 2) - r * r;
    EXPECT_NEAR(e.lambda[0], expected, 1e-15);
    const double y1 = l1 * std::cos(q[0]) - l4 * std::cos(q[1]) - l4;
    const double y2 = l1 * std::sin(q[0]) - l4 * std::sin(q[1]) - l1;
    EXPECT_NEAR(e.pi[0], r * std::atan2(y2, y1), 1e-15);
  }
}

TEST(ControlTest, FiveBarDecouplingAtAKnownState) {
  // At q = (pi/2, pi) the end-point is at the origin; dh = [[-l1, 0], [0, l4]], so
  // dh*g_v = diag(-l1/M11, l4/M22).
  Derived d = testing::derive("models/five_bar.toml");
  const Evaluation e =
      d.evaluator->evaluate(Eigen::Vector2d(M_PI / 2, M_PI), Eigen::Vector2d(0.5, -0.25));
  EXPECT_TRUE(
      matrices_near(e.dh, (Eigen::Matrix2d() << -0.3, 0, 0, 0.593).finished(), 1e-15, 1e-15));
  EXPECT_NEAR(e.y.norm(), 0.0, 1e-15);
  EXPECT_NEAR(e.lambda[0], -0.0025, 1e-17);
  // Lf lambda = 2 y . dh dq = 0 at y = 0; Lf2 lambda = 2 |dh dq|^2 at y = 0.
  const Eigen::Vector2d v = e.dh * Eigen::Vector2d(0.5, -0.25);
  EXPECT_NEAR(e.Lf_lambda[0], 0.0, 1e-15);
  EXPECT_NEAR(e.Lf2_lambda[0], 2 * v.squaredNorm(), 1e-14);
  // f_v = -(b/M) dq
  EXPECT_NEAR(e.f[2], -0.25 / 0.32 * 0.5, 1e-15);
  EXPECT_NEAR(e.f[3], 0.12 / 0.05 * 0.25, 1e-15);
}

}  // namespace
}  // namespace pfgen
