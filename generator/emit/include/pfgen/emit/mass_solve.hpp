// Emitted code that solves M X = X in place for the right-hand sides of one function, by an
// unrolled LDL' factorization of M that follows M's sparsity (structural zeros that stay zero
// in the factor are never touched).
//
// The code is written into each function rather than called: inside one function the
// processor overlaps the factorization's chain of divisions with the expressions that do not
// need it (12% of `feedback` for the 6-link chain, docs/performance.md).
#pragma once

#include <ginac/ginac.h>

#include <string>

namespace pfgen {

struct MassSolve {
  const GiNaC::matrix* mass = nullptr;  // for the structure only
  std::string rhs;                      // array name, kDof x cols, row-major
  unsigned cols = 1;
  std::string on_failure;  // a statement; runs when M is not numerically positive definite
  bool use_float = false;
};

std::string mass_solve_code(const MassSolve& solve);

}  // namespace pfgen
