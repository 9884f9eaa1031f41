// Algorithmic differentiation on the IR graph: the derivative of emitted code as more
// emitted code, in the same graph (so hash-consing shares it with everything else).
//
// Symbolic differentiation writes a separate expression for every partial derivative; for
// the Coriolis vector C(q, dq) dq that means the N^3 Christoffel terms of (3.8). Reverse mode
// gets the whole gradient of a scalar for a small constant times the cost of the scalar
// itself ("cheap gradient principle"), and forward mode a directional derivative likewise,
// so C dq = d/dq_dot (grad_q K . dq) - 2 grad_q K costs O(cost of K) instead of O(N^3).
//
// The derivative nodes are built without flattening nested sums and products into their
// parents: flattening an adjoint that feeds several operands would copy its terms into each.
#pragma once

#include <vector>

#include "pfgen/ir/ir.hpp"

namespace pfgen::ir {

// Tangents of `roots` when input i moves along the node seeds[i] (-1: input i is fixed;
// seeds is indexed by input index, shorter means fixed). A root that does not depend on a
// moving input gets the constant 0.
std::vector<int> tangent(Graph& graph, const std::vector<int>& roots,
                         const std::vector<int>& seeds);

// d root / d input for every input index in `wrt` (reverse mode; one pass for all of them).
std::vector<int> gradient(Graph& graph, int root, const std::vector<int>& wrt);

// Where q, dq and u start among a function's inputs (parameters come first).
struct StateInputs {
  int q = 0, dq = 0, u = 0;
  int dof = 0;
};

// The pieces of (3.10)'s Lie derivatives of a virtual output phi(q): grad phi,
// Lf phi = grad phi . dq and dq' Hess(phi) dq, by one reverse and two forward sweeps.
struct OutputDerivatives {
  std::vector<int> gradient;  // d phi / dq_i
  int lie_f = -1;             // grad phi . dq
  int velocity = -1;          // dq' Hess(phi) dq
};

OutputDerivatives output_derivatives(Graph& graph, int phi, const StateInputs& in);

// The same pieces for phi(q) = Phi(h(q)) where Phi is known only at y = h(q), by its
// gradient (p nodes) and Hessian (p x p, row-major) there -- a path given by waypoints,
// whose projection is numeric (docs/paths.md). With y' = dh/dq dq and
// a_j = dq' Hess(h_j) dq (the output's own pieces, `h`):
//   grad phi = dh/dq' grad Phi,  Lf phi = grad Phi . y',
//   dq' Hess(phi) dq = y'' Hess(Phi) y' + grad Phi . a.
OutputDerivatives composed_output_derivatives(Graph& graph, const std::vector<OutputDerivatives>& h,
                                              const std::vector<int>& gradient,
                                              const std::vector<int>& hessian);

// The input indices first .. first + count - 1.
std::vector<int> input_range(int first, int count);
// Seeds moving q along dq (the time derivative at fixed dq), for `tangent`.
std::vector<int> velocity_seeds(Graph& graph, const StateInputs& in);

}  // namespace pfgen::ir
