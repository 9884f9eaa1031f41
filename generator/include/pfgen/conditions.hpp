// The conditions of transverse feedback linearization for a mechanical system:
// feasibility counts, the symbolic forms of (3.15) and (3.26), and the check along the
// path (inverse kinematics with continuation, margins, failures).
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "pfgen/child_process.hpp"
#include "pfgen/control.hpp"
#include "pfgen/evaluation.hpp"
#include "pfgen/mechanics.hpp"
#include "pfgen/model.hpp"

namespace pfgen {

struct SymbolicCondition {
  bool applies = false;                   // false: the counts rule the condition out
  std::optional<std::string> expression;  // the condition holds where expression != 0
  std::string form;                       // what the expression is, e.g. "det(dh*g_v)"
  bool identically_zero = false;          // the condition fails everywhere
  bool sufficient_only = false;           // expression != 0 implies the condition
  std::string note;                       // why there is no symbolic form, or a remark
};

struct PathFailure {
  double theta = 0.0;
  Eigen::VectorXd y, q;
  std::string condition;  // "3.15", "3.26", "path_regularity", "mass_matrix"
  double margin = 0.0;
  int sample = -1;  // index of the failing sample; -1 for a zero located between samples
};

struct AlongPathResult {
  int samples = 0;
  bool transversal_ok = true;
  bool tangential_ok = true;
  double min_margin_3_15 = 0.0;
  std::optional<double> min_margin_3_26;
  std::vector<PathFailure> failures;
  std::vector<double> ik_failures;       // curve parameters where the path was not reached
  double max_constraint_residual = 0.0;  // max |s(sigma(theta))| over the samples
};

struct CheckReport {
  std::size_t dof = 0, inputs = 0, outputs = 0, states = 0, manifold_dim = 0;
  bool relative_degree = false;       // Lg lambda identically zero
  bool transversal_feasible = false;  // m >= p - 1
  bool tangential_feasible = false;   // m > p - 1
  SymbolicCondition condition_3_15;
  SymbolicCondition condition_3_26;
  std::optional<AlongPathResult> along_path;
  std::string along_path_note;  // why there is no along-path check
};

struct CheckOptions {
  double symbolic_timeout_seconds = 10.0;
  std::size_t memory_mib = 4096;  // address-space limit of the symbolic child
};

CheckReport check_model(const Model& model, const Mechanics& mechanics,
                        const ControlQuantities& control, const Evaluator& evaluator,
                        const CheckOptions& options = {});

// The note of a check whose symbolic child stopped with `outcome`: what ran out (the time
// of --symbolic-timeout, the memory budget) or that it failed.
std::string symbolic_stop_note(ChildOutcome outcome, double timeout_seconds,
                               std::size_t memory_mib);

// The symbolic forms alone (run in the current process, no time limit).
std::pair<SymbolicCondition, SymbolicCondition> symbolic_conditions(
    const Model& model, const Mechanics& mechanics, const ControlQuantities& control);

AlongPathResult check_along_path(const Model& model, const Evaluator& evaluator);

// Margins of (3.15) and (3.26) at configuration q (see docs/cli.md).
struct PointMargins {
  bool regular_path = true;
  bool mass_invertible = true;
  double margin_3_15 = 0.0, scale_3_15 = 0.0;
  std::optional<double> margin_3_26;
  double scale_3_26 = 0.0;
  double det_3_15 = 0.0;  // signed determinant when [dh*g_v | kappa] is square
  double det_3_26 = 0.0;  // signed determinant when dh*g_v is square
};
PointMargins point_margins(const Model& model, const Evaluator& evaluator, const Eigen::VectorXd& q,
                           const Eigen::VectorXd& tangent);

}  // namespace pfgen
