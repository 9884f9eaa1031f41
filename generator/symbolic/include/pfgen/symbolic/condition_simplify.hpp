// Simplification of condition expressions (determinants) for display.
//
// GiNaC has no trigonometric simplifier, so a determinant such as
// l1*l4*(sin(q1)*cos(q2) - cos(q1)*sin(q2))/(M11*M22) would stay expanded. This module
// brings the expression to a rational normal form, factors numerator and denominator with
// function calls as atoms, and applies the angle-sum identities and sin^2 + cos^2 = 1
// inside every factor, giving l1*l4*sin(q1-q2)/(M11*M22).
#pragma once

#include <ginac/ginac.h>

namespace pfgen {

// Applies sin(a)cos(b) -+ cos(a)sin(b) = sin(a -+ b), cos(a)cos(b) +- sin(a)sin(b) =
// cos(a -+ b) and c sin(a)^2 + c cos(a)^2 = c to the terms of the expanded expression.
GiNaC::ex combine_trig(const GiNaC::ex& e);

// The smallest (as printed) of: the rational normal form with numerator and denominator
// factored and combine_trig in every factor, and the same after reduce_trig either way.
GiNaC::ex simplify_condition(const GiNaC::ex& e);

// sin and cos of sums and small integer multiples expanded into the single angles, then
// every power of cos (keep_sine) or of sin above the first replaced through
// sin^2 + cos^2 = 1: a canonical polynomial form, in which the identity cancels.
GiNaC::ex reduce_trig(const GiNaC::ex& e, bool keep_sine);

// For showing matrices such as M(q): the smallest of e, combine_trig(e) and combine_trig of
// both reduce_trig forms (l1^2 sin(q1)^2 + l1^2 cos(q1)^2 becomes l1^2).
GiNaC::ex simplify_for_display(const GiNaC::ex& e);

}  // namespace pfgen
