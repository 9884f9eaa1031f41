// The emitted code of every model in models/ (generated/, compiled into this test):
// against the generator's own evaluation, against finite differences of itself, the
// closed loop it linearizes, and its behaviour on singular and non-finite inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "emitted_build_time.hpp"
#include "emitted_models.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Derived;
using testing::Emitted;
using testing::matrices_near;
using testing::RandomStates;

constexpr int kStates = 12;

Eigen::MatrixXd as_matrix(const std::vector<double>& v, long rows, long cols) {
  return Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(v.data(), rows, cols);
}

// The models of models/, then those generated at build time.
std::vector<Emitted<double>> models_and_chains() {
  std::vector<Emitted<double>> all = testing::emitted_models<double>();
  for (auto& e : testing::emitted_build_time_models<double>()) all.push_back(std::move(e));
  return all;
}

class GeneratedCodeTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    e_ = models_and_chains()[static_cast<std::size_t>(GetParam())];
    d_ = testing::derive(e_.file);
    params_ = d_.model.parameter_values();
  }
  Eigen::VectorXd random_state(RandomStates& rng) {
    Eigen::VectorXd x(e_.states);
    x << rng.configuration(d_.model), rng.vector(e_.dof, -1, 1);
    return x;
  }
  // xi (and eta) as one vector (positions and velocities interleaved per output).
  Eigen::VectorXd coordinates(const Eigen::VectorXd& x) {
    std::vector<double> xi(static_cast<std::size_t>(e_.transversal)),
        eta(static_cast<std::size_t>(std::max(2, e_.tangential)));
    e_.transversal_coordinates(params_.data(), x.data(), xi.data());
    if (e_.tangential) e_.tangential_coordinates(params_.data(), x.data(), eta.data());
    Eigen::VectorXd c(e_.transversal + e_.tangential);
    for (int i = 0; i < e_.transversal; ++i) c[i] = xi[static_cast<std::size_t>(i)];
    for (int i = 0; i < e_.tangential; ++i)
      c[e_.transversal + i] = eta[static_cast<std::size_t>(i)];
    return c;
  }
  Eigen::VectorXd xdot(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    Eigen::VectorXd out(e_.states);
    EXPECT_EQ(e_.dynamics(params_.data(), x.data(), u.data(), out.data()), 0);
    return out;
  }
  // Second time derivative of every virtual output along dynamics(x, u): the difference
  // of its velocity entry along xdot (central differences).
  Eigen::VectorXd accelerations(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    // Truncation h^2 |d3/dt3| (the flexible modes reach 250 rad/s), rounding eps/h.
    const double h = 1e-7;
    const Eigen::VectorXd v = xdot(x, u);
    const Eigen::VectorXd c = (coordinates(x + h * v) - coordinates(x - h * v)) / (2 * h);
    Eigen::VectorXd a(c.size() / 2);
    for (long i = 0; i < a.size(); ++i) a[i] = c[2 * i + 1];
    return a;
  }
  Emitted<double> e_;
  Derived d_;
  std::vector<double> params_;
};

TEST_P(GeneratedCodeTest, MatchesTheGeneratorsEvaluation) {
  RandomStates rng(4242);
  SCOPED_TRACE(e_.file + ", seed 4242");
  const int n = e_.dof, m = e_.inputs, p = e_.outputs;
  EXPECT_EQ(static_cast<std::size_t>(e_.parameters), d_.model.parameters.size());
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd x = random_state(rng), u = rng.vector(m, -1, 1);
    const Eigen::VectorXd q = x.head(n), dq = x.tail(n);
    const Evaluation ev = d_.evaluator->evaluate(q, dq);
    std::vector<double> M(n * n), C(n * n), G(n), D(n), B(n * m), y(p), J(p * n);
    e_.mass_matrix(params_.data(), q.data(), M.data());
    e_.coriolis_matrix(params_.data(), q.data(), dq.data(), C.data());
    e_.gravity_vector(params_.data(), q.data(), G.data());
    e_.dissipation_vector(params_.data(), q.data(), dq.data(), D.data());
    e_.input_matrix(params_.data(), q.data(), B.data());
    e_.output(params_.data(), q.data(), y.data());
    e_.output_jacobian(params_.data(), q.data(), J.data());
    const double rel = 1e-12;
    EXPECT_TRUE(matrices_near(as_matrix(M, n, n), ev.M, rel, 1e-300)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(C, n, n), ev.C, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(G, n, 1), ev.G, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(D, n, 1), ev.dissipation, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(B, n, m), ev.B, rel, 1e-300)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(y, p, 1), ev.y, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(J, p, n), ev.dh, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(xdot(x, u), ev.f + ev.g * u, rel, 1e-13)) << k;
    const Eigen::VectorXd c = coordinates(x);
    EXPECT_TRUE(matrices_near(c.head(e_.transversal), ev.xi, rel, 1e-14)) << k;
    if (e_.tangential) {
      EXPECT_TRUE(matrices_near(c.tail(e_.tangential), ev.eta, rel, 1e-14)) << k;
    }
    const int rows = e_.decoupling_rows;
    std::vector<double> dm(rows * m), b(rows);
    ASSERT_EQ(e_.decoupling_matrix(params_.data(), x.data(), dm.data()), 0);
    ASSERT_EQ(e_.drift_terms(params_.data(), x.data(), b.data()), 0);
    Eigen::MatrixXd d_expected(rows, m);
    Eigen::VectorXd b_expected(rows);
    // lambda's p - c rows, then pi's c (docs/sets.md; c = 1 on a path).
    const int l = e_.transversal / 2;
    d_expected.topRows(l) = ev.LgLf_lambda;
    b_expected.head(l) = ev.Lf2_lambda;
    if (rows == p) {
      d_expected.bottomRows(p - l) = ev.LgLf_pi;
      b_expected.tail(p - l) = ev.Lf2_pi;
    }
    EXPECT_TRUE(testing::rows_near(as_matrix(dm, rows, m), d_expected, rel, 1e-14)) << k;
    EXPECT_TRUE(matrices_near(as_matrix(b, rows, 1), b_expected, rel, 1e-13)) << k;
  }
}

TEST_P(GeneratedCodeTest, DecouplingAndDriftMatchDifferencesAlongDynamics) {
  RandomStates rng(77);
  SCOPED_TRACE(e_.file + ", seed 77");
  const int m = e_.inputs, rows = e_.decoupling_rows;
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd x = random_state(rng);
    std::vector<double> dm(rows * m), b(rows);
    ASSERT_EQ(e_.decoupling_matrix(params_.data(), x.data(), dm.data()), 0);
    ASSERT_EQ(e_.drift_terms(params_.data(), x.data(), b.data()), 0);
    const Eigen::VectorXd drift = accelerations(x, Eigen::VectorXd::Zero(m));
    EXPECT_TRUE(matrices_near(drift.head(rows), as_matrix(b, rows, 1), 1e-6, 1e-7)) << k;
    for (int j = 0; j < m; ++j) {
      const Eigen::VectorXd column = accelerations(x, Eigen::VectorXd::Unit(m, j)) - drift;
      EXPECT_TRUE(matrices_near(column.head(rows), as_matrix(dm, rows, m).col(j), 1e-6, 1e-7)) << k;
    }
  }
}

TEST_P(GeneratedCodeTest, FeedbackLinearizesAndKernelInputsDoNotDisturbIt) {
  RandomStates rng(8);
  SCOPED_TRACE(e_.file + ", seed 8");
  const int m = e_.inputs;
  for (auto [function, rows] : {std::pair{&e_.feedback, e_.feedback_rows},
                                std::pair{&e_.transversal_feedback, e_.transversal / 2}}) {
    if (rows > m) continue;  // m < p - 1: not feasible at all
    for (int k = 0; k < kStates / 2; ++k) {
      const Eigen::VectorXd x = random_state(rng), v = rng.vector(m, -2, 2);
      Eigen::VectorXd u(m);
      ASSERT_EQ((*function)(params_.data(), x.data(), v.data(), u.data()), 0) << k;
      const Eigen::VectorXd a = accelerations(x, u);
      EXPECT_TRUE(matrices_near(a.head(rows), v.head(rows), 1e-6, 1e-6)) << k;
      if (rows < m) {
        Eigen::VectorXd v2 = v;
        v2.tail(m - rows) += rng.vector(m - rows, -3, 3);
        Eigen::VectorXd u2(m);
        ASSERT_EQ((*function)(params_.data(), x.data(), v2.data(), u2.data()), 0);
        EXPECT_GT((u2 - u).norm(), 1e-6);  // the kernel inputs do move the system
        EXPECT_TRUE(matrices_near(accelerations(x, u2).head(rows), v.head(rows), 1e-6, 1e-6)) << k;
      }
    }
  }
}

TEST_P(GeneratedCodeTest, NonFiniteInputsGiveAStatusAndZeros) {
  const int m = e_.inputs, n = e_.states;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < e_.dof; ++i) x[i] = d_.model.seed[static_cast<std::size_t>(i)];
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    Eigen::VectorXd xb = x;
    xb[n - 1] = bad;
    Eigen::VectorXd u = Eigen::VectorXd::Constant(m, 7.0), v = Eigen::VectorXd::Ones(m);
    EXPECT_EQ(e_.feedback(params_.data(), xb.data(), v.data(), u.data()), 1);
    EXPECT_TRUE(u.isZero(0.0));
    Eigen::VectorXd xdot = Eigen::VectorXd::Constant(n, 7.0);
    EXPECT_EQ(e_.dynamics(params_.data(), xb.data(), v.data(), xdot.data()), 1);
    EXPECT_TRUE(xdot.isZero(0.0));
    v[0] = bad;
    u.setConstant(7.0);
    EXPECT_EQ(e_.feedback(params_.data(), x.data(), v.data(), u.data()), 1);
    EXPECT_TRUE(u.isZero(0.0));
    std::vector<double> dm(e_.decoupling_rows * m, 7.0);
    EXPECT_EQ(e_.decoupling_matrix(params_.data(), xb.data(), dm.data()), 1);
    // Every entry zero (a max would let negative entries through).
    EXPECT_TRUE(std::all_of(dm.begin(), dm.end(), [](double entry) { return entry == 0.0; }));
  }
}

// The kernel directions of feedback (v[rows..m) moves u along N_c = (I - P) e_{s_c}, columns
// s_c of the projector onto ker D chosen once, at the seed with the default parameters) stay
// a basis of ker D away from the seed and with other parameters: D N_c = 0, and the N_c
// are independent.
TEST_P(GeneratedCodeTest, KernelDirectionsStayABasisOfTheKernel) {
  RandomStates rng(31);
  SCOPED_TRACE(e_.file + ", seed 31");
  const int m = e_.inputs;
  for (auto [function, rows] : {std::pair{&e_.feedback, e_.feedback_rows},
                                std::pair{&e_.transversal_feedback, e_.transversal / 2}}) {
    const int free = m - rows;
    if (free <= 0) continue;
    for (int k = 0; k < kStates; ++k) {
      std::vector<double> params = params_;
      if (k % 2 == 1) {
        for (double& p : params) p *= rng.uniform(0.8, 1.2);
      }
      // Wider than the other tests' states: q up to 0.6 rad from the seed's neighbourhood.
      Eigen::VectorXd x = random_state(rng);
      x.head(e_.dof) += rng.vector(e_.dof, -0.4, 0.4);
      std::vector<double> dm(e_.decoupling_rows * m);
      if (e_.decoupling_matrix(params.data(), x.data(), dm.data()) != 0) continue;
      const Eigen::MatrixXd d = as_matrix(dm, e_.decoupling_rows, m).topRows(rows);
      Eigen::VectorXd v0 = Eigen::VectorXd::Zero(m), u0(m), u1(m);
      if ((*function)(params.data(), x.data(), v0.data(), u0.data()) != 0) continue;
      Eigen::MatrixXd directions(m, free);
      for (int c = 0; c < free; ++c) {
        Eigen::VectorXd v = v0;
        v[rows + c] = 1.0;
        ASSERT_EQ((*function)(params.data(), x.data(), v.data(), u1.data()), 0);
        directions.col(c) = u1 - u0;  // N_c: u is affine in v
      }
      // N_c is a difference of two feedbacks: its rounding is relative to u itself.
      const double rounding = 1e-12 * d.norm() * (1 + u0.norm() + u1.norm());
      EXPECT_TRUE(matrices_near(d * directions, Eigen::MatrixXd::Zero(rows, free), 0,
                                1e-9 * (1 + d.norm()) + rounding))
          << k;
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(directions);
      const Eigen::VectorXd sigma = svd.singularValues();
      EXPECT_GT(sigma[free - 1], 1e-3 * sigma[0]) << "kernel directions nearly dependent at " << k;
    }
  }
}

std::string model_name(const ::testing::TestParamInfo<int>& param_info) {
  const std::string f = models_and_chains()[static_cast<std::size_t>(param_info.param)].file;
  const std::size_t slash = f.rfind('/') + 1;
  return f.substr(slash, f.size() - slash - 5);
}

INSTANTIATE_TEST_SUITE_P(Models, GeneratedCodeTest, ::testing::Range(0, 8), model_name);
INSTANTIATE_TEST_SUITE_P(BuildTime, GeneratedCodeTest, ::testing::Range(8, 12), model_name);

// Every function of the emitted code at state x: all outputs finite, and zero wherever the
// status is not ok. Returns the statuses by function name.
std::map<std::string, int> call_everything(const Emitted<double>& e,
                                           const std::vector<double>& params,
                                           const Eigen::VectorXd& x) {
  std::map<std::string, int> status;
  const int n = e.dof, m = e.inputs;
  const double* q = x.data();
  const double* dq = x.data() + n;
  const Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(m, 0.5, 1.5);
  auto check = [&](const std::string& name, int s, const std::vector<double>& out) {
    status[name] = s;
    for (double value : out) {
      EXPECT_TRUE(std::isfinite(value)) << name << " status " << s;
      if (s != 0) {
        EXPECT_EQ(value, 0.0) << name << " status " << s;
      }
    }
  };
  auto sized = [](int size) { return std::vector<double>(static_cast<std::size_t>(size), 7.0); };
  std::vector<double> out;
  out = sized(n * n), check("mass_matrix", e.mass_matrix(params.data(), q, out.data()), out);
  out = sized(n * n),
  check("coriolis_matrix", e.coriolis_matrix(params.data(), q, dq, out.data()), out);
  out = sized(n), check("gravity_vector", e.gravity_vector(params.data(), q, out.data()), out);
  out = sized(n),
  check("dissipation_vector", e.dissipation_vector(params.data(), q, dq, out.data()), out);
  out = sized(n * m), check("input_matrix", e.input_matrix(params.data(), q, out.data()), out);
  out = sized(e.outputs), check("output", e.output(params.data(), q, out.data()), out);
  out = sized(e.outputs * n),
  check("output_jacobian", e.output_jacobian(params.data(), q, out.data()), out);
  out = sized(n), check("bias_forces", e.bias_forces(params.data(), q, dq, out.data()), out);
  const Eigen::VectorXd ddq = Eigen::VectorXd::LinSpaced(n, -1.0, 1.0);
  out = sized(n),
  check("inverse_dynamics", e.inverse_dynamics(params.data(), q, dq, ddq.data(), out.data()), out);
  out = sized(2 * n),
  check("dynamics", e.dynamics(params.data(), x.data(), v.data(), out.data()), out);
  out = sized(e.transversal),
  check("transversal_coordinates", e.transversal_coordinates(params.data(), x.data(), out.data()),
        out);
  out = sized(e.tangential),
  check("tangential_coordinates", e.tangential_coordinates(params.data(), x.data(), out.data()),
        out);
  out = sized(e.decoupling_rows * m),
  check("decoupling_matrix", e.decoupling_matrix(params.data(), x.data(), out.data()), out);
  out = sized(e.decoupling_rows),
  check("drift_terms", e.drift_terms(params.data(), x.data(), out.data()), out);
  out = sized(m), check("feedback", e.feedback(params.data(), x.data(), v.data(), out.data()), out);
  out = sized(m), check("transversal_feedback",
                        e.transversal_feedback(params.data(), x.data(), v.data(), out.data()), out);
  return status;
}

// q with output(q) = target, by Gauss-Newton with minimum-norm steps from q0.
Eigen::VectorXd solve_output(const Emitted<double>& e, const std::vector<double>& params,
                             const Eigen::VectorXd& target, Eigen::VectorXd q) {
  for (int k = 0; k < 100; ++k) {
    Eigen::VectorXd y(e.outputs);
    Eigen::MatrixXd j(e.outputs, e.dof);
    std::vector<double> jac(static_cast<std::size_t>(e.outputs * e.dof));
    e.output(params.data(), q.data(), y.data());
    e.output_jacobian(params.data(), q.data(), jac.data());
    j = as_matrix(jac, e.outputs, e.dof);
    q += j.completeOrthogonalDecomposition().solve(target - y);
  }
  return q;
}

// Where each model of models/ is singular, with the documented status of feedback there.
struct SingularPose {
  std::vector<double> q;  // empty: the model has no singular pose
  int feedback_status = 0;
  const char* why;
};

const std::map<std::string, SingularPose>& singular_poses() {
  static const std::map<std::string, SingularPose> poses = {
      {"models/five_bar.toml", {{0.7, 0.7}, 3, "q1 = q2: the parallelogram collapses, (4.12)"}},
      // The projection comes before the solve: q1 = q2 puts the output 0.8 m from the clover,
      // far outside its tube (outside_path_tube).
      {"models/five_bar_waypoints.toml",
       {{0.7, 0.7}, 6, "q1 = q2: the parallelogram collapses, (4.12), outside the path's tube"}},
      {"models/flexible_five_bar.toml",
       {{0.7, 0.7, 0.1, 0.0, 0.0, 0.0}, 3, "q1 = q2: the factor sin(q1 - q2) of (5.20)"}},
      {"models/flexible_five_bar_computed.toml",
       {{0.7, 0.7, 0.1, 0.0, 0.0, 0.0}, 3, "q1 = q2: the factor sin(q1 - q2) of (5.20)"}},
      {"models/puck_circle.toml", {{0.0, 0.0}, 3, "the circle's centre: grad s = 0"}},
      {"models/puck_one_force_circle.toml",
       {{0.0, 1.0}, 3, "y1 = 0: LgLf lambda = 2 y1 / M vanishes (Example 3.3.2)"}},
      {"models/puck_one_force_line.toml", {{}, 0, "none: LgLf lambda = 1/M is constant"}},
      {"models/pendubot_line.toml",
       {{},
        0,
        "none exactly: D = LgLf lambda is 1 x 1 and vanishes on a curve of states (check's "
        "(3.15) failure), which no state with double coordinates lands on"}},
      {"models/puck_rotation_line.toml", {{}, 0, "none: LgLf lambda = (1/M, 0) is constant"}},
      {"models/spatial_arm_sphere.toml",
       {{0.3, 1.5707963267948966, 0.0},
        3,
        "stretched straight up: sin(q3) = 0, det(dh g_v) = 0, the tip on the base axis"}},
      {"models/three_link_arm.toml", {{0.3, 0.0, 0.0}, 3, "the stretched arm: dh has rank 1"}},
      // Stretched, the tip is 0.9 m from the base, beyond the seam's start (beyond_path_end).
      {"models/three_link_arm_seam.toml",
       {{0.3, 0.0, 0.0}, 7, "the stretched arm (dh has rank 1), its tip beyond the seam's start"}},
      // The tool at the circle's centre (cx, cy, cz), found by Gauss-Newton on `output`.
      {"models/ur5_circle.toml",
       {{-0.057054913549971796, -1.1729476284171461, 1.9844870909038137, 2.3818116829528804,
         -1.2014218031271513, 0.3},
        3,
        "the tool at the circle's centre: grad lambda_1 = 0"}},
      // The same pose: the seam's centre of curvature is 0.1 m from it, outside its tube.
      {"models/ur5_seam.toml",
       {{-0.057054913549971796, -1.1729476284171461, 1.9844870909038137, 2.3818116829528804,
         -1.2014218031271513, 0.3},
        6,
        "the tool at the seam's centre of curvature, outside its tube (outside_path_tube)"}},
      {"models/ur5_table.toml",
       {{},
        0,
        "none exactly: lambda = y3 - table and pi = (y1, y2) have constant gradients in y, so D "
        "= dh M^-1 B loses rank only where the 3 x 6 position Jacobian does, a set no sampled "
        "state lands on"}},
      {"models/panda_line.toml",
       {{},
        0,
        "none exactly: the line's lambda and pi = y2 have constant gradients in y, so D = dh "
        "M^-1 B loses rank only where the 3 x 7 position Jacobian does, a set no sampled "
        "state lands on"}},
  };
  return poses;
}

double parameter(const Emitted<double>& e, const std::vector<double>& params,
                 const std::string& name) {
  for (std::size_t i = 0; i < e.parameter_names.size(); ++i) {
    if (e.parameter_names[i] == name) return params[i];
  }
  ADD_FAILURE() << "no parameter " << name;
  return 0.0;
}

// The centre of each projection's circle, where varpi = atan2(..) is not defined.
std::optional<Eigen::VectorXd> projection_singularity(const Emitted<double>& e,
                                                      const std::vector<double>& params) {
  Eigen::VectorXd y(e.outputs);
  if (e.file == "models/five_bar.toml" || e.file == "models/puck_circle.toml") {
    y << 0.0, 0.0;
  } else if (e.file == "models/three_link_arm.toml") {
    y << parameter(e, params, "cx"), parameter(e, params, "cy");
  } else if (e.file == "models/ur5_circle.toml") {
    y << parameter(e, params, "cx"), parameter(e, params, "cy"), parameter(e, params, "cz");
  } else if (e.file == "models/spatial_arm_sphere.toml") {
    y << 0.0, 0.0, parameter(e, params, "R");  // the pole: azimuth atan2(y2, y1) undefined
  } else if (e.file.rfind("models/flexible_five_bar", 0) == 0) {
    y << parameter(e, params, "d"), 0.0, parameter(e, params, "l1");
  } else {
    return std::nullopt;
  }
  return y;
}

TEST(GeneratedCodeFaultTest, EveryModelHasItsFaultsListed) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    EXPECT_EQ(singular_poses().count(e.file), 1u) << "list the model's singular pose";
    const std::vector<double> params = e.parameter_defaults;
    // pendubot_line's projection, varpi = y1, panda_line's, y2, and ur5_table's, (y1, y2),
    // are defined everywhere; a waypoint path's is refused outside its tube
    // (tests/waypoint_emitted_test.cpp).
    const bool defined_everywhere = e.file == "models/pendubot_line.toml" ||
                                    e.file == "models/panda_line.toml" ||
                                    e.file == "models/ur5_table.toml" || e.waypoint_path;
    EXPECT_EQ(projection_singularity(e, params).has_value() || defined_everywhere, e.tangential > 0)
        << "list where the model's projection is undefined";
  }
}

TEST(GeneratedCodeFaultTest, SingularPosesGiveTheirStatusAndFiniteOutputs) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    const SingularPose& pose = singular_poses().at(e.file);
    SCOPED_TRACE(pose.why);
    if (pose.q.empty())
      continue;  // listed as having none (checked by the next test's random states)
    Eigen::VectorXd x = Eigen::VectorXd::Zero(e.states);
    for (int i = 0; i < e.dof; ++i) x[i] = pose.q[static_cast<std::size_t>(i)];
    x.tail(e.dof).setConstant(0.1);
    const auto status = call_everything(e, e.parameter_defaults, x);
    EXPECT_EQ(status.at("feedback"), pose.feedback_status);
    EXPECT_EQ(status.at("dynamics"), 0);
    EXPECT_EQ(status.at("mass_matrix"), 0);
  }
}

TEST(GeneratedCodeFaultTest, ModelsWithoutASingularPoseAreRegularAtRandomStates) {
  RandomStates rng(7);
  for (const auto& e : testing::emitted_models<double>()) {
    if (!singular_poses().at(e.file).q.empty()) continue;
    SCOPED_TRACE(e.file);
    for (int k = 0; k < 50; ++k) {
      const Eigen::VectorXd x = rng.vector(e.states, -10, 10);
      EXPECT_EQ(call_everything(e, e.parameter_defaults, x).at("feedback"), 0);
    }
  }
}

TEST(GeneratedCodeFaultTest, AtTheProjectionsCentreTheStatusIsNonFiniteResult) {
  // puck_circle's output is q itself, so q = 0 is exactly the centre, where
  // grad varpi = 0/0: tangential_coordinates says non_finite_result (4) instead of NaN.
  for (const auto& e : testing::emitted_models<double>()) {
    if (e.file != "models/puck_circle.toml") continue;
    const Eigen::VectorXd x = (Eigen::VectorXd(4) << 0.0, 0.0, 0.1, 0.1).finished();
    const auto status = call_everything(e, e.parameter_defaults, x);
    EXPECT_EQ(status.at("tangential_coordinates"), 4);
    EXPECT_EQ(status.at("feedback"), 3);  // grad lambda = 0: rank_deficient
    return;
  }
  FAIL() << "models/puck_circle.toml is not among the emitted models";
}

TEST(GeneratedCodeFaultTest, BesideTheProjectionsCentreEverythingIsFinite) {
  // A micrometre from the centre varpi is defined, its gradient is about 1/|y - centre|:
  // large but finite, and the status is ok (call_everything checks that nothing is NaN).
  for (const auto& e : testing::emitted_models<double>()) {
    const std::vector<double> params = e.parameter_defaults;
    const auto centre = projection_singularity(e, params);
    if (!centre) continue;  // no projection (checked by EveryModelHasItsFaultsListed)
    SCOPED_TRACE(e.file);
    Derived d = testing::derive(e.file);
    Eigen::VectorXd seed(e.dof);
    for (int i = 0; i < e.dof; ++i) seed[i] = d.model.seed[static_cast<std::size_t>(i)];
    Eigen::VectorXd target = *centre;
    // Off the singular set of every projection here: the last output, except for the UR5's
    // circle and the sphere, whose atan2 projections are singular along the whole vertical
    // through the centre.
    const bool vertical =
        e.file == "models/ur5_circle.toml" || e.file == "models/spatial_arm_sphere.toml";
    target[vertical ? 0 : e.outputs - 1] += 1e-6;
    Eigen::VectorXd x(e.states);
    x << solve_output(e, params, target, seed), Eigen::VectorXd::Constant(e.dof, 0.1);
    Eigen::VectorXd y(e.outputs);
    e.output(params.data(), x.data(), y.data());
    ASSERT_LT((y - target).norm(), 1e-10) << "not beside the centre: " << y.transpose();
    const auto status = call_everything(e, params, x);
    EXPECT_EQ(status.at("tangential_coordinates"), 0);
    EXPECT_EQ(status.at("transversal_coordinates"), 0);  // lambda is defined there
    EXPECT_EQ(status.at("dynamics"), 0);
  }
}

TEST(GeneratedCodeFaultTest, DegenerateParametersGiveAStatusAndFiniteOutputs) {
  // Every parameter zero: no mass, no lengths. M = 0 cannot be solved with.
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    const std::vector<double> zero(e.parameter_defaults.size(), 0.0);
    Eigen::VectorXd x = Eigen::VectorXd::Constant(e.states, 0.3);
    const auto status = call_everything(e, zero, x);
    EXPECT_EQ(status.at("dynamics"), 2);  // singular_mass_matrix
    // A waypoint path's projection comes first (for the five-bar's zero lengths y = 0, the
    // clover's centre, outside its tube: outside_path_tube): its status is feedback's.
    const int projection = status.at("transversal_coordinates");
    EXPECT_EQ(status.at("feedback"), e.waypoint_path && projection != 0 ? projection : 2);
    if (e.file == "models/five_bar_waypoints.toml") {
      EXPECT_EQ(projection, 6);
    }
    EXPECT_EQ(status.at("mass_matrix"), 0);  // M = 0 itself is a finite answer
  }
}

TEST(GeneratedCodeFaultTest, NonFiniteInputsGiveStatus1FromEveryFunction) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    for (int i = 0; i < e.states; ++i) {
      Eigen::VectorXd x = Eigen::VectorXd::Constant(e.states, 0.3);
      x[i] = std::nan("");
      const auto status = call_everything(e, e.parameter_defaults, x);
      for (const auto& [name, s] : status) {
        const bool reads_dq = name != "mass_matrix" && name != "gravity_vector" &&
                              name != "input_matrix" && name != "output" &&
                              name != "output_jacobian";
        if (i < e.dof || reads_dq) {
          EXPECT_EQ(s, 1) << name << " with x[" << i << "] = NaN";
        }
      }
    }
  }
}

TEST(GeneratedCodeSafetyTest, ParamsCarryTheModelDefaults) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    Derived d = testing::derive(e.file);
    ASSERT_EQ(e.parameter_names.size(), d.model.parameters.size());
    for (std::size_t i = 0; i < e.parameter_names.size(); ++i) {
      EXPECT_EQ(e.parameter_names[i], d.model.parameters[i].name);
      EXPECT_EQ(e.parameter_defaults[i], d.model.parameters[i].value);
    }
  }
}

}  // namespace
}  // namespace pfgen
