// Common-subexpression elimination inside sums and products.
//
// Hash-consing shares equal nodes only. Expressions of mechanisms are full of sums that
// contain other sums' terms: the angle q1 + q2 + q3 contains q1 + q2, the velocity of link k
// contains that of link k - 1, so an N-link chain writes O(N^2) additions where O(N) will
// do. This pass rewrites every sum (product) that is needed as the largest other needed sum
// (product) whose terms (factors) it contains, plus what remains:
//   a + b + c + d  ->  (a + b + c) + d   when a + b + c is computed anyway,
//   2a + 2b + c    ->  2 (a + b) + c     (sums match up to a common factor),
//   k x y z        ->  (k / k') (k' x y) z.
#pragma once

#include <vector>

#include "pfgen/ir/ir.hpp"

namespace pfgen::ir {

// New roots computing the same values as `roots` with the rewritten nodes (added to graph).
std::vector<int> share_partial_terms(Graph& graph, const std::vector<int>& roots);

}  // namespace pfgen::ir
