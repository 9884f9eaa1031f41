// Deterministic text for GiNaC expressions.
//
// GiNaC orders terms by hash values seeded from memory addresses, so printing its trees
// directly gives a different text on every run. This printer sorts the operands of sums
// and products by their own printed text, puts numeric factors first, moves negative
// powers into a denominator and normalizes signs (the first term of a sum inside a product
// or inside sin/cos is positive), so equal expressions print identically across runs:
// l1*l4*sin(q1-q2)/(M11*M22).
#pragma once

#include <ginac/ginac.h>

#include <string>

namespace pfgen {

std::string canonical_string(const GiNaC::ex& e);

}  // namespace pfgen
