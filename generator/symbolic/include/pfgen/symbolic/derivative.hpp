// Symbolic differentiation, d e / d s, for every derivative pfgen takes (M from K, the
// Christoffel symbols, G, B, dh/dq, ds/dy, the Lie derivatives of lambda and pi).
//
// The result equals GiNaC's e.diff(s), but elementary functions are differentiated by their
// known derivatives here. GiNaC's function::derivative first asks for an explicit derivative
// and, for sin, cos and the others, gets a std::logic_error, which it catches before
// applying the chain rule: one thrown exception per function node. On the chain benchmark
// that was a quarter of the generation time (docs/performance.md). Subexpressions that
// GiNaC shares between terms are differentiated once per call (memoized by node).
#pragma once

#include <ginac/ginac.h>

namespace pfgen {

GiNaC::ex derivative(const GiNaC::ex& e, const GiNaC::symbol& s);

}  // namespace pfgen
