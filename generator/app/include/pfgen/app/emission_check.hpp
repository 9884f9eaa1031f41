// generate's last line of defence (issue 30): every quantity the emitter lowered is evaluated
// on its IR at a few states and compared with the Evaluator (the route of check and eval,
// which shares no lowering or differentiation code with emission's slots and sweeps). A
// difference is an InternalError naming the emitted function: exit 3, nothing written.
#pragma once

#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/emit/lowered_quantity.hpp"

namespace pfgen {

// A checker for EmitOptions::verify. It keeps references to the model and the evaluator.
QuantityCheck emission_check(const Model& model, const Evaluator& evaluator);

}  // namespace pfgen
