#include "pfgen/app/derivation_budget.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/symbolic/expression_size.hpp"

namespace pfgen {

std::size_t derived_size(const Mechanics& mechanics, const ControlQuantities& control,
                         std::size_t limit) {
  ExpressionSize counter(limit);
  std::size_t total = 0;
  auto add = [&](const GiNaC::ex& e) { total = std::min(limit + 1, total + counter.of(e)); };
  // A long chain's link positions share their subtrees: nothing differentiates or prints
  // them (control.symbolic_derivatives is false), they are only lowered, once per distinct
  // node, so they count as the graph they become.
  ExpressionSize shared(limit);
  auto add_value = [&](const GiNaC::ex& e) {
    if (control.symbolic_derivatives)
      add(e);
    else
      shared.of(e);
  };
  for (const GiNaC::matrix* m : {&mechanics.mass, &mechanics.coriolis, &mechanics.gravity,
                                 &mechanics.dissipation, &mechanics.input, &control.output_jacobian,
                                 &control.constraint, &control.constraint_jacobian}) {
    for (unsigned i = 0; i < m->nops(); ++i) add(m->op(i));
  }
  for (unsigned i = 0; i < control.output.nops(); ++i) add_value(control.output.op(i));
  std::vector<const VirtualOutput*> outputs;
  for (const auto& l : control.lambda) outputs.push_back(&l);
  for (const auto& pi : control.pi) outputs.push_back(&pi);
  for (const VirtualOutput* v : outputs) {
    add_value(v->value);
    add(v->lie_f);
    add(v->velocity_term);
    for (unsigned i = 0; i < v->gradient.nops(); ++i) add(v->gradient.op(i));
  }
  return std::min(limit + 1, total + shared.distinct());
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
