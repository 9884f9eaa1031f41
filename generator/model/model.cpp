#include "pfgen/model/model.hpp"

#include <algorithm>

#include "pfgen/model/exact_double.hpp"

namespace pfgen {

bool Parameter::is_derived() const {
  return !symbol_free(definition);
}

const std::vector<ChainJoint>& Model::robot_joints() const {
  static const std::vector<ChainJoint> kNone;
  return robot ? robot->chain.joints : kNone;
}

SymbolList Model::parameter_symbols() const {
  SymbolList symbols;
  for (const auto& p : parameters) symbols.push_back(p.symbol);
  return symbols;
}

std::vector<double> Model::parameter_values(
    const std::vector<std::pair<std::string, double>>& overrides) const {
  std::vector<double> values;
  GiNaC::exmap known;
  bool overridden = false;  // before that, the exactly evaluated defaults hold
  for (const auto& p : parameters) {
    auto it = std::find_if(overrides.begin(), overrides.end(),
                           [&](const auto& o) { return o.first == p.name; });
    double v = p.value;
    if (it != overrides.end()) {
      v = it->second;
      overridden = true;
    } else if (overridden && !GiNaC::is_a<GiNaC::numeric>(p.definition)) {
      const GiNaC::ex e = GiNaC::evalf(p.definition.subs(known));
      if (GiNaC::is_a<GiNaC::numeric>(e)) v = GiNaC::ex_to<GiNaC::numeric>(e).to_double();
    }
    values.push_back(v);
    known[p.symbol] = v;
  }
  return values;
}

}  // namespace pfgen
