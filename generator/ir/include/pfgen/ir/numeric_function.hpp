// Fast numeric evaluation of GiNaC expressions: lowered once into pfgen's IR (generator/ir,
// shared subexpressions evaluated once) and evaluated in its schedule.
#pragma once

#include <ginac/ginac.h>

#include <functional>
#include <vector>

#include "pfgen/ir/ir.hpp"

namespace pfgen {

class NumericFunction {
 public:
  NumericFunction() = default;
  // `inputs` are the symbols the expressions may use, in the order of `evaluate`'s input.
  NumericFunction(const std::vector<GiNaC::ex>& outputs, const std::vector<GiNaC::ex>& inputs);
  // Outputs built as nodes by `build`, given the graph and a lowering of `inputs` (for
  // quantities computed on the graph itself, such as the Newton–Euler sweeps).
  using Builder = std::function<std::vector<int>(ir::Graph&, ir::Lowering&)>;
  NumericFunction(const std::vector<GiNaC::ex>& inputs, const Builder& build);

  std::size_t input_count() const { return input_count_; }
  std::size_t output_count() const { return outputs_.size(); }
  std::size_t operation_count() const { return order_.size(); }

  // out[i] = outputs[i](in). Not thread-safe (uses a scratch buffer).
  void evaluate(const double* in, double* out) const;
  std::vector<double> operator()(const std::vector<double>& in) const;

 private:
  std::size_t input_count_ = 0;
  ir::Graph graph_;
  std::vector<int> order_;
  std::vector<int> outputs_;
  mutable std::vector<double> scratch_;
};

}  // namespace pfgen
