// An oracle that shares nothing with pfgen's IR (issue 15.4): the emitted code of every
// model against GiNaC's own `subs` + `evalf` of the symbolic M, C, G, dR/ddq, B, h, dh/dq, the
// virtual outputs lambda and pi and their Lie derivatives, with f_v and g_v from an Eigen
// solve with the evaluated M. The emitted code and pfgen's Evaluator both lower through
// ir::Lowering, so a lowering error would cancel between them; it cannot cancel here. Every
// model, several states, at the default parameters and at changed ones. For a [robot] chain
// the emitted M, C, G come from Newton–Euler sweeps and the oracle's from the symbolic
// Lagrangian route, so the two dynamics algorithms check each other too.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <vector>

#include "emitted_build_time.hpp"
#include "emitted_models.hpp"
#include "pfgen/path/waypoint_spline.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Emitted;
using testing::matrices_near;
using testing::rows_near;

// GiNaC's value of a symbolic matrix at `values`.
Eigen::MatrixXd evaluated(const GiNaC::matrix& m, const GiNaC::exmap& values) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (unsigned i = 0; i < m.rows(); ++i) {
    for (unsigned j = 0; j < m.cols(); ++j) {
      const GiNaC::ex v = GiNaC::evalf(m(i, j).subs(values));
      out(i, j) = GiNaC::ex_to<GiNaC::numeric>(v).to_double();
    }
  }
  return out;
}

double evaluated(const GiNaC::ex& e, const GiNaC::exmap& values) {
  return GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(e.subs(values))).to_double();
}

Eigen::MatrixXd as_matrix(const std::vector<double>& v, long rows, long cols) {
  return Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(v.data(), rows, cols);
}

// The oracle's values of one model at one state.
struct Expected {
  Eigen::MatrixXd M, C, G, D, B, y, J, xi, decoupling, drift;
};

Expected oracle(const testing::Derived& d, const std::vector<double>& params,
                const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  const Model& model = d.model;
  GiNaC::exmap values;
  for (std::size_t i = 0; i < model.parameters.size(); ++i) {
    values[model.parameters[i].symbol] = params[i];
  }
  for (std::size_t i = 0; i < model.dof(); ++i) {
    values[model.q[i]] = q[static_cast<long>(i)];
    values[model.dq[i]] = dq[static_cast<long>(i)];
  }
  // A [robot] chain's emitted dynamics come from Newton–Euler sweeps; the oracle for them is
  // the symbolic Euler–Lagrange route on the chain's Lagrangian (mechanics.hpp), which the
  // generator then never uses.
  Mechanics mech = d.mechanics;
  if (!mech.has_symbolic_dynamics()) {
    mech.mass = mass_from_kinetic(model.kinetic.value, model.dq);
    mech.coriolis = christoffel_coriolis(mech.mass, model.q, model.dq);
    mech.gravity = gradient(model.potential.value, model.q);
    mech.dissipation = gradient(model.dissipation.value, model.dq);
  }
  Expected e;
  e.M = evaluated(mech.mass, values);
  e.C = evaluated(mech.coriolis, values);
  e.G = evaluated(mech.gravity, values);
  e.D = evaluated(mech.dissipation, values);
  e.B = evaluated(mech.input, values);
  // Nor does the generator differentiate a chain's outputs symbolically: the oracle does.
  ControlQuantities control = d.control;
  if (!control.symbolic_derivatives) {
    const auto n = static_cast<unsigned>(model.dof());
    control.output_jacobian = GiNaC::matrix(control.output.rows(), n);
    for (unsigned i = 0; i < control.output.rows(); ++i) {
      for (unsigned j = 0; j < n; ++j)
        control.output_jacobian(i, j) = control.output(i, 0).diff(model.q[j]);
    }
    for (auto& l : control.lambda) l = make_virtual_output(l.value, model.q, model.dq);
    for (auto& pi : control.pi) pi = make_virtual_output(pi.value, model.q, model.dq);
  }
  e.y = evaluated(control.output, values);
  e.J = evaluated(control.output_jacobian, values);
  if (control.numeric_path) {
    // A waypoint path: lambda = Lambda(h(q)) and pi = theta*(h(q)) with Lambda's and
    // theta*'s value, gradient and Hessian at y from the projection; the chain rule through
    // h is written here with GiNaC's own derivatives (not the IR's composition).
    PathLocal local{};
    const WaypointSpline spline(model.waypoints->points, model.closed);
    EXPECT_EQ(spline.project(e.y.col(0), local), PathResult::ok);
    const unsigned p = control.output.rows();
    GiNaC::ex ydot[3];
    for (unsigned j = 0; j < p; ++j) {
      ydot[j] = 0;
      for (unsigned i = 0; i < model.dof(); ++i)
        ydot[j] += control.output_jacobian(j, i) * model.dq[i];
    }
    auto chain = [&](double value, const double* grad, const double* hess) {
      VirtualOutput v;
      v.value = value;
      v.gradient = GiNaC::matrix(static_cast<unsigned>(model.dof()), 1);
      v.lie_f = 0;
      v.velocity_term = 0;
      for (unsigned j = 0; j < p; ++j) {
        for (unsigned i = 0; i < model.dof(); ++i)
          v.gradient(i, 0) += grad[j] * control.output_jacobian(j, i);
        v.lie_f += grad[j] * ydot[j];
        // d/dt of ydot_j at fixed dq, along dq: dq' Hess(h_j) dq.
        GiNaC::ex second = 0;
        for (unsigned i = 0; i < model.dof(); ++i) second += ydot[j].diff(model.q[i]) * model.dq[i];
        v.velocity_term += grad[j] * second;
        for (unsigned k = 0; k < p; ++k) v.velocity_term += hess[j * p + k] * ydot[j] * ydot[k];
      }
      return v;
    };
    control.lambda.clear();
    for (unsigned k = 0; k + 1 < p; ++k)
      control.lambda.push_back(
          chain(local.lambda[k], local.grad_lambda + k * p, local.hess_lambda + k * p * p));
    control.pi = {chain(local.theta, local.grad_theta, local.hess_theta)};
  }
  // f_v = M^-1 (-C dq - dR/ddq - G), g_v = M^-1 B: numerically, as (3.10) defines them.
  const Eigen::LDLT<Eigen::MatrixXd> solve(e.M);
  const Eigen::VectorXd f_v = solve.solve(-e.C * dq - e.D - e.G);
  const Eigen::MatrixXd g_v = solve.solve(e.B);
  std::vector<const VirtualOutput*> outputs;
  for (const auto& l : control.lambda) outputs.push_back(&l);
  for (const auto& pi : control.pi) outputs.push_back(&pi);
  const long rows = static_cast<long>(outputs.size());
  e.xi.resize(2 * rows, 1);
  e.decoupling.resize(rows, static_cast<long>(model.inputs()));
  e.drift.resize(rows, 1);
  for (long k = 0; k < rows; ++k) {
    const VirtualOutput& v = *outputs[static_cast<std::size_t>(k)];
    const Eigen::VectorXd gradient = evaluated(v.gradient, values);
    e.xi(2 * k, 0) = evaluated(v.value, values);
    e.xi(2 * k + 1, 0) = evaluated(v.lie_f, values);
    // Lf^2 phi = dq' Hess(phi) dq + grad' f_v;  LgLf phi = grad' g_v.
    e.drift(k, 0) = evaluated(v.velocity_term, values) + gradient.dot(f_v);
    e.decoupling.row(k) = gradient.transpose() * g_v;
  }
  return e;
}

std::vector<Emitted<double>> every_model() {
  std::vector<Emitted<double>> all = testing::emitted_models<double>();
  for (auto& e : testing::emitted_build_time_models<double>()) all.push_back(std::move(e));
  return all;
}

TEST(OracleTest, EmittedCodeMatchesGinacsOwnEvaluationForEveryModel) {
  int checked = 0;
  for (const Emitted<double>& e : every_model()) {
    // The Panda's symbolic Christoffel matrix takes minutes to evaluate by subs + evalf; its
    // emitted dynamics are checked against KDL instead (robot_kdl_test), as the UR5's are too.
    if (e.file == "models/panda_line.toml") continue;
    SCOPED_TRACE(e.file);
    const testing::Derived d = testing::derive(e.file);
    ASSERT_EQ(static_cast<std::size_t>(e.parameters), d.model.parameters.size());
    testing::RandomStates rng(1512);
    const int n = e.dof, m = e.inputs, p = e.outputs, rows = e.decoupling_rows;
    for (int set = 0; set < 2; ++set) {
      // The defaults, then every parameter scaled by a factor in [0.8, 1.2] ([0.98, 1.02] for
      // a waypoint path: the path does not scale with the links, and a 20% longer arm puts
      // the tip beyond the ends of an open one).
      std::vector<double> params = d.model.parameter_values();
      const double scale = e.waypoint_path ? 0.02 : 0.2;
      if (set == 1) {
        for (double& v : params) v *= rng.uniform(1 - scale, 1 + scale);
      }
      for (int k = 0; k < 3; ++k) {
        SCOPED_TRACE("parameter set " + std::to_string(set) + ", state " + std::to_string(k));
        Eigen::VectorXd q = rng.configuration(d.model);
        const Eigen::VectorXd dq = rng.vector(n, -1, 1);
        Eigen::VectorXd x(2 * n);
        x << q, dq;
        // configuration() keeps a waypoint path's output projecting at the default
        // parameters; scaled ones move it, past an open path's end too: draw again.
        for (int again = 0; again < 20 && e.waypoint_path; ++again) {
          std::vector<double> xi(static_cast<std::size_t>(e.transversal));
          if (e.transversal_coordinates(params.data(), x.data(), xi.data()) == 0) break;
          q = rng.configuration(d.model);
          x << q, dq;
        }
        const Expected want = oracle(d, params, q, dq);
        std::vector<double> M(n * n), C(n * n), G(n), D(n), B(n * m), y(p), J(p * n),
            xi(e.transversal), eta(std::max(2, e.tangential)), dm(rows * m), b(rows);
        const double* pr = params.data();
        ASSERT_EQ(e.mass_matrix(pr, q.data(), M.data()), 0);
        ASSERT_EQ(e.coriolis_matrix(pr, q.data(), dq.data(), C.data()), 0);
        ASSERT_EQ(e.gravity_vector(pr, q.data(), G.data()), 0);
        ASSERT_EQ(e.dissipation_vector(pr, q.data(), dq.data(), D.data()), 0);
        ASSERT_EQ(e.input_matrix(pr, q.data(), B.data()), 0);
        ASSERT_EQ(e.output(pr, q.data(), y.data()), 0);
        ASSERT_EQ(e.output_jacobian(pr, q.data(), J.data()), 0);
        ASSERT_EQ(e.transversal_coordinates(pr, x.data(), xi.data()), 0);
        ASSERT_EQ(e.decoupling_matrix(pr, x.data(), dm.data()), 0);
        ASSERT_EQ(e.drift_terms(pr, x.data(), b.data()), 0);
        const double rel = 1e-11;
        EXPECT_TRUE(matrices_near(as_matrix(M, n, n), want.M, rel, 1e-14));
        EXPECT_TRUE(matrices_near(as_matrix(C, n, n), want.C, rel, 1e-13));
        EXPECT_TRUE(matrices_near(as_matrix(G, n, 1), want.G, rel, 1e-13));
        EXPECT_TRUE(matrices_near(as_matrix(D, n, 1), want.D, rel, 1e-14));
        EXPECT_TRUE(matrices_near(as_matrix(B, n, m), want.B, rel, 1e-14));
        EXPECT_TRUE(matrices_near(as_matrix(y, p, 1), want.y, rel, 1e-14));
        EXPECT_TRUE(matrices_near(as_matrix(J, p, n), want.J, rel, 1e-14));
        Eigen::VectorXd coordinates(e.transversal + e.tangential);
        for (int i = 0; i < e.transversal; ++i) coordinates[i] = xi[static_cast<std::size_t>(i)];
        if (e.tangential) {
          ASSERT_EQ(e.tangential_coordinates(pr, x.data(), eta.data()), 0);
          for (int i = 0; i < e.tangential; ++i)
            coordinates[e.transversal + i] = eta[static_cast<std::size_t>(i)];
        }
        EXPECT_TRUE(matrices_near(coordinates, want.xi.topRows(coordinates.size()), rel, 1e-13));
        EXPECT_TRUE(rows_near(as_matrix(dm, rows, m), want.decoupling.topRows(rows), 1e-10, 1e-13));
        EXPECT_TRUE(rows_near(as_matrix(b, rows, 1), want.drift.topRows(rows), 1e-10, 1e-12));
        ++checked;
      }
    }
  }
  // 12 models of models/ (with the sphere, a set of dimension 2), three UR5 models of
  // models/ (not in the sanitized build) and 4 built at test time.
#if PFGEN_SANITIZE
  constexpr int kModels = 16;
#else
  constexpr int kModels = 19;
#endif
  EXPECT_EQ(checked, 6 * kModels);
}

}  // namespace
}  // namespace pfgen
