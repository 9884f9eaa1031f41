// What emission shows a checker before anything is written (issue 30): the lowered IR of a
// quantity an emitted function computes, with the inputs its nodes read. The application
// evaluates it at a few states and compares with the Evaluator's independent route
// (app/emission_check.hpp), so that code the generator can see is wrong is never written.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pfgen/emit/code_block.hpp"
#include "pfgen/ir/ir.hpp"

namespace pfgen {

enum class Quantity {
  mass,              // M (kDof x kDof, row-major)
  coriolis,          // C (kDof x kDof)
  gravity,           // G
  dissipation,       // dR/d dq
  input,             // B (kDof x kInputs)
  output,            // y = h(q)
  output_jacobian,   // dh/dq (kOutputs x kDof)
  bias_forces,       // C dq + dR/d dq + G
  inverse_dynamics,  // M ddq + C dq + dR/d dq + G, ddq the inputs from `acceleration`
  rhs_with_u,        // B u - C dq - dR/d dq - G
  rhs_free,          // -(C dq + dR/d dq + G)
  lie_f,             // Lf of each virtual output (lambda_1.., then pi_1..): grad . dq
  velocity_term,     // dq' Hess(phi) dq of each virtual output
};

const char* quantity_name(Quantity q);

struct LoweredQuantity {
  std::string function;  // the emitted function that computes it
  Quantity quantity;
  const ir::Graph* graph = nullptr;
  const FunctionInputs* inputs = nullptr;
  std::vector<int> nodes;
  int acceleration = -1;  // the first ddq input (inverse_dynamics)
};

// Throws InternalError naming the function when the quantity is not what the model means.
using QuantityCheck = std::function<void(const LoweredQuantity&)>;

}  // namespace pfgen
