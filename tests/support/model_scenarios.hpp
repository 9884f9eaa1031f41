// A built-in model's scenario from models/scenarios/NAME.toml (docs/pfsim.md), loaded with
// the shape of the model's emitted code (M: a PFGEN_RUNTIME_MODEL adapter). The tests run
// from the source tree.
#pragma once

#include <string>

#include "pfgen/runtime/closed_loop.hpp"
#include "scenario_loader.hpp"

namespace pfgen::testing {

template <class M>
runtime::Scenario model_scenario(const std::string& name) {
  const pfsim::ModelShape shape{M::kDof,          M::kInputs,       M::kOutputs, M::kTangential,
                                M::kFeedbackRows, M::kSetDimension, {}};
  return pfsim::load_scenario(std::string("models/scenarios/") + M::kName + ".toml", name, shape);
}

}  // namespace pfgen::testing
