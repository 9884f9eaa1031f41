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

}  // namespace pfgen::ir
