#include "pfgen/derivation_budget.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pfgen/diagnostics.hpp"

namespace pfgen {

namespace {

// Tree sizes of GiNaC's shared subexpressions, memoized by node: the cost is the number of
// distinct nodes, not the (possibly exponential) printed size. Sizes saturate at limit + 1.
class SizeCounter {
 public:
  explicit SizeCounter(std::size_t limit) : cap_(limit + 1) {}

  std::size_t size(const GiNaC::ex& e) {
    // Explicit post-order stack: derived expressions can be deeper than the C++ stack.
    // op(i) of a sum or product may build a fresh node on every call, so the children are
    // taken once and kept with their parent.
    struct Item {
      GiNaC::ex node;
      std::vector<GiNaC::ex> children;
      bool expanded;
    };
    std::vector<Item> pending{{e, {}, false}};
    while (!pending.empty()) {
      Item& top = pending.back();
      const GiNaC::basic* key = &GiNaC::ex_to<GiNaC::basic>(top.node);
      if (sizes_.count(key) != 0) {
        pending.pop_back();
        continue;
      }
      if (!top.expanded) {
        top.expanded = true;
        for (std::size_t i = 0; i < top.node.nops(); ++i) top.children.push_back(top.node.op(i));
        const std::vector<GiNaC::ex> children = top.children;  // `top` moves as pending grows
        for (const auto& c : children) pending.push_back({c, {}, false});
        continue;
      }
      std::size_t total = 1;
      for (const auto& c : top.children) {
        total = std::min(cap_, total + sizes_.at(&GiNaC::ex_to<GiNaC::basic>(c)));
      }
      sizes_.emplace(key, total);
      keep_.push_back(top.node);  // keeps the node alive, so no other node reuses its address
      for (auto& c : top.children) keep_.push_back(std::move(c));
      pending.pop_back();
    }
    return sizes_.at(&GiNaC::ex_to<GiNaC::basic>(e));
  }

 private:
  std::size_t cap_;
  std::unordered_map<const GiNaC::basic*, std::size_t> sizes_;
  std::vector<GiNaC::ex> keep_;
};

}  // namespace

std::size_t expression_size(const GiNaC::ex& e, std::size_t limit) {
  return SizeCounter(limit).size(e);
}

std::size_t derived_size(const Mechanics& mechanics, const ControlQuantities& control,
                         std::size_t limit) {
  SizeCounter counter(limit);
  std::size_t total = 0;
  auto add = [&](const GiNaC::ex& e) { total = std::min(limit + 1, total + counter.size(e)); };
  for (const GiNaC::matrix* m :
       {&mechanics.mass, &mechanics.coriolis, &mechanics.gravity, &mechanics.dissipation,
        &mechanics.input, &control.output, &control.output_jacobian, &control.constraint,
        &control.constraint_jacobian}) {
    for (unsigned i = 0; i < m->nops(); ++i) add(m->op(i));
  }
  std::vector<const VirtualOutput*> outputs;
  for (const auto& l : control.lambda) outputs.push_back(&l);
  if (control.pi) outputs.push_back(&*control.pi);
  for (const VirtualOutput* v : outputs) {
    add(v->value);
    add(v->lie_f);
    add(v->velocity_term);
    for (unsigned i = 0; i < v->gradient.nops(); ++i) add(v->gradient.op(i));
  }
  return total;
}

void enforce_size_budget(const std::string& file, const Mechanics& mechanics,
                         const ControlQuantities& control, const DerivationBudget& budget) {
  if (derived_size(mechanics, control, budget.size) <= budget.size) return;
  throw InputError(fmt::format(
      "{}: error: the derived expressions have more than {} nodes, the derivation budget "
      "(raise it with --budget-size)\n",
      file, budget.size));
}

}  // namespace pfgen
