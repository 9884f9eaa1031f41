#include "pfgen/emit/code_block.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "pfgen/ir/ir_sharing.hpp"

namespace pfgen {

using GiNaC::ex;

FunctionInputs parameter_inputs(const Model& m) {
  FunctionInputs in;
  for (const auto& p : m.parameters) {
    if (p.is_derived()) {
      // In file order, so earlier derived parameters are already expanded.
      in.derived[p.symbol] = p.definition.subs(in.derived);
    } else {
      in.add(p.symbol, "p." + p.name);
    }
  }
  return in;
}

FunctionInputs function_inputs(const Model& m) {
  FunctionInputs in = parameter_inputs(m);
  const int parameters = static_cast<int>(in.names.size());
  const int n = static_cast<int>(m.dof());
  in.state = ir::StateInputs{parameters, parameters + n, parameters + 2 * n, n};
  for (std::size_t i = 0; i < m.dof(); ++i) in.add(m.q[i], fmt::format("q[{}]", i));
  for (std::size_t i = 0; i < m.dof(); ++i) in.add(m.dq[i], fmt::format("dq[{}]", i));
  for (std::size_t i = 0; i < m.inputs(); ++i) in.add(m.u[i], fmt::format("u[{}]", i));
  return in;
}

ir::OpCounts CodeBlock::op_counts() {
  const std::vector<int> roots = ir::share_partial_terms(graph_, roots_);
  return ir::count_ops(graph_, ir::schedule(graph_, roots));
}

long CodeBlock::unshared_ops(const std::vector<int>& extra) const {
  std::vector<int> roots = roots_;
  roots.insert(roots.end(), extra.begin(), extra.end());
  return ir::count_ops(graph_, ir::schedule(graph_, roots)).total();
}

std::string CodeBlock::code(std::vector<std::string>& root_text, ir::OpCounts& counts) {
  std::string late_code;
  std::string out = code(
      root_text, counts, [](int) { return false; }, late_code);
  return out + late_code;
}

std::string CodeBlock::code(std::vector<std::string>& root_text, ir::OpCounts& counts,
                            const std::function<bool(int input)>& late, std::string& late_code) {
  const std::vector<int> roots = timed([&] { return ir::share_partial_terms(graph_, roots_); });
  const std::vector<int> order = ir::schedule(graph_, roots);
  counts = ir::count_ops(graph_, order);
  std::map<int, std::string> names;
  std::set<int> depends_late;  // in schedule order, a node's operands come before it
  std::string out;
  late_code.clear();
  const char* scalar = use_float_ ? "float" : "double";
  int next = 0;
  for (int id : order) {
    const ir::Node& n = graph_.node(id);
    if (n.op == ir::Op::kInput && late(n.input)) depends_late.insert(id);
    if (n.op == ir::Op::kConst || n.op == ir::Op::kInput) continue;
    const bool is_late =
        std::any_of(n.args.begin(), n.args.end(), [&](int a) { return depends_late.count(a) > 0; });
    if (is_late) depends_late.insert(id);
    const std::string name = fmt::format("t{}", next++);
    (is_late ? late_code : out) +=
        fmt::format("  const {} {} = {};\n", scalar, name, expression(n, names));
    names[id] = name;
  }
  root_text.clear();
  for (int r : roots) root_text.push_back(operand(r, names));
  return out;
}

std::string CodeBlock::operand(int id, const std::map<int, std::string>& names) const {
  const ir::Node& n = graph_.node(id);
  if (n.op == ir::Op::kConst) {
    const std::string lit = format_literal(n.value, use_float_);
    return n.value < 0 ? "(" + lit + ")" : lit;
  }
  if (n.op == ir::Op::kInput) return inputs_.names[static_cast<std::size_t>(n.input)];
  return names.at(id);
}

std::string CodeBlock::expression(const ir::Node& n,
                                  const std::map<int, std::string>& names) const {
  auto arg = [&](std::size_t i) { return operand(n.args[i], names); };
  switch (n.op) {
    case ir::Op::kAdd: {
      std::string s;
      for (std::size_t i = 0; i < n.args.size(); ++i) {
        const double c = n.coeffs[i];
        const bool negative = c < 0;
        std::string term =
            std::abs(c) == 1.0 ? arg(i) : format_literal(std::abs(c), use_float_) + " * " + arg(i);
        if (i == 0) {
          s = (negative ? "-" : "") + term;
        } else {
          s += (negative ? " - " : " + ") + term;
        }
      }
      if (n.value != 0.0) {
        s += (n.value < 0 ? " - " : " + ") + format_literal(std::abs(n.value), use_float_);
      }
      return s;
    }
    case ir::Op::kMul: {
      std::vector<std::string> num, den;
      for (std::size_t i = 0; i < n.args.size(); ++i)
        (n.coeffs[i] > 0 ? num : den).push_back(arg(i));
      std::string s = n.value < 0 ? "-" : "";
      const double c = std::abs(n.value);
      if (c != 1.0 || num.empty()) num.insert(num.begin(), format_literal(c, use_float_));
      for (std::size_t i = 0; i < num.size(); ++i) s += (i ? " * " : "") + num[i];
      if (!den.empty()) {
        std::string d;
        for (std::size_t i = 0; i < den.size(); ++i) d += (i ? " * " : "") + den[i];
        s += den.size() > 1 ? " / (" + d + ")" : " / " + d;
      }
      return s;
    }
    case ir::Op::kPowInt: {
      const int e = static_cast<int>(n.value);
      if (e == 2) return arg(0) + " * " + arg(0);
      if (e == 3) return arg(0) + " * " + arg(0) + " * " + arg(0);
      return e % 2 ? arg(1) + " * " + arg(1) + " * " + arg(0) : arg(1) + " * " + arg(1);
    }
    case ir::Op::kAtan2:
    case ir::Op::kPow:
      return fmt::format("std::{}({}, {})", ir::function_name(n.op), arg(0), arg(1));
    default:
      return fmt::format("std::{}({})", ir::function_name(n.op), arg(0));
  }
}

}  // namespace pfgen
