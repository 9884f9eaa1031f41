// Metamorphic tests of the whole generator (issue 30): a model and a rewrite of it with the
// same meaning must give the same emitted numbers. Every model of models/ and the build-time
// models is rewritten by tests/metamorphic/rewrite_model.py (parameters as expressions of the
// first, every name prefixed, sums reordered with "+ 0*P") and generated at build time;
// here every emitted function of the rewrite is compared with the original's at random
// states, and each rewrite is generated once more in a separate process, byte for byte.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "metamorphic_models.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::Emitted;
using Pair = std::pair<Emitted<double>, Emitted<double>>;

constexpr int kStates = 16;
// Relative to the largest entry of each result: a rewritten parameter differs from the
// original by an ulp ((0.8/1.0)*m1), so results may differ by a few ulps times the
// conditioning of the solves (M^-1, the decoupling matrix's).
constexpr double kTolerance = 1e-12;

std::vector<Pair> all_pairs() {
  return testing::metamorphic_pairs<double>();
}

class MetamorphicTest : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override { pair_ = all_pairs()[static_cast<std::size_t>(GetParam())]; }

  // Calls `call(emitted, out)` on both and compares status and every entry.
  template <typename Call>
  void same(const std::string& what, std::size_t size, Call&& call, int* ok_count) {
    std::vector<double> a(size, -7.0), b(size, 7.0);
    const int status_a = call(pair_.first, a.data());
    const int status_b = call(pair_.second, b.data());
    ASSERT_EQ(status_a, status_b) << what;
    if (status_a != 0) return;
    ++*ok_count;
    double scale = 0;
    for (const double v : a) scale = std::max(scale, std::abs(v));
    for (std::size_t i = 0; i < size; ++i) {
      ASSERT_TRUE(std::isfinite(a[i])) << what << "[" << i << "]";
      EXPECT_LE(std::abs(a[i] - b[i]), kTolerance * std::max(scale, 1e-300))
          << what << "[" << i << "]: " << a[i] << " (original) vs " << b[i] << " (rewrite)";
    }
  }

  Pair pair_;
};

TEST_P(MetamorphicTest, EveryEmittedFunctionGivesTheOriginalsNumbers) {
  const Emitted<double>& e = pair_.first;
  const Emitted<double>& r = pair_.second;
  SCOPED_TRACE(e.file + " vs " + r.file + ", seed 30");
  ASSERT_EQ(e.dof, r.dof);
  ASSERT_EQ(e.inputs, r.inputs);
  ASSERT_EQ(e.outputs, r.outputs);
  ASSERT_EQ(e.transversal, r.transversal);
  ASSERT_EQ(e.tangential, r.tangential);
  ASSERT_EQ(e.decoupling_rows, r.decoupling_rows);
  ASSERT_EQ(e.feedback_rows, r.feedback_rows);
  const testing::Derived d = testing::derive(e.file);
  testing::RandomStates rng(30);
  const auto n = static_cast<std::size_t>(e.dof), m = static_cast<std::size_t>(e.inputs);
  int ok = 0, feedback_ok = 0;
  for (int k = 0; k < kStates; ++k) {
    const Eigen::VectorXd q = rng.configuration(d.model), dq = rng.vector(e.dof, -1, 1);
    const Eigen::VectorXd ddq = rng.vector(e.dof, -1, 1), u = rng.vector(e.inputs, -1, 1),
                          v = rng.vector(e.inputs, -2, 2);
    Eigen::VectorXd x(e.states);
    x << q, dq;
    const double *qp = q.data(), *dqp = dq.data(), *xp = x.data();
    auto params = [](const Emitted<double>& em) { return em.parameter_defaults.data(); };
    same(
        "mass_matrix", n * n,
        [&](auto& em, double* o) { return em.mass_matrix(params(em), qp, o); }, &ok);
    same(
        "coriolis_matrix", n * n,
        [&](auto& em, double* o) { return em.coriolis_matrix(params(em), qp, dqp, o); }, &ok);
    same(
        "gravity_vector", n,
        [&](auto& em, double* o) { return em.gravity_vector(params(em), qp, o); }, &ok);
    same(
        "dissipation_vector", n,
        [&](auto& em, double* o) { return em.dissipation_vector(params(em), qp, dqp, o); }, &ok);
    same(
        "input_matrix", n * m,
        [&](auto& em, double* o) { return em.input_matrix(params(em), qp, o); }, &ok);
    same(
        "output", static_cast<std::size_t>(e.outputs),
        [&](auto& em, double* o) { return em.output(params(em), qp, o); }, &ok);
    same(
        "output_jacobian", static_cast<std::size_t>(e.outputs) * n,
        [&](auto& em, double* o) { return em.output_jacobian(params(em), qp, o); }, &ok);
    same(
        "bias_forces", n,
        [&](auto& em, double* o) { return em.bias_forces(params(em), qp, dqp, o); }, &ok);
    same(
        "inverse_dynamics", n,
        [&](auto& em, double* o) {
          return em.inverse_dynamics(params(em), qp, dqp, ddq.data(), o);
        },
        &ok);
    same(
        "dynamics", static_cast<std::size_t>(e.states),
        [&](auto& em, double* o) { return em.dynamics(params(em), xp, u.data(), o); }, &ok);
    same(
        "transversal_coordinates", static_cast<std::size_t>(e.transversal),
        [&](auto& em, double* o) { return em.transversal_coordinates(params(em), xp, o); }, &ok);
    if (e.tangential > 0) {
      same(
          "tangential_coordinates", static_cast<std::size_t>(e.tangential),
          [&](auto& em, double* o) { return em.tangential_coordinates(params(em), xp, o); }, &ok);
    }
    same(
        "decoupling_matrix", static_cast<std::size_t>(e.decoupling_rows) * m,
        [&](auto& em, double* o) { return em.decoupling_matrix(params(em), xp, o); }, &ok);
    same(
        "drift_terms", static_cast<std::size_t>(e.decoupling_rows),
        [&](auto& em, double* o) { return em.drift_terms(params(em), xp, o); }, &ok);
    same(
        "feedback", m,
        [&](auto& em, double* o) { return em.feedback(params(em), xp, v.data(), o); },
        &feedback_ok);
    same(
        "transversal_feedback", m,
        [&](auto& em, double* o) { return em.transversal_feedback(params(em), xp, v.data(), o); },
        &feedback_ok);
    if (HasFatalFailure()) return;
  }
  // The comparison saw numbers, not only equal statuses: the dynamics at every state, and
  // the feedback at most of them (a waypoint path's projection may refuse a random state).
  EXPECT_GE(ok, kStates * 10);
  EXPECT_GE(feedback_ok, kStates);
}

// The build generated each rewrite once; a second process must write the same bytes.
TEST_P(MetamorphicTest, ASecondGenerationWritesTheSameBytes) {
  const std::string file = pair_.second.file;
  const std::string name = std::filesystem::path(file).stem().string();
  const std::string out = testing::scratch_folder("metamorphic_" + name);
  std::string log;
  ASSERT_EQ(
      testing::run_command(
          std::string(PFGEN_BINARY) + " generate " + file + " -o " + out + " --force -q", &log),
      0)
      << log;
  const std::string built = std::string(testing::kMetamorphicFolder) + "/" + name + "/" + name;
  for (const char* ext : {".hpp", ".cpp"}) {
    EXPECT_EQ(testing::read_file(out + "/" + name + ext), testing::read_file(built + ext))
        << name << ext << " differs between two runs";
  }
}

std::string pair_name(const ::testing::TestParamInfo<int>& info) {
  return std::filesystem::path(all_pairs()[static_cast<std::size_t>(info.param)].second.file)
      .stem()
      .string();
}

INSTANTIATE_TEST_SUITE_P(Rewrites, MetamorphicTest,
                         ::testing::Range(0, static_cast<int>(all_pairs().size())), pair_name);

}  // namespace
}  // namespace pfgen
