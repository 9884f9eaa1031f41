// Reads the scenarios of a model (models/scenarios/NAME.toml, docs/pfsim.md) into
// runtime::Scenario. Errors are FILE:LINE:COL: error: MESSAGE (thrown as InputError).
#pragma once

#include <string>
#include <vector>

#include "pfgen/runtime/closed_loop.hpp"

namespace pfgen::pfsim {

struct ModelShape {
  int dof, inputs, outputs, tangential, feedback_rows;
  int set_dimension;                 // c (docs/sets.md): 1 on a path
  std::vector<double> input_limits;  // |u_i| limits (the largest finite value: none)
};

// All scenario names of the file, in file order.
std::vector<std::string> scenario_names(const std::string& path);

runtime::Scenario load_scenario(const std::string& path, const std::string& name,
                                const ModelShape& shape);

struct ScenarioError {
  std::string message;  // formatted diagnostics
};

}  // namespace pfgen::pfsim
