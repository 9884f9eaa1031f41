#include "pfgen/ir/ir_sharing.hpp"

#include <cmath>
#include <unordered_map>
#include <utility>

#include "pfgen/model/exact_double.hpp"

namespace pfgen::ir {
namespace {

bool same_weight(Op op, double s, double t, double ratio) {
  if (op == Op::kMul) return s == t;  // exponents (+-1) match exactly
  return std::abs(s - ratio * t) <= 1e-14 * std::abs(s);
}

class Sharing {
 public:
  Sharing(Graph& g, const std::vector<int>& order) : g_(g), remap_(g.size(), -1) {
    for (int id : order) {
      const Node& n = g.node(id);
      if ((n.op == Op::kAdd || n.op == Op::kMul) && n.args.size() >= 2)
        by_first_[n.args.front()].push_back(id);
    }
  }

  // The rewritten node computing old node `id`. Operands of `id` must be built already
  // (a schedule's order guarantees it); the sum or product reused inside is built on demand:
  // its operands are a subset of id's.
  int build(int id) {
    int& done = remap_[static_cast<std::size_t>(id)];
    if (done >= 0) return done;
    const Node n = g_.node(id);  // a copy: the graph grows below
    int result = id;
    switch (n.op) {
      case Op::kConst:
      case Op::kInput:
        break;
      case Op::kAdd:
      case Op::kMul:
        result = rebuild_collection(id, n);
        break;
      case Op::kPowInt:
        result = g_.pow_int(mapped(n.args[0]), static_cast<int>(n.value));
        break;
      default: {
        std::vector<int> args;
        for (int a : n.args) args.push_back(mapped(a));
        result = g_.call(n.op, std::move(args));
      }
    }
    remap_[static_cast<std::size_t>(id)] = result;
    return result;
  }

 private:
  int mapped(int id) {
    const int m = remap_[static_cast<std::size_t>(id)];
    return m >= 0 ? m : build(id);
  }

  int rebuild_collection(int id, const Node& n) {
    double ratio = 1.0;
    const int part = largest_part(id, n, ratio);
    std::unordered_map<int, bool> covered;
    if (part >= 0) {
      for (int a : g_.node(part).args) covered[a] = true;
    }
    if (n.op == Op::kAdd) {
      std::vector<std::pair<double, int>> terms;
      double c0 = n.value;
      if (part >= 0) {
        terms.emplace_back(ratio, build(part));
        c0 -= checked_product(ratio, g_.node(part).value);
      }
      for (std::size_t i = 0; i < n.args.size(); ++i) {
        if (!covered.count(n.args[i])) terms.emplace_back(n.coeffs[i], mapped(n.args[i]));
      }
      return g_.linear(c0, std::move(terms));
    }
    std::vector<std::pair<int, int>> factors;
    double coefficient = n.value;
    if (part >= 0) {
      factors.emplace_back(build(part), 1);
      coefficient = checked_quotient(coefficient, g_.node(part).value);
    }
    for (std::size_t i = 0; i < n.args.size(); ++i) {
      if (!covered.count(n.args[i]))
        factors.emplace_back(mapped(n.args[i]), static_cast<int>(n.coeffs[i]));
    }
    return g_.product(coefficient, factors);
  }

  // The needed node of the same kind with the most operands, all of them operands of `id`
  // with proportional coefficients (sums) or equal exponents (products); -1 if none.
  int largest_part(int id, const Node& n, double& ratio) const {
    std::unordered_map<int, double> weight;
    for (std::size_t i = 0; i < n.args.size(); ++i) weight[n.args[i]] = n.coeffs[i];
    int best = -1;
    for (int a : n.args) {
      auto it = by_first_.find(a);
      if (it == by_first_.end()) continue;
      for (int t : it->second) {
        const Node& c = g_.node(t);
        if (t == id || c.op != n.op || c.args.size() >= n.args.size()) continue;
        if (best >= 0) {
          const Node& b = g_.node(best);
          if (c.args.size() < b.args.size()) continue;
          if (c.args.size() == b.args.size() && c.key >= b.key) continue;
        }
        const auto first = weight.find(c.args[0]);
        const double r = n.op == Op::kAdd ? first->second / c.coeffs[0] : 1.0;
        bool inside = true;
        for (std::size_t i = 0; i < c.args.size() && inside; ++i) {
          const auto w = weight.find(c.args[i]);
          inside = w != weight.end() && same_weight(n.op, w->second, c.coeffs[i], r);
        }
        if (!inside) continue;
        best = t;
        ratio = r;
      }
    }
    return best;
  }

  Graph& g_;
  std::vector<int> remap_;
  std::unordered_map<int, std::vector<int>> by_first_;
};

}  // namespace

std::vector<int> share_partial_terms(Graph& graph, const std::vector<int>& roots) {
  const std::vector<int> order = schedule(graph, roots);
  Sharing sharing(graph, order);
  for (int id : order) sharing.build(id);
  std::vector<int> out;
  for (int r : roots) out.push_back(sharing.build(r));
  return out;
}

}  // namespace pfgen::ir
