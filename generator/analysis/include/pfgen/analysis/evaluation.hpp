// Numeric evaluation of every derived quantity at a state, and of the pieces the
// along-path check needs. f_v = M^-1(-C dq - dissipation - G) and g_v = M^-1 B are
// taken by a numeric solve (LDL' when M is positive definite, pivoted LU otherwise).
#pragma once

#include <Eigen/Dense>
#include <optional>

#include "pfgen/control/control.hpp"
#include "pfgen/ir/numeric_function.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"
#include "pfgen/path/waypoint_spline.hpp"

namespace pfgen {

struct Evaluation {
  Eigen::VectorXd q, dq;
  Eigen::MatrixXd M, C;
  Eigen::VectorXd G, dissipation;
  Eigen::MatrixXd B;
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  Eigen::VectorXd f;
  Eigen::MatrixXd g;
  Eigen::VectorXd lambda, Lf_lambda, Lf2_lambda;
  Eigen::MatrixXd LgLf_lambda;
  Eigen::VectorXd xi;
  // pi's c components (one for a path, docs/sets.md) with their Lie derivatives; LgLf_pi has
  // a row per component, eta = (pi_1, Lf pi_1, ..., pi_c, Lf pi_c).
  bool has_pi = false;
  Eigen::VectorXd pi, Lf_pi, Lf2_pi;
  Eigen::MatrixXd LgLf_pi;
  Eigen::VectorXd eta;
  bool mass_singular = false;
  // A waypoint path: whether y = h(q) has a smooth projection (lambda, pi and their Lie
  // derivatives are NaN where not).
  PathResult path = PathResult::ok;
};

class Evaluator {
 public:
  Evaluator(const Model& model, const Mechanics& mechanics, const ControlQuantities& control);

  void set_parameters(const std::vector<double>& values) { params_ = values; }
  const std::vector<double>& parameters() const { return params_; }

  Evaluation evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) const;

  // Pieces for inverse kinematics and the along-path conditions.
  void kinematics(const Eigen::VectorXd& q, Eigen::VectorXd& y, Eigen::MatrixXd& dh) const;
  // g_v = M^-1 B at q; nullopt when M is singular there.
  std::optional<Eigen::MatrixXd> input_field(const Eigen::VectorXd& q) const;
  Eigen::MatrixXd mass(const Eigen::VectorXd& q) const;
  // D(q) = d dissipation / d dq (by unit velocities: exact for damping linear in dq, as
  // from a Rayleigh function R = 1/2 dq' D(q) dq); R >= 0 for every velocity where its
  // symmetric part is positive semidefinite.
  Eigen::MatrixXd damping(const Eigen::VectorXd& q) const;
  Eigen::VectorXd constraint(const Eigen::VectorXd& y) const;
  Eigen::MatrixXd constraint_jacobian(const Eigen::VectorXd& y) const;
  Eigen::VectorXd curve(double theta) const;
  // sigma at the c parameters of a set (docs/sets.md); curve(theta) is c = 1.
  Eigen::VectorXd curve(const Eigen::VectorXd& parameters) const;
  std::optional<double> projection(const Eigen::VectorXd& y) const;
  // A waypoint path's spline (nullptr for a path given by expressions).
  const WaypointSpline* spline() const { return spline_ ? &*spline_ : nullptr; }

  const Model& model() const { return model_; }

 private:
  std::vector<double> inputs_q(const Eigen::VectorXd& q) const;
  std::vector<double> inputs_qdq(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                 PathResult* path) const;
  std::optional<PathLocal> project(const Eigen::VectorXd& y) const;  // waypoints only
  std::vector<double> inputs_y(const Eigen::VectorXd& y) const;

  std::optional<WaypointSpline> spline_;
  std::size_t lambda_count_ = 0, pi_count_ = 0;  // p - c and c (or 0 without a projection)
  Model model_;  // a copy (expressions are shared handles), so no lifetime coupling
  std::vector<double> params_;
  NumericFunction all_;         // (params, q, dq) -> everything of `evaluate`
  NumericFunction kinematics_;  // (params, q) -> y, dh
  NumericFunction actuation_;   // (params, q) -> M, B
  NumericFunction path_;        // (params, y) -> s, ds/dy, varpi
  NumericFunction curve_;       // (params, theta) -> sigma
};

// How far (in each coordinate) random configurations around the seed may spread for tests:
// `fallback`, or for a waypoint path no more than keeps the output within 40% of its tube
// of unique projection (to first order: the sum of dh/dq's column norms at the seed).
double seed_spread(const Model& model, const Evaluator& ev, double fallback);

// Solves M X = R for X; nullopt when M is numerically singular.
std::optional<Eigen::MatrixXd> solve_mass(const Eigen::MatrixXd& M, const Eigen::MatrixXd& R);

// The value of an expression in the parameters alone (an interval end) at `params`, NaN
// when it is not a number there.
double value_at_parameters(const Model& model, const GiNaC::ex& e,
                           const std::vector<double>& params);

}  // namespace pfgen
