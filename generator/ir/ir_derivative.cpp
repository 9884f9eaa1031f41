#include "pfgen/ir/ir_derivative.hpp"

#include <utility>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/model/exact_double.hpp"

namespace pfgen::ir {
namespace {

// d node / d operand, as coefficient * prod factor^exponent.
struct Partial {
  double coefficient = 1.0;
  std::vector<std::pair<int, int>> factors;
};

// The operands a node's value depends on: x^e keeps x^(e/2) as a second operand only to
// be computed from it.
std::size_t differentiable_args(const Node& n) {
  return n.op == Op::kPowInt ? 1 : n.args.size();
}

Partial partial(Graph& g, int id, std::size_t i) {
  const Node n = g.node(id);  // a copy: g grows below
  const int a = n.args[0];
  switch (n.op) {
    case Op::kAdd:
      return {n.coeffs[i], {}};
    case Op::kMul: {
      // c prod a_j^e_j with e_j = +-1: d/da_i = e_i c prod_{j != i} a_j^e_j * a_i^(e_i - 1).
      const int e = static_cast<int>(n.coeffs[i]);
      Partial p{checked_product(n.value, e), {}};
      for (std::size_t j = 0; j < n.args.size(); ++j) {
        if (j != i) p.factors.emplace_back(n.args[j], static_cast<int>(n.coeffs[j]));
      }
      if (e < 0) p.factors.emplace_back(n.args[i], -2);
      return p;
    }
    case Op::kPowInt: {
      const int e = static_cast<int>(n.value);
      return {static_cast<double>(e), {{a, e - 1}}};
    }
    case Op::kSqrt:
      return {0.5, {{id, -1}}};
    case Op::kPow: {
      const Node& b = g.node(n.args[1]);
      if (b.op == Op::kConst) {
        const double e = b.value;
        return {e, {{g.call(Op::kPow, {a, g.constant(e - 1.0)}), 1}}};
      }
      if (i == 0) return {1.0, {{n.args[1], 1}, {id, 1}, {a, -1}}};
      return {1.0, {{id, 1}, {g.call(Op::kLog, {a}), 1}}};
    }
    case Op::kSin:
      return {1.0, {{g.call(Op::kCos, {a}), 1}}};
    case Op::kCos:
      return {-1.0, {{g.call(Op::kSin, {a}), 1}}};
    case Op::kTan:
      return {1.0, {{g.linear(1.0, {{1.0, g.pow_int(id, 2)}}), 1}}};
    case Op::kAsin:
    case Op::kAcos: {
      const int root = g.call(Op::kSqrt, {g.linear(1.0, {{-1.0, g.pow_int(a, 2)}})});
      return {n.op == Op::kAsin ? 1.0 : -1.0, {{root, -1}}};
    }
    case Op::kAtan:
      return {1.0, {{g.linear(1.0, {{1.0, g.pow_int(a, 2)}}), -1}}};
    case Op::kAtan2: {
      // atan2(y, x): d/dy = x / (x^2 + y^2), d/dx = -y / (x^2 + y^2).
      const int y = n.args[0], x = n.args[1];
      const int r2 = g.linear(0.0, {{1.0, g.pow_int(x, 2)}, {1.0, g.pow_int(y, 2)}});
      return i == 0 ? Partial{1.0, {{x, 1}, {r2, -1}}} : Partial{-1.0, {{y, 1}, {r2, -1}}};
    }
    case Op::kSinh:
      return {1.0, {{g.call(Op::kCosh, {a}), 1}}};
    case Op::kCosh:
      return {1.0, {{g.call(Op::kSinh, {a}), 1}}};
    case Op::kTanh:
      return {1.0, {{g.linear(1.0, {{-1.0, g.pow_int(id, 2)}}), 1}}};
    case Op::kExp:
      return {1.0, {{id, 1}}};
    case Op::kLog:
      return {1.0, {{a, -1}}};
    case Op::kAbs:
      return {1.0, {{a, 1}, {id, -1}}};  // sign(a), undefined at 0 like |a|'s derivative
    default:
      throw InternalError("partial: not an operation");
  }
}

// coefficient * partial * other, as one product node.
int times(Graph& g, double coefficient, Partial p, int other) {
  p.factors.emplace_back(other, 1);
  return g.product(checked_product(coefficient, p.coefficient), p.factors);
}

}  // namespace

std::vector<int> tangent(Graph& g, const std::vector<int>& roots, const std::vector<int>& seeds) {
  const std::vector<int> order = schedule(g, roots);
  std::vector<int> t(g.size(), -1);  // -1: tangent zero
  for (int id : order) {
    const Node& n = g.node(id);
    if (n.op == Op::kConst) continue;
    if (n.op == Op::kInput) {
      if (n.input < static_cast<int>(seeds.size()))
        t[static_cast<std::size_t>(id)] = seeds[n.input];
      continue;
    }
    std::vector<std::pair<double, int>> terms;
    for (std::size_t i = 0; i < differentiable_args(g.node(id)); ++i) {
      const int ta = t[static_cast<std::size_t>(g.node(id).args[i])];
      if (ta < 0) continue;
      if (g.node(id).op == Op::kAdd) {
        terms.emplace_back(g.node(id).coeffs[i], ta);
      } else {
        terms.emplace_back(1.0, times(g, 1.0, partial(g, id, i), ta));
      }
    }
    if (!terms.empty()) t[static_cast<std::size_t>(id)] = g.linear(0.0, std::move(terms));
  }
  std::vector<int> out;
  for (int r : roots) {
    const int tr = t[static_cast<std::size_t>(r)];
    out.push_back(tr < 0 ? g.constant(0.0) : tr);
  }
  return out;
}

std::vector<int> gradient(Graph& g, int root, const std::vector<int>& wrt) {
  const std::vector<int> order = schedule(g, {root});
  // Contributions to each node's adjoint from the parents already visited (reverse
  // topological order visits every parent before its operands).
  std::vector<std::vector<std::pair<double, int>>> contributions(g.size());
  std::vector<int> adjoint(g.size(), -1);
  contributions[static_cast<std::size_t>(root)].emplace_back(1.0, g.one());
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    const int id = *it;
    auto& mine = contributions[static_cast<std::size_t>(id)];
    if (mine.empty() || g.node(id).op == Op::kConst) continue;
    const int a = g.linear(0.0, std::move(mine));
    adjoint[static_cast<std::size_t>(id)] = a;
    const std::size_t count = differentiable_args(g.node(id));
    for (std::size_t i = 0; i < count; ++i) {
      const int arg = g.node(id).args[i];
      if (g.node(arg).op == Op::kConst) continue;
      auto& theirs = contributions[static_cast<std::size_t>(arg)];
      if (g.node(id).op == Op::kAdd) {
        theirs.emplace_back(g.node(id).coeffs[i], a);
      } else {
        theirs.emplace_back(1.0, times(g, 1.0, partial(g, id, i), a));
      }
    }
  }
  std::vector<int> out;
  for (int index : wrt) {
    const int input = g.input(index);
    const int d = static_cast<std::size_t>(input) < adjoint.size()
                      ? adjoint[static_cast<std::size_t>(input)]
                      : -1;
    out.push_back(d < 0 ? g.constant(0.0) : d);
  }
  return out;
}

std::vector<int> input_range(int first, int count) {
  std::vector<int> v;
  for (int i = 0; i < count; ++i) v.push_back(first + i);
  return v;
}

std::vector<int> velocity_seeds(Graph& graph, const StateInputs& in) {
  std::vector<int> seeds(static_cast<std::size_t>(in.q + in.dof), -1);
  for (int i = 0; i < in.dof; ++i)
    seeds[static_cast<std::size_t>(in.q + i)] = graph.input(in.dq + i);
  return seeds;
}

OutputDerivatives output_derivatives(Graph& graph, int phi, const StateInputs& in) {
  OutputDerivatives d;
  d.gradient = gradient(graph, phi, input_range(in.q, in.dof));
  const std::vector<int> seeds = velocity_seeds(graph, in);
  d.lie_f = tangent(graph, {phi}, seeds)[0];
  d.velocity = tangent(graph, {d.lie_f}, seeds)[0];
  return d;
}

OutputDerivatives composed_output_derivatives(Graph& graph, const std::vector<OutputDerivatives>& h,
                                              const std::vector<int>& gradient,
                                              const std::vector<int>& hessian) {
  const std::size_t p = h.size();
  auto times = [&](int a, int b) { return graph.product(1.0, {{a, 1}, {b, 1}}); };
  OutputDerivatives d;
  const std::size_t n = p == 0 ? 0 : h[0].gradient.size();
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> terms;
    for (std::size_t j = 0; j < p; ++j)
      terms.emplace_back(1.0, times(gradient[j], h[j].gradient[i]));
    d.gradient.push_back(graph.linear(0.0, terms));
  }
  std::vector<std::pair<double, int>> lie, velocity;
  for (std::size_t j = 0; j < p; ++j) {
    lie.emplace_back(1.0, times(gradient[j], h[j].lie_f));
    velocity.emplace_back(1.0, times(gradient[j], h[j].velocity));
    for (std::size_t k = 0; k < p; ++k) {
      velocity.emplace_back(
          1.0, graph.product(1.0, {{hessian[j * p + k], 1}, {h[j].lie_f, 1}, {h[k].lie_f, 1}}));
    }
  }
  d.lie_f = graph.linear(0.0, lie);
  d.velocity = graph.linear(0.0, velocity);
  return d;
}

}  // namespace pfgen::ir
