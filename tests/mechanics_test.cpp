// Mechanics at seeded random states: physical identities (M positive definite,
// dM/dt - 2C skew-symmetric, energy balance) and finite differences of the model's own
// K, V and R (central differences, tolerances tied to the step).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <vector>

#include "pfgen/symbolic/derivative.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::matrices_near;
using testing::RandomStates;
using testing::ScalarFunction;

constexpr int kStates = 8;

const char* const kLagrangianModels[] = {
    "models/five_bar.toml",           "models/three_link_arm.toml",    "models/puck_circle.toml",
    "models/puck_rotation_line.toml", "tests/models/spatial_arm.toml", "bench/models/chain3.toml",
    "bench/models/chain6.toml"};
// Models whose C comes from the Christoffel symbols (Lagrangian or explicit without C).
const char* const kChristoffelModels[] = {"models/five_bar.toml", "models/three_link_arm.toml",
                                          "tests/models/spatial_arm.toml",
                                          "bench/models/chain6.toml", "tests/models/acrobot.toml"};

// pfgen's own differentiation (derivative.hpp) against GiNaC's ex::diff, numerically at
// several points, for every function of the model format, powers with symbolic exponents,
// shared subexpressions, and the fallback.
TEST(DerivativeTest, AgreesWithGiNaCForEveryFunction) {
  const GiNaC::realsymbol x("x"), y("y");
  const GiNaC::ex shared = GiNaC::sin(x + y) * GiNaC::cos(x);
  const std::vector<GiNaC::ex> cases = {
      GiNaC::sin(2 * x) * GiNaC::cos(x * y),
      GiNaC::tan(x / 3),
      GiNaC::asin(x / 4) + GiNaC::acos(y * x / 5),
      GiNaC::atan(x * x),
      GiNaC::atan2(y + x, 2 - x),
      GiNaC::atan2(y, 3.0),  // free of x
      GiNaC::sinh(x) * GiNaC::cosh(y * x) + GiNaC::tanh(x / 2),
      GiNaC::exp(-x * x) * GiNaC::log(1 + x * x),
      GiNaC::sqrt(2 + GiNaC::sin(x)),
      GiNaC::pow(1 + x * x, y),              // symbolic exponent
      GiNaC::pow(2 + GiNaC::cos(x), x / 2),  // exponent depends on x
      GiNaC::pow(x, -3) * y,
      GiNaC::abs(x - 0.5),  // GiNaC's rule (fallback)
      shared * shared + GiNaC::pow(shared, 3) * x,
      GiNaC::ex(7) * y,
  };
  for (const auto& e : cases) {
    const GiNaC::ex ours = derivative(e, x), theirs = e.diff(x);
    if (!e.has(x)) {
      EXPECT_TRUE(ours.is_zero()) << e;
      continue;
    }
    for (double xv : {0.3, -0.7, 1.1}) {
      const GiNaC::exmap at = {{x, xv}, {y, 0.8}};
      const double a = GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(ours.subs(at))).to_double();
      const double b = GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(theirs.subs(at))).to_double();
      EXPECT_NEAR(a, b, 1e-12 * (1.0 + std::fabs(b))) << e << " at x = " << xv;
    }
  }
}

class MechanicsTest : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override { d_ = testing::derive(GetParam()); }
  Evaluation at(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) const {
    return d_.evaluator->evaluate(q, dq);
  }
  Derived d_;
};

class LagrangianTest : public MechanicsTest {};
class ChristoffelTest : public MechanicsTest {};

TEST_P(ChristoffelTest, MassSymmetricPositiveDefiniteAndMdotMinus2CSkew) {
  RandomStates rng(1234);
  SCOPED_TRACE("seed 1234");
  const long n = static_cast<long>(d_.model.dof());
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(d_.model), dq = rng.vector(n, -1, 1);
    const Evaluation e = at(q, dq);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(e.M).eigenvalues().minCoeff(), 0.0);
    // dM/dt = sum_i dM/dq_i dq_i by a central difference along dq.
    const double h = 1e-6;
    const Eigen::MatrixXd mdot = (at(q + h * dq, dq).M - at(q - h * dq, dq).M) / (2 * h);
    const Eigen::MatrixXd skew = mdot - 2 * e.C;
    EXPECT_TRUE(matrices_near(skew, -skew.transpose(), 1e-7, 1e-9)) << "state " << k;
  }
}

TEST_P(LagrangianTest, EnergyBalance) {
  // dE/dt = dq'(B u - dR/ddq) along dx/dt = f + g u, E = K + V.
  RandomStates rng(99);
  SCOPED_TRACE("seed 99");
  const Model& m = d_.model;
  const long n = static_cast<long>(m.dof()), nu = static_cast<long>(m.inputs());
  const ScalarFunction energy(m, m.kinetic.value + m.potential.value);
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(m), dq = rng.vector(n, -1, 1),
                          u = rng.vector(nu, -2, 2);
    const Evaluation e = at(q, dq);
    const Eigen::VectorXd xdot = e.f + e.g * u;
    const double h = 1e-6;
    const double de = (energy(q + h * xdot.head(n), dq + h * xdot.tail(n)) -
                       energy(q - h * xdot.head(n), dq - h * xdot.tail(n))) /
                      (2 * h);
    const double power = dq.dot(e.B * u - e.dissipation);
    EXPECT_NEAR(de, power, 1e-6 * (1 + std::abs(power))) << "state " << k;
  }
}

TEST_P(LagrangianTest, MassGravityAndDissipationMatchDifferencesOfKVR) {
  RandomStates rng(7);
  SCOPED_TRACE("seed 7");
  const Model& m = d_.model;
  const long n = static_cast<long>(m.dof());
  const ScalarFunction kinetic(m, m.kinetic.value), potential(m, m.potential.value),
      rayleigh(m, m.dissipation.value);
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(m), dq = rng.vector(n, -1, 1);
    const Evaluation e = at(q, dq);
    // K is quadratic in dq: its second difference is exact up to rounding (~eps |K| / h^2).
    const double hk = 1e-3;
    Eigen::MatrixXd mass(n, n);
    for (long i = 0; i < n; ++i) {
      for (long j = 0; j < n; ++j) {
        Eigen::VectorXd ei = Eigen::VectorXd::Unit(n, i) * hk,
                        ej = Eigen::VectorXd::Unit(n, j) * hk;
        mass(i, j) = (kinetic(q, dq + ei + ej) - kinetic(q, dq + ei - ej) -
                      kinetic(q, dq - ei + ej) + kinetic(q, dq - ei - ej)) /
                     (4 * hk * hk);
      }
    }
    EXPECT_TRUE(matrices_near(e.M, mass, 1e-8, 1e-10)) << "state " << k;
    // Central differences: truncation O(h^2), rounding O(eps/h).
    const double h = 1e-5;
    Eigen::VectorXd g(n), r(n);
    for (long i = 0; i < n; ++i) {
      const Eigen::VectorXd ei = Eigen::VectorXd::Unit(n, i) * h;
      g[i] = (potential(q + ei, dq) - potential(q - ei, dq)) / (2 * h);
      r[i] = (rayleigh(q, dq + ei) - rayleigh(q, dq - ei)) / (2 * h);
    }
    EXPECT_TRUE(matrices_near(e.G, g, 1e-8, 1e-8)) << "state " << k;
    EXPECT_TRUE(matrices_near(e.dissipation, r, 1e-8, 1e-10)) << "state " << k;
  }
}

TEST_P(LagrangianTest, DriftAndInputFieldsSatisfyTheEulerLagrangeEquations) {
  // d/dt dL/ddq - dL/dq + dR/ddq = forces(u) with ddq from f + g u, every derivative of the
  // numeric Lagrangian by central differences (inner step h1, outer h2).
  RandomStates rng(31);
  SCOPED_TRACE("seed 31");
  const Model& m = d_.model;
  const long n = static_cast<long>(m.dof()), nu = static_cast<long>(m.inputs());
  const ScalarFunction lagrangian(m, m.kinetic.value - m.potential.value),
      rayleigh(m, m.dissipation.value);
  std::vector<ScalarFunction> forces;
  for (const auto& f : m.forces) forces.emplace_back(m, f.value);
  const double h1 = 1e-5, h2 = 1e-4;
  auto momentum = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
    Eigen::VectorXd p(n);
    for (long i = 0; i < n; ++i) {
      const Eigen::VectorXd ei = Eigen::VectorXd::Unit(n, i) * h1;
      p[i] = (lagrangian(q, dq + ei) - lagrangian(q, dq - ei)) / (2 * h1);
    }
    return p;
  };
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(m), dq = rng.vector(n, -1, 1),
                          u = rng.vector(nu, -2, 2);
    const Evaluation e = at(q, dq);
    const Eigen::VectorXd ddq = (e.f + e.g * u).tail(n);
    const Eigen::VectorXd dp =
        (momentum(q + h2 * dq, dq + h2 * ddq) - momentum(q - h2 * dq, dq - h2 * ddq)) / (2 * h2);
    Eigen::VectorXd dl(n), dr(n), tau(n);
    for (long i = 0; i < n; ++i) {
      const Eigen::VectorXd ei = Eigen::VectorXd::Unit(n, i) * h1;
      dl[i] = (lagrangian(q + ei, dq) - lagrangian(q - ei, dq)) / (2 * h1);
      dr[i] = (rayleigh(q, dq + ei) - rayleigh(q, dq - ei)) / (2 * h1);
      tau[i] = forces[static_cast<std::size_t>(i)](q, dq, u);
    }
    const Eigen::VectorXd residual = dp - dl + dr - tau;
    const double scale =
        1 + dp.cwiseAbs().maxCoeff() + dl.cwiseAbs().maxCoeff() + tau.cwiseAbs().maxCoeff();
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-5 * scale) << "state " << k << "\n" << residual;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ChristoffelTest, ::testing::ValuesIn(kChristoffelModels));
INSTANTIATE_TEST_SUITE_P(Models, LagrangianTest, ::testing::ValuesIn(kLagrangianModels));

// The explicit form of the flexible five-bar against (5.14)-(5.16) written out here from
// the thesis, term by term.
TEST(FlexibleFiveBarTest, DriftAndInputFieldMatchEquations5_14To5_16) {
  Derived d = testing::derive("models/flexible_five_bar.toml");
  const Model& m = d.model;
  auto param = [&](const std::string& name) {
    for (const auto& p : m.parameters) {
      if (p.name == name) return p.value;
    }
    ADD_FAILURE() << "no parameter " << name;
    return 0.0;
  };
  const double M11 = param("M11"), M22 = param("M22"), I0 = param("I0"), l1 = param("l1"),
               rho = param("rho");
  const double Phi[3] = {param("Phi4"), param("Phi5"), param("Phi6")};
  const double Phia[3] = {param("Phi4a"), param("Phi5a"), param("Phi6a")};
  const double w[3] = {param("w4"), param("w5"), param("w6")};
  RandomStates rng(5);
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(m) + rng.vector(6, -0.01, 0.01),
                          dq = rng.vector(6, -1, 1);
    const Evaluation e = d.evaluator->evaluate(q, dq);
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]), s2 = std::sin(q[1]), c2 = std::cos(q[1]);
    double psi[3], omega[3], sum_psi2 = 0, sum_psi_omega = 0;
    for (int j = 0; j < 3; ++j) {
      psi[j] = l1 * Phi[j] * c1 - Phia[j] * c2;  // (5.8)
      omega[j] = -rho * l1 * s1 * Phi[j] * dq[2] * dq[0] + rho * s2 * Phia[j] * dq[2] * dq[1] +
                 rho * w[j] * w[j] * q[3 + j];
      sum_psi2 += psi[j] * psi[j];
      sum_psi_omega += psi[j] * omega[j];
    }
    const double mprime = M11 * c1 * c1 + M22 * c2 * c2 + I0 - rho * rho * sum_psi2;
    Eigen::VectorXd fv(6);
    Eigen::MatrixXd gv = Eigen::MatrixXd::Zero(6, 3);
    fv << 0, 0, sum_psi_omega / mprime, 0, 0, 0;  // (5.15)
    gv(0, 0) = 1 / M11;                           // (5.16)
    gv(1, 1) = 1 / M22;
    gv(2, 2) = 1 / mprime;
    for (int j = 0; j < 3; ++j) {
      fv[3 + j] = -rho / mprime * psi[j] * sum_psi_omega - omega[j] / rho;
      gv(3 + j, 2) = -rho / mprime * psi[j];
    }
    EXPECT_TRUE(matrices_near(e.f.tail(6), fv, 1e-12, 1e-12)) << "state " << k;
    EXPECT_TRUE(matrices_near(e.g.bottomRows(6), gv, 1e-12)) << "state " << k;
  }
}

}  // namespace
}  // namespace pfgen
