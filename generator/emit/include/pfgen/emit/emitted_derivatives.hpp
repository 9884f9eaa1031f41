// The derivatives the emitted state functions need, built on the IR graph by algorithmic
// differentiation (ir_derivative.hpp) instead of symbolically:
//
// - the Euler–Lagrange right-hand side of (3.8) without forces, -(C dq + dR/d dq + G), from
//   the Lagrangian. With W(q, dq) = grad_q K . dq (a directional derivative),
//   d/d dq_i W = grad_q K_i + (dM/dt dq)_i, so C dq = dM/dt dq - grad_q K
//   = grad_dq W - 2 grad_q K: two reverse sweeps and one forward sweep over K, against the
//   N^3 Christoffel symbols of the symbolic route;
// - for a virtual output phi(q) (lambda_i, pi): grad phi, Lf phi = grad phi . dq and
//   dq' Hess(phi) dq, the pieces of (3.10)'s Lie derivatives, by one reverse and two forward
//   sweeps.
#pragma once

#include <vector>

#include "pfgen/ir/ir.hpp"
#include "pfgen/ir/ir_derivative.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

using ir::output_derivatives;
using ir::OutputDerivatives;
using ir::StateInputs;

// -C dq for the kinetic energy node K (of any form, e.g. 1/2 dq' M dq for a model given by
// its equations of motion without C): 2 grad_q K - grad_dq W.
std::vector<int> coriolis_forces(ir::Graph& graph, int kinetic, const StateInputs& in);

// M(q) a for the kinetic energy node K and the accelerations a (inputs a_first ..): the
// gradient over dq of the directional derivative of K along a, a Hessian-vector product by
// two sweeps, without forming M.
std::vector<int> inertial_forces(ir::Graph& graph, int kinetic, const StateInputs& in, int a_first);

// -(C dq + damping + G) for a model given by its equations of motion without C: C dq from
// K = 1/2 dq' M dq, damping and G as given.
std::vector<int> equations_rhs(ir::Graph& graph, ir::Lowering& lowering, const Model& model,
                               const Mechanics& mechanics, const StateInputs& in);

// -(C dq + dR/d dq + G) as nodes, for a model in Lagrangian form.
std::vector<int> lagrangian_rhs(ir::Graph& graph, ir::Lowering& lowering, const Model& model,
                                const StateInputs& in);

}  // namespace pfgen
