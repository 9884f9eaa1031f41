#include "pfgen/ir/numeric_function.hpp"

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {

NumericFunction::NumericFunction(const std::vector<GiNaC::ex>& outputs,
                                 const std::vector<GiNaC::ex>& inputs)
    : NumericFunction(inputs, [&](ir::Graph&, ir::Lowering& lowering) {
        std::vector<int> nodes;
        for (const auto& e : outputs) nodes.push_back(lowering.lower(e));
        return nodes;
      }) {}

NumericFunction::NumericFunction(const std::vector<GiNaC::ex>& inputs, const Builder& build)
    : input_count_(inputs.size()) {
  std::vector<std::pair<GiNaC::ex, int>> symbols;
  for (std::size_t i = 0; i < inputs.size(); ++i)
    symbols.emplace_back(inputs[i], static_cast<int>(i));
  ir::Lowering lowering(graph_, symbols);
  outputs_ = build(graph_, lowering);
  order_ = ir::schedule(graph_, outputs_);
  scratch_.resize(graph_.size());
}

void NumericFunction::evaluate(const double* in, double* out) const {
  ir::evaluate_nodes(graph_, order_, in, scratch_.data());
  for (std::size_t i = 0; i < outputs_.size(); ++i)
    out[i] = scratch_[static_cast<std::size_t>(outputs_[i])];
}

std::vector<double> NumericFunction::operator()(const std::vector<double>& in) const {
  if (in.size() != input_count_) throw InternalError("numeric function called with wrong arity");
  std::vector<double> out(outputs_.size());
  evaluate(in.data(), out.data());
  return out;
}

}  // namespace pfgen
