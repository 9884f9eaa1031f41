#include "pfgen/control/control.hpp"

#include <fmt/format.h>

#include "pfgen/symbolic/derivative.hpp"

namespace pfgen {

using GiNaC::ex;
using GiNaC::matrix;

VirtualOutput make_virtual_output(const ex& value, const SymbolList& q, const SymbolList& dq) {
  VirtualOutput v;
  v.value = value;
  v.gradient = gradient(value, q);
  ex lie = 0;
  for (unsigned i = 0; i < q.size(); ++i) lie += v.gradient(i, 0) * dq[i];
  v.lie_f = lie;
  // dq' Hess(phi) dq as d(Lf phi)/dq . dq: N derivatives instead of N^2.
  ex quad = 0;
  for (unsigned i = 0; i < q.size(); ++i) quad += derivative(lie, q[i]) * dq[i];
  v.velocity_term = quad;
  return v;
}

namespace {

// Lg phi with g = (0_{N x m}; G_v), G_v opaque symbols: d phi/dq * 0 + d phi/d dq * G_v.
bool lg_vanishes(const ex& phi, const Model& model, const std::vector<GiNaC::symbol>& gv) {
  const std::size_t n = model.dof(), m = model.inputs();
  for (std::size_t j = 0; j < m; ++j) {
    ex lg = 0;
    for (std::size_t i = 0; i < n; ++i) {
      lg += derivative(phi, model.q[i]) * 0 + derivative(phi, model.dq[i]) * gv[i * m + j];
    }
    if (!lg.is_zero()) return false;
  }
  return true;
}

}  // namespace

ControlQuantities derive_control(const Model& model) {
  ControlQuantities c;
  const unsigned p = static_cast<unsigned>(model.outputs());
  const unsigned n = static_cast<unsigned>(model.dof());
  c.output = matrix(p, 1);
  c.output_jacobian = matrix(p, n);
  GiNaC::exmap y_to_h;
  for (unsigned i = 0; i < p; ++i) {
    c.output(i, 0) = model.output[i].value;
    for (unsigned j = 0; j < n; ++j)
      c.output_jacobian(i, j) = derivative(model.output[i].value, model.q[j]);
    y_to_h[model.y[i]] = model.output[i].value;
  }
  c.constraint = matrix(p - 1, 1);
  c.constraint_jacobian = matrix(p - 1, p);
  for (unsigned i = 0; i + 1 < p; ++i) {
    c.constraint(i, 0) = model.constraint[i].value;
    for (unsigned j = 0; j < p; ++j)
      c.constraint_jacobian(i, j) = derivative(model.constraint[i].value, model.y[j]);
  }
  std::vector<GiNaC::symbol> gv;
  for (unsigned i = 0; i < n * model.inputs(); ++i) gv.emplace_back(fmt::format("gv{}", i));
  c.lg_lambda_zero = true;
  for (unsigned i = 0; i + 1 < p; ++i) {
    const ex lambda = model.constraint[i].value.subs(y_to_h);
    c.lambda.push_back(make_virtual_output(lambda, model.q, model.dq));
    c.lg_lambda_zero = c.lg_lambda_zero && lg_vanishes(lambda, model, gv);
  }
  if (model.projection) {
    const ex pi = model.projection->value.subs(y_to_h);
    c.pi = make_virtual_output(pi, model.q, model.dq);
    c.lg_pi_zero = lg_vanishes(pi, model, gv);
  }
  return c;
}

}  // namespace pfgen
