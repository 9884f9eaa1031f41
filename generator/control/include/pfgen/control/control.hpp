// Transverse feedback linearization quantities for a mechanical system (chapter 3):
// the virtual outputs lambda = s o h (3.16) and pi = varpi o h (3.23) and the pieces of
// their Lie derivatives along f and g of (3.10).
#pragma once

#include <ginac/ginac.h>

#include <optional>

#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

// A scalar virtual output phi(q). Since phi depends on q only and f = (dq, f_v),
// g = (0, g_v):
//   Lf phi    = grad(phi)' dq
//   Lf^2 phi  = dq' Hess(phi) dq + grad(phi)' f_v
//   LgLf phi  = grad(phi)' g_v
// velocity_term holds dq' Hess(phi) dq; the rest needs f_v and g_v, which are taken by a
// numeric solve with M (a symbolic M^-1 swells beyond small cases).
struct VirtualOutput {
  GiNaC::ex value;
  GiNaC::matrix gradient;  // N x 1
  GiNaC::ex lie_f;         // Lf phi
  GiNaC::ex velocity_term;
};

struct ControlQuantities {
  GiNaC::matrix output;               // h(q), p x 1
  GiNaC::matrix output_jacobian;      // dh/dq, p x N
  GiNaC::matrix constraint;           // s(y), (p-1) x 1, in y
  GiNaC::matrix constraint_jacobian;  // ds/dy, (p-1) x p, in y
  std::vector<VirtualOutput> lambda;  // p - 1
  std::optional<VirtualOutput> pi;
  // Lg lambda and Lg pi computed with g = (0, G_v), G_v an opaque N x m matrix of
  // symbols: zero here is a symbolic proof of relative degree at least 2.
  bool lg_lambda_zero = false;
  bool lg_pi_zero = false;
  // False for a [robot] chain of more than kSymbolicRobotDof joints: its link positions are
  // long products of rotations whose symbolic derivatives swell, so output_jacobian and the
  // virtual outputs' gradient, lie_f and velocity_term are left empty (0 x 0, 0) and every
  // consumer differentiates the lowered value on the IR graph (ir::output_derivatives).
  bool symbolic_derivatives = true;
};

VirtualOutput make_virtual_output(const GiNaC::ex& value, const SymbolList& q, const SymbolList& dq,
                                  bool derivatives = true);

ControlQuantities derive_control(const Model& model);

}  // namespace pfgen
