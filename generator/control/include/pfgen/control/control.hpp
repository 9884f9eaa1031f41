// Transverse feedback linearization quantities for a mechanical system (chapter 3):
// the virtual outputs lambda = s o h (3.16) and pi = varpi o h (3.23) and the pieces of
// their Lie derivatives along f and g of (3.10).
#pragma once

#include <ginac/ginac.h>

#include <optional>

#include "pfgen/ir/ir.hpp"
#include "pfgen/ir/ir_derivative.hpp"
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

// A path given by waypoints (docs/paths.md) has no expression s(y): lambda (its p - 1
// transversal components: the signed distance for p = 2, the distances along the frame's
// two normals for p = 3) and pi = theta* (the position along it) are computed numerically
// by projecting y = h(q) onto the spline (templates/spline_path.inc). These symbols stand
// for the projection's results -- the values and their gradient and Hessian (row-major) in
// y -- as inputs of the emitted and evaluated expressions, which compose them with h
// (ir::composed_output_derivatives). Component i's gradient starts at i * p of
// grad_lambda, its Hessian at i * p * p of hess_lambda, as in PathLocal.
struct NumericPath {
  std::vector<GiNaC::realsymbol> lambda;
  GiNaC::realsymbol theta{"path_theta"};
  std::vector<GiNaC::realsymbol> grad_lambda, hess_lambda, grad_theta, hess_theta;
  // All of them in this order, with the names of the emitted PathLocal fields.
  std::vector<std::pair<GiNaC::realsymbol, std::string>> inputs() const;
};

struct ControlQuantities {
  GiNaC::matrix output;               // h(q), p x 1
  GiNaC::matrix output_jacobian;      // dh/dq, p x N
  GiNaC::matrix constraint;           // s(y), (p-1) x 1, in y
  GiNaC::matrix constraint_jacobian;  // ds/dy, (p-1) x p, in y
  std::vector<VirtualOutput> lambda;  // p - c (c = 1 for a path, docs/sets.md)
  std::vector<VirtualOutput> pi;      // c components, or none without a projection
  // Lg lambda and Lg pi computed with g = (0, G_v), G_v an opaque N x m matrix of
  // symbols: zero here is a symbolic proof of relative degree at least 2.
  bool lg_lambda_zero = false;
  bool lg_pi_zero = false;
  // False for a [robot] chain of more than kSymbolicRobotDof joints: its link positions are
  // long products of rotations whose symbolic derivatives swell, so output_jacobian and the
  // virtual outputs' gradient, lie_f and velocity_term are left empty (0 x 0, 0) and every
  // consumer differentiates the lowered value on the IR graph (ir::output_derivatives).
  bool symbolic_derivatives = true;
  // Set for a path given by waypoints: lambda[i].value and pi->value are then the symbols
  // numeric_path->lambda and ->theta, with no derivatives (they come from the projection).
  std::optional<NumericPath> numeric_path;
};

VirtualOutput make_virtual_output(const GiNaC::ex& value, const SymbolList& q, const SymbolList& dq,
                                  bool derivatives = true);

ControlQuantities derive_control(const Model& model);

// The pieces of lambda's component `component` (or, for kPathPi, of pi) of a waypoint path
// on a graph whose inputs are a state's (`in`) and NumericPath's symbols: h's own pieces
// composed with the projection's gradient and Hessian (ir::composed_output_derivatives).
inline constexpr int kPathPi = -1;
ir::OutputDerivatives numeric_path_derivatives(ir::Graph& graph, ir::Lowering& lowering,
                                               const ControlQuantities& control,
                                               const ir::StateInputs& in, int component);

}  // namespace pfgen
