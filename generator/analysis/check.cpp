#include "pfgen/analysis/check.hpp"

#include <fmt/format.h>

#include <sstream>

namespace pfgen {

std::string symbolic_stop_note(ChildOutcome outcome, double timeout_seconds,
                               std::size_t memory_mib) {
  switch (outcome) {
    case ChildOutcome::timed_out:
      return fmt::format(
          "symbolic form not found within {:g} s (--symbolic-timeout); checked numerically only",
          timeout_seconds);
    case ChildOutcome::out_of_memory:
      return fmt::format(
          "symbolic form not found within the memory budget of {} MiB (--budget-memory); "
          "checked numerically only",
          memory_mib);
    default:
      return "symbolic form could not be computed; checked numerically only";
  }
}

CheckReport check_model(const Model& model, const Mechanics& mech, const ControlQuantities& control,
                        const Evaluator& ev, const CheckOptions& options) {
  CheckReport r;
  r.dof = model.dof();
  r.inputs = model.inputs();
  r.outputs = model.outputs();
  r.states = 2 * r.dof;
  // lambda has p - c components on a set of dimension c (c = 1 for a path, docs/sets.md):
  // the transversal subsystem has 2(p - c) states, the tangential one 2c.
  r.set_dimension = model.set_dimension();
  r.manifold_dim = r.states - 2 * (r.outputs - r.set_dimension);
  r.relative_degree = control.lg_lambda_zero;
  r.transversal_feasible = r.inputs + r.set_dimension >= r.outputs;
  r.tangential_feasible = r.inputs >= r.outputs;

  // The symbolic forms are a nicety: a model whose determinant explodes is still checked
  // numerically along the path, so this child gets its own, shorter time limit.
  announce_stage("finding the symbolic form of the conditions");
  std::ostringstream no_messages;
  const ChildResult symbolic = run_in_child(
      {options.symbolic_timeout_seconds, options.memory_mib},
      [&](std::ostream&) {
        const auto [c315, c326] = symbolic_conditions(model, mech, control);
        return serialize_conditions(c315, c326);
      },
      no_messages);
  bool parsed = false;
  if (symbolic.outcome == ChildOutcome::finished) {
    parsed = deserialize_conditions(symbolic.output, r.condition_3_15, r.condition_3_26);
  }
  if (!parsed) {
    const std::string note =
        symbolic_stop_note(symbolic.outcome, options.symbolic_timeout_seconds, options.memory_mib);
    r.condition_3_15 = SymbolicCondition{};
    r.condition_3_26 = SymbolicCondition{};
    r.condition_3_15.applies = r.inputs + r.set_dimension >= r.outputs;
    r.condition_3_26.applies = r.inputs >= r.outputs;
    r.condition_3_15.note = r.condition_3_26.note = note;
  }

  if (const WaypointSpline* spline = ev.spline()) {
    CheckReport::Tube tube;
    tube.radius = spline->tube_radius();
    tube.curvature_radius = spline->min_radius();
    if (!model.seed.empty()) {
      Eigen::VectorXd y;
      Eigen::MatrixXd dh;
      ev.kinematics(Eigen::Map<const Eigen::VectorXd>(model.seed.data(),
                                                      static_cast<long>(model.seed.size())),
                    y, dh);
      if (const auto d = spline->distance(y)) tube.seed_distance = *d;
    }
    r.tube = tube;
  }
  if (!model.has_curve()) {
    r.along_path_note = "the path has no [path].curve: no along-path check";
  } else if (model.seed.empty()) {
    r.along_path_note = "the model has no [check].seed: no along-path check";
  } else {
    announce_stage("checking the conditions along the path");
    r.along_path = check_along_path(model, ev);
  }
  return r;
}

}  // namespace pfgen
