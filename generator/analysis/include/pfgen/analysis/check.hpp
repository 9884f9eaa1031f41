// `pfgen check`: the feasibility counts, the symbolic forms of (3.15) and (3.26) (in a
// child process with its own time limit) and the check along the path, in one report.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "pfgen/analysis/along_path.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/common/child_process.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/control/symbolic_conditions.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

struct CheckReport {
  std::size_t dof = 0, inputs = 0, outputs = 0, states = 0, manifold_dim = 0;
  std::size_t set_dimension = 1;      // c (docs/sets.md)
  bool relative_degree = false;       // Lg lambda identically zero
  bool transversal_feasible = false;  // m >= p - c
  bool tangential_feasible = false;   // m > p - 1
  SymbolicCondition condition_3_15;
  SymbolicCondition condition_3_26;
  std::optional<AlongPathResult> along_path;
  std::string along_path_note;  // why there is no along-path check
  // A path given by waypoints: the tube of unique projection (WaypointSpline::tube_radius),
  // the smallest radius of curvature, and how far the seed's output is from the path; the
  // controller can start only inside the tube.
  struct Tube {
    double radius = 0.0;
    double curvature_radius = 0.0;
    std::optional<double> seed_distance;
    bool ok() const { return !seed_distance || *seed_distance < radius; }
  };
  std::optional<Tube> tube;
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

}  // namespace pfgen
