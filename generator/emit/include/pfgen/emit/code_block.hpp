// One block of straight-line emitted code: GiNaC expressions and derivative nodes lowered
// into one IR graph (so they share every common subexpression), sums and products sharing
// their parts (ir_sharing.hpp), scheduled and printed as `const Scalar tK = ...;` lines.
#pragma once

#include <ginac/ginac.h>

#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pfgen/emit/literals.hpp"
#include "pfgen/ir/ir.hpp"
#include "pfgen/ir/ir_derivative.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

// Names of a function's inputs: parameters, then q, dq and u. A parameter defined by
// others is no input: it is computed from them (its definition substituted), so a
// changed Params field takes effect in every function at once.
struct FunctionInputs {
  std::vector<std::pair<GiNaC::ex, int>> symbols;
  std::vector<std::string> names;
  GiNaC::exmap derived;  // derived parameter -> its definition in independent ones
  // The input slots of q, dq and u (set by function_inputs). They follow the independent
  // parameters only, not every [parameters] entry: a derived one has no slot.
  ir::StateInputs state;
  void add(const GiNaC::ex& symbol, const std::string& name) {
    symbols.emplace_back(symbol, static_cast<int>(names.size()));
    names.push_back(name);
  }
};

// The parameters alone (the path's functions take theta next), and with q, dq and u.
FunctionInputs parameter_inputs(const Model& m);
FunctionInputs function_inputs(const Model& m);

class CodeBlock {
 public:
  CodeBlock(const FunctionInputs& inputs, bool use_float, EmitStats* stats = nullptr)
      : inputs_(inputs),
        use_float_(use_float),
        stats_(stats),
        lowering_(graph_, inputs.symbols, inputs.derived) {}

  // A root computing e; returns its index among the roots.
  int add(const GiNaC::ex& e) { return add_node(node(e)); }

  // A root computing graph node `id` (built with graph()).
  int add_node(int id) {
    roots_.push_back(id);
    return static_cast<int>(roots_.size() - 1);
  }

  // Runs `build` (which adds nodes to graph()) and counts its time as lowering.
  template <typename F>
  auto timed(F&& build) {
    const auto start = std::chrono::steady_clock::now();
    auto result = build();
    if (stats_) {
      stats_->lowering_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return result;
  }

  // The graph node of e, without making it a root.
  int node(const GiNaC::ex& e) {
    return timed([&] { return lowering_.lower(e); });
  }

  ir::Graph& graph() { return graph_; }
  ir::Lowering& lowering() { return lowering_; }

  // The operations the roots cost (after sharing), without writing the code.
  ir::OpCounts op_counts();
  // What the roots and `extra` nodes cost before sharing (quick; an upper bound).
  long unshared_ops(const std::vector<int>& extra) const;

  // Statements computing every root; fills the text of each root's value.
  std::string code(std::vector<std::string>& root_text, ir::OpCounts& counts);
  // The same in two parts: the statements that depend on no input for which `late(input)`
  // holds are returned, the others go to `late_code` (for values the caller computes
  // between the two from the first part's roots: a waypoint path's projection of y = h(q)).
  std::string code(std::vector<std::string>& root_text, ir::OpCounts& counts,
                   const std::function<bool(int input)>& late, std::string& late_code);

 private:
  std::string operand(int id, const std::map<int, std::string>& names) const;
  std::string expression(const ir::Node& n, const std::map<int, std::string>& names) const;

  const FunctionInputs& inputs_;
  bool use_float_;
  EmitStats* stats_;
  ir::Graph graph_;
  ir::Lowering lowering_;
  std::vector<int> roots_;
};

}  // namespace pfgen
