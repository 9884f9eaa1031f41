// The --scalar float variants (generated at build time) against the generator's double
// evaluation: within 1e-4 relative, and safe on non-finite input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "emitted_build_time.hpp"
#include "emitted_models.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::RandomStates;

TEST(GeneratedFloatTest, MatchesTheGeneratorWithinFloatPrecision) {
  std::vector<testing::Emitted<float>> all = testing::emitted_models<float>();
  for (auto& e : testing::emitted_build_time_models<float>()) all.push_back(std::move(e));
  for (const auto& e : all) {
    SCOPED_TRACE(e.file);
    testing::Derived d = testing::derive(e.file);
    const std::vector<double> pd = d.model.parameter_values();
    const std::vector<float> pf(pd.begin(), pd.end());
    RandomStates rng(6);
    const int n = e.dof, m = e.inputs;
    for (int k = 0; k < 8; ++k) {
      Eigen::VectorXd x(2 * n);
      x << rng.configuration(d.model), rng.vector(n, -1, 1);
      const Eigen::VectorXd u = rng.vector(m, -1, 1);
      const Evaluation ev = d.evaluator->evaluate(x.head(n), x.tail(n));
      const std::vector<float> xf(x.data(), x.data() + x.size()), uf(u.data(), u.data() + u.size());
      std::vector<float> xdot(2 * n), xi(e.transversal), dm(e.decoupling_rows * m);
      ASSERT_EQ(e.dynamics(pf.data(), xf.data(), uf.data(), xdot.data()), 0);
      e.transversal_coordinates(pf.data(), xf.data(), xi.data());
      ASSERT_EQ(e.decoupling_matrix(pf.data(), xf.data(), dm.data()), 0);
      const Eigen::VectorXd xdot_expected = ev.f + ev.g * u;
      // Entry by entry (testing::matrices_near): float's rounding relative to each entry;
      // what goes through a solve with M (the accelerations), times M's condition number.
      auto near = [](const std::vector<float>& a, const Eigen::VectorXd& b, double rel) {
        const Eigen::VectorXd ad =
            Eigen::Map<const Eigen::VectorXf>(a.data(), b.size()).cast<double>();
        return testing::matrices_near(ad, b, rel, 1e-6);
      };
      const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(ev.M).singularValues();
      const double condition = sigma[0] / sigma[sigma.size() - 1];
      const double solved = std::max(1e-4, 100 * 1.2e-7 * condition);
      EXPECT_TRUE(near(xdot, xdot_expected, solved)) << k << ", cond(M) = " << condition;
      EXPECT_TRUE(near(xi, ev.xi, 1e-4)) << k;
      const int lambdas = e.transversal / 2;  // p - c
      Eigen::VectorXd lglf(lambdas);
      for (int i = 0; i < lambdas; ++i) lglf[i] = ev.LgLf_lambda(i, 0);
      std::vector<float> first_column;
      for (int i = 0; i < lambdas; ++i) first_column.push_back(dm[static_cast<std::size_t>(i * m)]);
      EXPECT_TRUE(near(first_column, lglf, solved)) << k;
    }
    std::vector<float> x(2 * n, 0.1f), v(m, 1.0f), uo(m, 3.0f);
    x[0] = NAN;
    EXPECT_EQ(e.feedback(pf.data(), x.data(), v.data(), uo.data()), 1);
    for (float value : uo) EXPECT_EQ(value, 0.0f);
  }
}

}  // namespace
}  // namespace pfgen
