#include "pfgen/control/control.hpp"

#include <fmt/format.h>

#include "pfgen/symbolic/derivative.hpp"

namespace pfgen {

using GiNaC::ex;
using GiNaC::matrix;

VirtualOutput make_virtual_output(const ex& value, const SymbolList& q, const SymbolList& dq,
                                  bool derivatives) {
  VirtualOutput v;
  v.value = value;
  if (!derivatives) {
    v.gradient = matrix(0, 0);
    v.lie_f = v.velocity_term = 0;
    return v;
  }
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
      lg += derivative(phi, model.dq[i]) * gv[i * m + j];  // the q block of g is 0
    }
    if (!lg.is_zero()) return false;
  }
  return true;
}

// phi(y) with y replaced by h(q). GiNaC's subs walks into the replacement too, which for a
// long chain's link positions (products of rotations, shared subtrees) takes time
// exponential in the number of links; this walks phi alone.
class Composed : public GiNaC::map_function {
 public:
  explicit Composed(const GiNaC::exmap& y_to_h) : y_to_h_(y_to_h) {}
  ex operator()(const ex& e) override {
    if (GiNaC::is_a<GiNaC::symbol>(e)) {
      const auto it = y_to_h_.find(e);
      return it == y_to_h_.end() ? e : it->second;
    }
    return e.map(*this);
  }

 private:
  const GiNaC::exmap& y_to_h_;
};

}  // namespace

std::vector<std::pair<GiNaC::realsymbol, std::string>> NumericPath::inputs() const {
  std::vector<std::pair<GiNaC::realsymbol, std::string>> in;
  for (std::size_t i = 0; i < lambda.size(); ++i)
    in.emplace_back(lambda[i], fmt::format("path.lambda[{}]", i));
  in.emplace_back(theta, "path.theta");
  auto add = [&](const std::vector<GiNaC::realsymbol>& v, const char* field) {
    for (std::size_t i = 0; i < v.size(); ++i)
      in.emplace_back(v[i], fmt::format("path.{}[{}]", field, i));
  };
  add(grad_lambda, "grad_lambda");
  add(hess_lambda, "hess_lambda");
  add(grad_theta, "grad_theta");
  add(hess_theta, "hess_theta");
  return in;
}

ControlQuantities derive_control(const Model& model) {
  ControlQuantities c;
  const unsigned p = static_cast<unsigned>(model.outputs());
  const unsigned n = static_cast<unsigned>(model.dof());
  c.symbolic_derivatives = !model.robot || model.dof() <= kSymbolicRobotDof;
  c.output = matrix(p, 1);
  c.output_jacobian = c.symbolic_derivatives ? matrix(p, n) : matrix(0, 0);
  GiNaC::exmap y_to_h;
  for (unsigned i = 0; i < p; ++i) {
    c.output(i, 0) = model.output[i].value;
    for (unsigned j = 0; j < n && c.symbolic_derivatives; ++j)
      c.output_jacobian(i, j) = derivative(model.output[i].value, model.q[j]);
    y_to_h[model.y[i]] = model.output[i].value;
  }
  // p - 1 rows; none for a path given by waypoints, whose lambda is numeric.
  const unsigned rows = static_cast<unsigned>(model.constraint.size());
  c.constraint = matrix(rows, 1);
  c.constraint_jacobian = matrix(rows, p);
  for (unsigned i = 0; i < rows; ++i) {
    c.constraint(i, 0) = model.constraint[i].value;
    for (unsigned j = 0; j < p; ++j)
      c.constraint_jacobian(i, j) = derivative(model.constraint[i].value, model.y[j]);
  }
  std::vector<GiNaC::symbol> gv;
  for (unsigned i = 0; i < n * model.inputs(); ++i) gv.emplace_back(fmt::format("gv{}", i));
  // A chain's link positions depend on q alone by construction (its [output].y, like any
  // model's, cannot name a velocity), so Lg lambda = Lg pi = 0 without differentiating them:
  // GiNaC's diff walks the shared subtrees of a long chain's positions once per path.
  auto lg_zero = [&](const ex& phi) {
    return !c.symbolic_derivatives || lg_vanishes(phi, model, gv);
  };
  c.lg_lambda_zero = true;
  for (unsigned i = 0; i < rows; ++i) {
    const ex lambda = Composed(y_to_h)(model.constraint[i].value);
    c.lambda.push_back(make_virtual_output(lambda, model.q, model.dq, c.symbolic_derivatives));
    c.lg_lambda_zero = c.lg_lambda_zero && lg_zero(lambda);
  }
  if (model.has_waypoints()) {
    NumericPath path;
    for (unsigned k = 0; k + 1 < p; ++k) {
      path.lambda.emplace_back(fmt::format("path_lambda{}", k));
      for (unsigned i = 0; i < p; ++i) {
        path.grad_lambda.emplace_back(fmt::format("path_grad_lambda{}", k * p + i));
        for (unsigned j = 0; j < p; ++j)
          path.hess_lambda.emplace_back(fmt::format("path_hess_lambda{}", (k * p + i) * p + j));
      }
    }
    for (unsigned i = 0; i < p; ++i) {
      path.grad_theta.emplace_back(fmt::format("path_grad_theta{}", i));
      for (unsigned j = 0; j < p; ++j)
        path.hess_theta.emplace_back(fmt::format("path_hess_theta{}", i * p + j));
    }
    // h depends on q alone, so Lg lambda = Lg pi = 0 whatever the path.
    for (const auto& l : path.lambda) {
      VirtualOutput lambda;
      lambda.value = l;
      c.lambda.push_back(lambda);
    }
    VirtualOutput pi;
    pi.value = path.theta;
    c.pi = {pi};
    c.lg_pi_zero = true;
    c.numeric_path = path;
    return c;
  }
  c.lg_pi_zero = !model.projections.empty();
  for (const LocatedExpr& projection : model.projections) {
    const ex pi = Composed(y_to_h)(projection.value);
    c.pi.push_back(make_virtual_output(pi, model.q, model.dq, c.symbolic_derivatives));
    c.lg_pi_zero = c.lg_pi_zero && lg_zero(pi);
  }
  return c;
}

ir::OutputDerivatives numeric_path_derivatives(ir::Graph& graph, ir::Lowering& lowering,
                                               const ControlQuantities& control,
                                               const ir::StateInputs& in, int component) {
  const NumericPath& path = *control.numeric_path;
  const bool pi = component == kPathPi;
  const std::size_t p = control.output.rows();
  std::vector<ir::OutputDerivatives> h;
  for (unsigned i = 0; i < control.output.rows(); ++i)
    h.push_back(ir::output_derivatives(graph, lowering.lower(control.output(i, 0)), in));
  // The `count` symbols of v from `first` (all of them for pi).
  auto nodes = [&](const std::vector<GiNaC::realsymbol>& v, std::size_t count) {
    const std::size_t first = pi ? 0 : static_cast<std::size_t>(component) * count;
    std::vector<int> out;
    for (std::size_t i = first; i < first + count; ++i) out.push_back(lowering.lower(v[i]));
    return out;
  };
  return ir::composed_output_derivatives(graph, h,
                                         nodes(pi ? path.grad_theta : path.grad_lambda, p),
                                         nodes(pi ? path.hess_theta : path.hess_lambda, p * p));
}

}  // namespace pfgen
