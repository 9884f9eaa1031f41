#include "pfgen/emit/emit.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string_view>

#include "pfgen/analysis/along_path.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/common/folder_output.hpp"
#include "pfgen/common/text_safety.hpp"
#include "pfgen/emit/code_block.hpp"
#include "pfgen/emit/emitted_derivatives.hpp"
#include "pfgen/emit/mass_solve.hpp"
#include "pfgen/ir/ir.hpp"
#include "pfgen/ir/numeric_function.hpp"
#include "pfgen/mechanics/newton_euler.hpp"
#include "pfgen/model/exact_double.hpp"
#include "pfgen/symbolic/derivative.hpp"
#include "pfgen_templates.hpp"

namespace pfgen {

const char* quantity_name(Quantity q) {
  switch (q) {
    case Quantity::mass:
      return "M";
    case Quantity::coriolis:
      return "C";
    case Quantity::gravity:
      return "G";
    case Quantity::dissipation:
      return "dR/d dq";
    case Quantity::input:
      return "B";
    case Quantity::output:
      return "h";
    case Quantity::output_jacobian:
      return "dh/dq";
    case Quantity::bias_forces:
      return "C dq + dR/d dq + G";
    case Quantity::inverse_dynamics:
      return "M ddq + C dq + dR/d dq + G";
    case Quantity::rhs_with_u:
      return "B u - C dq - dR/d dq - G";
    case Quantity::rhs_free:
      return "-(C dq + dR/d dq + G)";
    case Quantity::lie_f:
      return "Lf of the virtual outputs";
    case Quantity::velocity_term:
      return "dq' Hess dq of the virtual outputs";
  }
  return "?";
}

using GiNaC::ex;

namespace {

// ---- literals and text helpers -------------------------------------------------------

std::string replace_all(std::string text, const std::string& key, const std::string& value) {
  std::size_t at = 0;
  while ((at = text.find(key, at)) != std::string::npos) {
    text.replace(at, key.size(), value);
    at += value.size();
  }
  return text;
}

// `text` as one shell word: the "Regenerate with" line may be copied into a shell, and a
// model path such as `m;touch x.toml` must not run anything there.
std::string shell_word(const std::string& text) {
  const bool plain = std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view("/._-+,:=@%").find(c) != std::string_view::npos;
  });
  if (plain && !text.empty()) return text;
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string without_final_newline(std::string text) {
  if (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

using TemplateValues = std::map<std::string, std::string>;

// Replaces every @KEY@ of a template by its value in one pass: a value is never scanned
// again, so text that came from the model (a description holding "@NAME@") stays text.
// A placeholder without a value is a bug in the templates.
std::string fill_template(const std::string& text, const TemplateValues& values) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find('@', at);
    if (open == std::string::npos) break;
    std::size_t close = open + 1;
    while (close < text.size() &&
           (std::isupper(static_cast<unsigned char>(text[close])) || text[close] == '_')) {
      ++close;
    }
    if (close == open + 1 || close >= text.size() || text[close] != '@') {
      out.append(text, at, open + 1 - at);
      at = open + 1;
      continue;
    }
    const std::string key = text.substr(open + 1, close - open - 1);
    const auto it = values.find(key);
    if (it == values.end()) throw InternalError("template placeholder @" + key + "@ has no value");
    out.append(text, at, open - at);
    out += it->second;
    at = close + 1;
  }
  out.append(text, at, std::string::npos);
  return out;
}

// ---- the emitter ---------------------------------------------------------------------

struct Function {
  std::string declaration;  // for the header, with its comment
  std::string definition;
  std::string name;
  ir::OpCounts counts;
};

// The symbolic route is abandoned when its partial cost outgrows the differentiated route's
// this many times (Emitter::differentiate_rhs).
constexpr long kSymbolicGiveUp = 2;

// Asked with the nodes built so far; true ends the build early.
using Stop = std::function<bool(const std::vector<int>&)>;

std::string counts_text(const ir::OpCounts& c) {
  return fmt::format("{} op{} ({} add, {} mul, {} div, {} call)", c.total(),
                     c.total() == 1 ? "" : "s", c.adds, c.muls, c.divs, c.calls);
}

// `text` as // comment lines of at most 100 characters, broken at spaces.
std::string wrapped_comment(const std::string& text) {
  constexpr std::size_t kWidth = 100 - 3;  // after "// "
  std::string out, line;
  std::istringstream words(text);
  for (std::string word; words >> word;) {
    if (!line.empty() && line.size() + 1 + word.size() > kWidth) {
      out += "// " + line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  if (!line.empty()) out += "// " + line + "\n";
  return out;
}

class Emitter {
 public:
  Emitter(const Model& m, const Mechanics& mech, const ControlQuantities& c, const EmitOptions& o)
      : model_(m),
        mechanics_(mech),
        control_(c),
        options_(o),
        inputs_(function_inputs(m)),
        dof_(static_cast<unsigned>(m.dof())),
        input_count_(static_cast<unsigned>(m.inputs())),
        output_count_(static_cast<unsigned>(m.outputs())),
        set_dimension_(static_cast<unsigned>(m.set_dimension())),
        transversal_rows_(static_cast<unsigned>(c.lambda.size())),
        tangential_rows_(static_cast<unsigned>(c.pi.size())),
        diagonal_(!mech.rigid_body && is_diagonal(mech.mass)),
        mass_pattern_(mech.rigid_body ? dense_pattern(static_cast<unsigned>(m.dof())) : mech.mass),
        sketch_(sketch_matrix(m)) {
    if (c.numeric_path) {
      // The projection's results, read from the function's local PathLocal `path`.
      for (const auto& [symbol, name] : c.numeric_path->inputs()) inputs_.add(symbol, name);
    }
    state_ = inputs_.state;
    // lambda has p - c components and pi c (none without a projection): docs/sets.md.
    decoupling_rows_ = transversal_rows_ + tangential_rows_;
    feedback_rows_ =
        tangential_rows_ > 0 && input_count_ >= output_count_ ? output_count_ : transversal_rows_;
  }

  GeneratedFiles run() {
    const std::string q_args = "const Params& p, const Scalar* q";
    add_matrix_function("mass_matrix", "M(q), the mass matrix (kDof x kDof)",
                        q_args + ", Scalar* M",
                        dynamics(mechanics_.mass, &NewtonEuler::mass_matrix));
    add_matrix_function("coriolis_matrix", "C(q, dq), Coriolis matrix (kDof x kDof)",
                        q_args + ", const Scalar* dq, Scalar* C",
                        dynamics(mechanics_.coriolis, &NewtonEuler::coriolis_matrix));
    add_matrix_function("gravity_vector", "G(q) = dV/dq (kDof)", q_args + ", Scalar* G",
                        dynamics(mechanics_.gravity, &NewtonEuler::gravity_vector));
    add_matrix_function("dissipation_vector", "dR/d dq (kDof)",
                        q_args + ", const Scalar* dq, Scalar* d",
                        dynamics(mechanics_.dissipation, &NewtonEuler::dissipation_vector));
    add_matrix_function("input_matrix", "B(q) = d forces / du (kDof x kInputs)",
                        q_args + ", Scalar* B", matrix_nodes(mechanics_.input));
    add_matrix_function("output", "y = h(q) (kOutputs)", q_args + ", Scalar* y",
                        matrix_nodes(control_.output));
    add_matrix_function("output_jacobian", "dh/dq (kOutputs x kDof)", q_args + ", Scalar* J",
                        control_.symbolic_derivatives ? matrix_nodes(control_.output_jacobian)
                                                      : output_jacobian_nodes());
    add_matrix_function("sketch",
                        "points of the mechanism for drawings ([sketch]; kSketchPoints x "
                        "kSketchDimension, none without one)",
                        q_args + ", Scalar* points", matrix_nodes(sketch_));
    add_path();
    add_dynamics();
    add_inverse_dynamics();
    add_coordinates();
    add_decoupling();
    add_drift();
    add_feedback_terms();
    add_feedback(
        "feedback", feedback_rows_,
        feedback_rows_ == output_count_
            ? (set_dimension_ == 1
                   ? "u = alpha(x) + beta(x) v, the feedback (3.5) for lambda and pi: the closed "
                     "loop has d2/dt2 lambda_i = v_i and d2/dt2 pi = v_p; v[kFeedbackRows..m) "
                     "moves along ker D"
                   : "u = alpha(x) + beta(x) v, the feedback (3.5) for lambda and pi: the closed "
                     "loop has d2/dt2 lambda_i = v_i (i < p - c) and d2/dt2 pi_k = v_{p-c+k}; "
                     "v[kFeedbackRows..m) moves along ker D")
            : "u = alpha(x) + beta(x) v, the feedback (3.5) for lambda: the closed loop has "
              "d2/dt2 lambda_i = v_i; v[kFeedbackRows..m) moves along ker D");
    add_feedback(
        "transversal_feedback", transversal_rows_,
        set_dimension_ == 1
            ? "the feedback (3.5) for lambda alone (the fallback of section 3.3.4 when the "
              "tangential transformation is unavailable): d2/dt2 lambda_i = v_i, "
              "v[p-1..m) along the kernel of the lambda rows"
            : "the feedback (3.5) for lambda alone (the fallback of section 3.3.4 when "
              "the tangential transformation is unavailable): d2/dt2 lambda_i = v_i, "
              "v[p-c..m) along the kernel of the lambda rows");
    return files();
  }

 private:
  using Matrix = GiNaC::matrix;

  std::string scalar() const { return options_.use_float ? "float" : "double"; }

  // The size of an output array as the header's constants spell it (kDof * kDof for M),
  // checked against the number of entries written.
  std::string sized(const std::string& out, int count) const {
    // Not static: the curve's sizes depend on this model's set dimension.
    const std::map<std::string, std::string> sizes = {
        {"M", "kDof * kDof"},
        {"C", "kDof * kDof"},
        {"G", "kDof"},
        {"d", "kDof"},
        {"h", "kDof"},
        {"tau", "kDof"},
        {"B", "kDof * kInputs"},
        {"y", "kOutputs"},
        {"J", "kOutputs * kDof"},
        {"dy", set_dimension_ == 1 ? "kOutputs" : "kOutputs * kSetDimension"},
        {"xdot", "kStates"},
        {"xi", "kTransversal"},
        {"eta", "kTangential"},
        {"D", "kDecouplingRows * kInputs"},
        {"b", "kDecouplingRows"},
        {"u", "kInputs"},
        {"interval", set_dimension_ == 1 ? "2" : "2 * kSetDimension"},
        {"points", "kSketchPoints * kSketchDimension"}};
    const auto it = sizes.find(out);
    if (it == sizes.end()) throw InternalError("no named size for output " + out);
    const std::map<std::string, long> values = {
        {"kDof", dof_},
        {"kInputs", input_count_},
        {"kOutputs", output_count_},
        {"kStates", 2 * dof_},
        {"kTransversal", 2 * transversal_rows_},
        {"kTangential", 2 * tangential_rows_},
        {"kSetDimension", set_dimension_},
        {"kDecouplingRows", decoupling_rows_},
        {"kSketchPoints", static_cast<long>(sketch_.rows())},
        {"kSketchDimension", static_cast<long>(sketch_.cols())},
        {"2", 2}};
    long value = 1;
    std::string rest = it->second;
    for (std::size_t at = 0; at != std::string::npos;) {
      const std::size_t star = rest.find(" * ", at);
      value *= values.at(rest.substr(at, star == std::string::npos ? star : star - at));
      at = star == std::string::npos ? star : star + 3;
    }
    if (value != count)
      throw InternalError("output " + out + " has " + std::to_string(count) + " entries, not " +
                          it->second);
    return it->second;
  }

  // The body without `(void)x;` for what it uses, and without the unused locals q and dq:
  // nothing is silenced that is not actually unused.
  static std::string without_unused(std::string body) {
    // Occurrences of `name` as a whole word (no regex: bodies run to thousands of lines).
    auto uses = [&](const std::string& name) {
      auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
      std::size_t count = 0;
      for (std::size_t at = body.find(name); at != std::string::npos;
           at = body.find(name, at + name.size())) {
        // A member (p.q, v->x) is not the name itself.
        const bool starts =
            at == 0 || (!word(body[at - 1]) && body[at - 1] != '.' && body[at - 1] != '>');
        const bool ends = at + name.size() >= body.size() || !word(body[at + name.size()]);
        count += starts && ends;
      }
      return count;
    };
    // q and dq first: dropping an unused local can leave x unused.
    for (const std::string name : {"q", "dq", "x", "p", "theta", "values"}) {
      const std::string silence = "  (void)" + name + ";\n";
      if (body.find(silence) == std::string::npos) continue;
      std::size_t declared = std::string::npos;
      std::string declaration;
      for (const char* type : {"double", "float"}) {
        const std::string text = std::string("  const ") + type + "* " + name + " = ";
        if (body.find(text) != std::string::npos) declared = body.find(text), declaration = text;
      }
      // Uses besides the silencing line (and the local's own declaration).
      const std::size_t others = uses(name) - 1 - (declared != std::string::npos ? 1 : 0);
      body = replace_all(body, silence, "");
      if (others > 0) continue;
      if (declared != std::string::npos) {
        declared = body.find(declaration);  // again: the removal above may have moved it
        body.erase(declared, body.find('\n', declared) + 1 - declared);
      } else {
        body = silence + body;  // an unused parameter: silenced at the top
      }
    }
    return body;
  }

  std::string lit(double v) const { return format_literal(v, options_.use_float); }
  std::string sig(const std::string& s) const { return replace_all(s, "Scalar", scalar()); }

  void add_function(const std::string& name, const std::string& ret, const std::string& args,
                    const std::string& doc, const std::string& body, const ir::OpCounts& counts) {
    Function f;
    f.name = name;
    f.counts = counts;
    // The same comment at the declaration and at the definition, wrapped to lines of at
    // most 100 characters.
    const std::string comment =
        wrapped_comment(doc + ". Expressions after CSE: " + counts_text(counts) + ".");
    f.declaration = fmt::format("{}{} {}({}) noexcept;\n", comment, ret, name, sig(args));
    f.definition = fmt::format("{}{} {}({}) noexcept {{\n{}}}\n", comment, ret, name, sig(args),
                               without_unused(body));
    functions_.push_back(std::move(f));
  }

  // A function of the state that needs lambda or pi: for a waypoint path it takes the
  // caller's PathState after the Params (docs/paths.md), and an overload with the
  // signature of every other model starts from a global search instead (for tools and
  // tests; firmware keeps a PathState, which makes the projection O(log segments)).
  void add_state_function(const std::string& name, const std::string& args, const std::string& doc,
                          const std::string& body, const ir::OpCounts& counts) {
    if (!control_.numeric_path) {
      add_function(name, "Status", "const Params& p, " + args, doc, body, counts);
      return;
    }
    add_function(name, "Status", "const Params& p, PathState& s, " + args,
                 doc + "; s: the projection's warm start, updated", body, counts);
    const std::string out = args.substr(args.rfind('*') + 2);
    std::string call = "p, s";
    for (std::size_t at = 0; at != std::string::npos;) {
      const std::size_t comma = args.find(',', at);
      const std::string arg = args.substr(at, comma == std::string::npos ? comma : comma - at);
      call += ", " + arg.substr(arg.rfind(' ') + 1);
      at = comma == std::string::npos ? comma : comma + 1;
    }
    Function f;
    f.name = name;
    const std::string comment = wrapped_comment(
        "As above, without a PathState: the projection starts from a global search over the "
        "path's segments");
    f.declaration =
        fmt::format("{}Status {}({}) noexcept;\n", comment, name, sig("const Params& p, " + args));
    f.definition = fmt::format(
        "{0}Status {1}({2}) noexcept {{\n  PathState s{{}};\n  const Status found = "
        "path_state_of(p, x, s);\n  if (found != Status::ok) {{\n    set_zero({3}, {4});\n"
        "    return found;\n  }}\n  return {1}({5});\n}}\n",
        comment, name, sig("const Params& p, " + args), out, size_of_output(out), call);
    overloads_.push_back(std::move(f));
  }

  // The size of a state function's output array.
  std::string size_of_output(const std::string& out) const {
    static const std::map<std::string, std::string> kSizes = {{"xi", "kTransversal"},
                                                              {"eta", "kTangential"},
                                                              {"D", "kDecouplingRows * kInputs"},
                                                              {"b", "kDecouplingRows"},
                                                              {"u", "kInputs"}};
    return kSizes.at(out);
  }

  // For a waypoint path: y = h(q) projected onto the spline from s (project_output), into
  // the local `path` whose fields the block's code reads.
  std::string path_prelude(const std::string& out, int count) const {
    if (!control_.numeric_path) return "";
    return fmt::format(
        "  PathLocal path;\n  {{\n    const Status found = project_output(p, q, s, path);\n"
        "    if (found != Status::ok) {{\n      set_zero({0}, {1});\n      return found;\n"
        "    }}\n  }}\n",
        out, sized(out, count));
  }

  // The entries of a function's output as nodes of its block.
  using NodeBuilder = std::function<std::vector<int>(CodeBlock&)>;

  static NodeBuilder matrix_nodes(const Matrix& m) {
    return [&m](CodeBlock& block) {
      std::vector<int> nodes;
      for (unsigned i = 0; i < m.rows(); ++i) {
        for (unsigned j = 0; j < m.cols(); ++j) nodes.push_back(block.node(m(i, j)));
      }
      return nodes;
    };
  }

  // The Newton–Euler sweeps of a [robot] chain on a block's graph (newton_euler.hpp).
  NewtonEuler sweeps(CodeBlock& block) const {
    return NewtonEuler(block.graph(), model_, [&block](const ex& e) { return block.node(e); });
  }

  // dh/dq by a reverse sweep over each output's graph, row-major.
  NodeBuilder output_jacobian_nodes() const {
    return [this](CodeBlock& block) {
      std::vector<int> nodes;
      for (unsigned i = 0; i < output_count_; ++i) {
        const int h = block.node(control_.output(i, 0));
        const std::vector<int> row = block.timed(
            [&] { return ir::gradient(block.graph(), h, ir::input_range(state_.q, state_.dof)); });
        nodes.insert(nodes.end(), row.begin(), row.end());
      }
      return nodes;
    };
  }

  // A part of (3.8): from the sweeps for a [robot] chain, else the symbolic matrix.
  NodeBuilder dynamics(const Matrix& symbolic, std::vector<int> (NewtonEuler::*part)()) const {
    if (!mechanics_.rigid_body) return matrix_nodes(symbolic);
    return [this, part](CodeBlock& block) {
      NewtonEuler ne = sweeps(block);
      return block.timed([&] { return (ne.*part)(); });
    };
  }

  // M's structure for the emitted solve: a chain's M is taken as dense.
  static Matrix dense_pattern(unsigned n) {
    Matrix m(n, n);
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < n; ++j) m(i, j) = 1;
    }
    return m;
  }

  // The quantity a matrix function computes, when the checker knows it (the sketch it does not).
  static std::optional<Quantity> matrix_quantity(const std::string& function) {
    static const std::map<std::string, Quantity> kQuantities = {
        {"mass_matrix", Quantity::mass},
        {"coriolis_matrix", Quantity::coriolis},
        {"gravity_vector", Quantity::gravity},
        {"dissipation_vector", Quantity::dissipation},
        {"input_matrix", Quantity::input},
        {"output", Quantity::output},
        {"output_jacobian", Quantity::output_jacobian}};
    const auto it = kQuantities.find(function);
    if (it == kQuantities.end()) return std::nullopt;
    return it->second;
  }

  // Shows the checker (EmitOptions::verify) a quantity's lowered nodes before emission goes on.
  void verify(const std::string& function, Quantity quantity, CodeBlock& block,
              const FunctionInputs& inputs, std::vector<int> nodes, int acceleration = -1) const {
    if (!options_.verify) return;
    LoweredQuantity lowered;
    lowered.function = function;
    lowered.quantity = quantity;
    lowered.graph = &block.graph();
    lowered.inputs = &inputs;
    lowered.nodes = std::move(nodes);
    lowered.acceleration = acceleration;
    options_.verify(lowered);
  }

  void add_matrix_function(const std::string& name, const std::string& doc, const std::string& args,
                           const NodeBuilder& build) {
    CodeBlock block(inputs_, options_.use_float, options_.stats);
    const std::vector<int> nodes = build(block);
    for (const int n : nodes) block.add_node(n);
    if (const std::optional<Quantity> quantity = matrix_quantity(name)) {
      verify(name, *quantity, block, inputs_, nodes);
    }
    std::vector<std::string> roots;
    ir::OpCounts counts;
    const std::string out = args.substr(args.rfind('*') + 2);
    const bool with_dq = args.find("dq") != std::string::npos;
    const int count = static_cast<int>(nodes.size());
    std::string body = fmt::format(
        "  if (!all_finite(q, kDof){}) {{\n    set_zero({}, {});\n    return "
        "Status::non_finite_input;\n  }}\n  (void)p;\n",
        with_dq ? " || !all_finite(dq, kDof)" : "", out, sized(out, count));
    body += block.code(roots, counts);
    for (std::size_t k = 0; k < roots.size(); ++k)
      body += fmt::format("  {}[{}] = {};\n", out, k, roots[k]);
    body += finish(out, sized(out, count));
    add_function(name, "Status", args, doc, body, counts);
  }

  // The symbolic pieces a function of the state needs, computed in one block.
  struct Pieces {
    bool mass = false, input = false, rhs_with_u = false, rhs_free = false, grads = false,
         velocity = false;
    unsigned rows = 0;  // number of virtual outputs used (lambda_1.., then pi)
    // A waypoint path: the statement run when the projection fails. y = h(q) is then
    // computed in the block and projected between its parts (CodeBlock::code), so that
    // the trigonometry of q is evaluated once.
    std::string on_projection_failure;
  };

  std::vector<const VirtualOutput*> outputs(unsigned rows) const {
    std::vector<const VirtualOutput*> v;
    for (const auto& l : control_.lambda) v.push_back(&l);
    for (const auto& pi : control_.pi) v.push_back(&pi);
    v.resize(rows);
    return v;
  }

  // Declares arrays M (lower triangle), B (unless it is constant), r (B u - C dq - d - G,
  // or without B u), grad (kDof x rows: column k is grad phi_k, so that one solve with M
  // gives M^-1 grad') and vel (dq' Hess(phi_k) dq).
  // The checker's view of pieces_code's block (EmitOptions::verify). Called after every root
  // exists, so that the nodes built only for the check (M's upper triangle, grad . dq) are
  // never scheduled and the emitted text stays as it was.
  void verify_pieces(const std::string& function, const Pieces& pc, CodeBlock& block,
                     std::vector<int> mass_nodes, const std::vector<int>& rhs_nodes,
                     const std::vector<std::vector<int>>& gradients,
                     const std::vector<int>& velocity_nodes) const {
    if (pc.mass && !mechanics_.rigid_body) {
      for (unsigned i = 0; i < dof_; ++i) {
        for (unsigned j = 0; j < dof_; ++j) mass_nodes.push_back(block.node(mechanics_.mass(i, j)));
      }
    }
    std::vector<int> lie_nodes;
    for (const std::vector<int>& gradient : gradients) {
      std::vector<std::pair<double, int>> terms;
      for (unsigned i = 0; i < dof_; ++i) {
        const int dq = block.graph().input(state_.dq + static_cast<int>(i));
        terms.emplace_back(1.0, block.graph().mul(1.0, {{gradient[i], 1}, {dq, 1}}));
      }
      lie_nodes.push_back(block.graph().linear(0.0, terms));
    }
    if (pc.mass) verify(function, Quantity::mass, block, inputs_, mass_nodes);
    if (!rhs_nodes.empty()) {
      verify(function, pc.rhs_with_u ? Quantity::rhs_with_u : Quantity::rhs_free, block, inputs_,
             rhs_nodes);
    }
    if (!lie_nodes.empty()) verify(function, Quantity::lie_f, block, inputs_, lie_nodes);
    if (!velocity_nodes.empty()) {
      verify(function, Quantity::velocity_term, block, inputs_, velocity_nodes);
    }
  }

  std::string pieces_code(const Pieces& pc, ir::OpCounts& counts, const std::string& function) {
    CodeBlock block(inputs_, options_.use_float, options_.stats);
    std::vector<int> mass_nodes, rhs_nodes, velocity_nodes;
    std::vector<std::vector<int>> gradients;
    std::vector<std::pair<std::string, int>> assignments;
    auto put = [&](const std::string& target, const ex& e) {
      assignments.emplace_back(target, block.add(e));
    };
    auto put_node = [&](const std::string& target, int id) {
      assignments.emplace_back(target, block.add_node(id));
    };
    std::string decl;
    if (pc.mass && mechanics_.rigid_body) {
      decl += fmt::format("  {} M[kDof * kDof];\n", scalar());
      const std::vector<int> m = block.timed([&] { return sweeps(block).mass_matrix(); });
      mass_nodes = m;
      for (unsigned i = 0; i < dof_; ++i) {
        for (unsigned j = 0; j <= i; ++j)
          put_node(fmt::format("M[{}]", i * dof_ + j), m[i * dof_ + j]);
      }
    } else if (pc.mass) {
      decl += fmt::format("  {} M[kDof * kDof];\n", scalar());
      for (unsigned i = 0; i < dof_; ++i) {
        for (unsigned j = 0; j <= i; ++j) {
          if (i == j || !mechanics_.mass(i, j).is_zero())
            put(fmt::format("M[{}]", i * dof_ + j), mechanics_.mass(i, j));
        }
      }
    }
    if (pc.input && !input_is_constant()) {
      decl += fmt::format("  {} B[kDof * kInputs];\n", scalar());
      for (unsigned i = 0; i < dof_; ++i) {
        for (unsigned j = 0; j < input_count_; ++j)
          put(fmt::format("B[{}]", i * input_count_ + j), mechanics_.input(i, j));
      }
    }
    if (pc.rhs_with_u || pc.rhs_free) {
      decl += fmt::format("  {} r[kDof];\n", scalar());
      const std::vector<int> free = free_rhs(block, differentiate_rhs());
      for (unsigned i = 0; i < dof_; ++i) {
        int r = free[i];
        if (pc.rhs_with_u) {
          ex forces = 0;
          for (unsigned j = 0; j < input_count_; ++j)
            forces += mechanics_.input(i, j) * model_.u[j];
          const int f = block.node(forces);
          r = block.graph().linear(0.0, {{1.0, r}, {1.0, f}});
        }
        rhs_nodes.push_back(r);
        put_node(fmt::format("r[{}]", i), r);
      }
    }
    const auto outs = outputs(pc.rows);
    if (pc.grads) decl += fmt::format("  {} grad[{}];\n", scalar(), pc.rows * dof_);
    if (pc.velocity) decl += fmt::format("  {} vel[{}];\n", scalar(), pc.rows);
    if (pc.grads || pc.velocity) {
      const bool differentiate = differentiate_outputs();
      for (unsigned k = 0; k < pc.rows; ++k) {
        const OutputDerivatives d = output_pieces(block, *outs[k], differentiate);
        if (pc.grads) {
          for (unsigned i = 0; i < dof_; ++i)
            put_node(fmt::format("grad[{}]", i * pc.rows + k), d.gradient[i]);
        }
        if (pc.velocity) put_node(fmt::format("vel[{}]", k), d.velocity);
        if (pc.grads) gradients.push_back(d.gradient);
        if (pc.velocity) velocity_nodes.push_back(d.velocity);
      }
    }
    if (options_.verify) {
      verify_pieces(function, pc, block, mass_nodes, rhs_nodes, gradients, velocity_nodes);
    }
    std::vector<int> y_roots;
    const bool project = control_.numeric_path && !pc.on_projection_failure.empty();
    for (unsigned i = 0; project && i < control_.output.rows(); ++i)
      y_roots.push_back(block.add(control_.output(i, 0)));
    std::vector<std::string> roots;
    std::string code;
    if (!project) {
      code = block.code(roots, counts);
    } else {
      std::string after;
      code = block.code(
          roots, counts,
          [&](int input) {
            return inputs_.names[static_cast<std::size_t>(input)].rfind("path.", 0) == 0;
          },
          after);
      std::string y;
      for (int r : y_roots) y += (y.empty() ? "" : ", ") + roots[static_cast<std::size_t>(r)];
      code += fmt::format(
          "  const {} y[kOutputs] = {{{}}};\n  PathLocal path;\n  {{\n    const Status found = "
          "project_path(y, s, path);\n    if (found != Status::ok) {}\n  }}\n",
          scalar(), y, pc.on_projection_failure);
      code += after;
    }
    for (const auto& [target, index] : assignments) {
      code += fmt::format("  {} = {};\n", target, roots[static_cast<std::size_t>(index)]);
    }
    return decl + code;
  }

  // -(C dq + dR/d dq + G): by algorithmic differentiation of the Lagrangian (or of
  // 1/2 dq' M dq for equations of motion without C), or from the Christoffel (or given) C,
  // G and damping. `stop` (asked with the entries so far, between entries of the symbolic
  // route) ends it early, with fewer entries.
  std::vector<int> free_rhs(CodeBlock& block, bool differentiate, const Stop& stop = nullptr) {
    if (mechanics_.rigid_body) {
      return block.timed([&] {
        std::vector<int> r = sweeps(block).bias_forces();
        for (int& e : r) e = block.graph().linear(0.0, {{-1.0, e}});
        return r;
      });
    }
    if (differentiate && model_.form == ModelForm::kLagrangian) {
      return block.timed(
          [&] { return lagrangian_rhs(block.graph(), block.lowering(), model_, state_); });
    }
    if (differentiate) {
      return block.timed([&] {
        return equations_rhs(block.graph(), block.lowering(), model_, mechanics_, state_);
      });
    }
    std::vector<int> r;
    for (unsigned i = 0; i < dof_ && !(stop && stop(r)); ++i) {
      ex e = -mechanics_.dissipation(i, 0) - mechanics_.gravity(i, 0);
      for (unsigned j = 0; j < dof_; ++j) e -= mechanics_.coriolis(i, j) * model_.dq[j];
      r.push_back(block.node(e));
    }
    return r;
  }

  // grad phi, Lf phi and dq' Hess(phi) dq of a virtual output: by algorithmic
  // differentiation of phi, or from the symbolic derivatives.
  OutputDerivatives output_pieces(CodeBlock& block, const VirtualOutput& v, bool differentiate) {
    if (control_.numeric_path) {
      return block.timed([&] {
        const auto it = std::find_if(control_.lambda.begin(), control_.lambda.end(),
                                     [&](const VirtualOutput& l) { return &l == &v; });
        return numeric_path_derivatives(
            block.graph(), block.lowering(), control_, state_,
            it == control_.lambda.end() ? kPathPi : static_cast<int>(it - control_.lambda.begin()));
      });
    }
    if (differentiate) {
      return block.timed(
          [&] { return output_derivatives(block.graph(), block.node(v.value), state_); });
    }
    OutputDerivatives d;
    for (unsigned i = 0; i < dof_; ++i) d.gradient.push_back(block.node(v.gradient(i, 0)));
    d.lie_f = block.node(v.lie_f);
    d.velocity = block.node(v.velocity_term);
    return d;
  }

  // Which route is cheaper is decided once per model by building both (with M, which the
  // right-hand side shares much with) and counting operations: differentiation wins by far
  // for chains and arms of four links and more, the symbolic route for smaller ones. The
  // symbolic route is abandoned once its part built so far costs kSymbolicGiveUp times the
  // differentiated route (before sharing, which saves less than that): its N^3 Christoffel
  // terms are what make large models slow to generate.
  bool differentiate_rhs() {
    if (mechanics_.rigid_body) return true;  // the sweeps are all there is (free_rhs)
    if (!differentiate_rhs_) {
      // Given C is kept: the model's equations are the user's.
      differentiate_rhs_ =
          (model_.form == ModelForm::kLagrangian || model_.coriolis.empty()) &&
          cheaper_by_differentiation([&](CodeBlock& b, bool differentiate, const Stop& stop) {
            for (unsigned i = 0; i < dof_; ++i) {
              for (unsigned j = 0; j <= i; ++j) b.add(mechanics_.mass(i, j));
            }
            for (int r : free_rhs(b, differentiate, stop)) b.add_node(r);
          });
    }
    return *differentiate_rhs_;
  }

  bool differentiate_outputs() {
    // A chain's link positions are long products of rotations: their symbolic derivatives
    // swell and GiNaC's run-dependent term order reaches the folded coefficients, where
    // differentiating the one lowered h(q) is both small and the same in every run.
    if (mechanics_.rigid_body) return true;
    if (!differentiate_outputs_) {
      differentiate_outputs_ =
          cheaper_by_differentiation([&](CodeBlock& b, bool differentiate, const Stop&) {
            for (const VirtualOutput* v : outputs(decoupling_rows_)) {
              const OutputDerivatives d = output_pieces(b, *v, differentiate);
              for (int g : d.gradient) b.add_node(g);
              b.add_node(d.velocity);
            }
          });
    }
    return *differentiate_outputs_;
  }

  template <typename Build>
  bool cheaper_by_differentiation(Build&& build) {
    CodeBlock differentiated(inputs_, options_.use_float, options_.stats);
    build(differentiated, true, nullptr);
    const long ops = differentiated.timed([&] { return differentiated.op_counts().total(); });
    CodeBlock symbolic(inputs_, options_.use_float, options_.stats);
    bool gave_up = false;
    build(symbolic, false, [&](const std::vector<int>& partial) {
      return gave_up = symbolic.timed([&] { return symbolic.unshared_ops(partial); }) >
                       kSymbolicGiveUp * ops;
    });
    return gave_up || ops <= symbolic.timed([&] { return symbolic.op_counts().total(); });
  }

  bool input_is_constant() const {
    for (unsigned i = 0; i < dof_; ++i) {
      for (unsigned j = 0; j < input_count_; ++j) {
        if (!GiNaC::is_a<GiNaC::numeric>(mechanics_.input(i, j))) return false;
      }
    }
    return true;
  }

  std::string state_prelude(bool with_u, int out_count, const std::string& out) const {
    std::string s = fmt::format("  if (!all_finite(x, kStates){}) {{\n",
                                with_u ? " || !all_finite(u, kInputs)" : "");
    s += fmt::format("    set_zero({}, {});\n    return Status::non_finite_input;\n  }}\n", out,
                     sized(out, out_count));
    s += "  const Scalar* q = x;\n  const Scalar* dq = x + kDof;\n  (void)p;\n  (void)q;\n  "
         "(void)dq;\n";
    return replace_all(s, "Scalar", scalar());
  }

  static std::string finish(const std::string& out, const std::string& size) {
    return fmt::format(
        "  if (!all_finite({0}, {1})) {{\n    set_zero({0}, {1});\n    return "
        "Status::non_finite_result;\n  }}\n  return Status::ok;\n",
        out, size);
  }

  std::string solve_call(const std::string& rhs, unsigned cols, const std::string& out,
                         int out_count) const {
    return solve_code(
        rhs, cols, fmt::format("return singular_mass_matrix({}, {});", out, sized(out, out_count)));
  }

  std::string solve_code(const std::string& rhs, unsigned cols,
                         const std::string& on_failure) const {
    MassSolve solve;
    solve.mass = &mass_pattern_;
    solve.rhs = rhs;
    solve.cols = cols;
    solve.on_failure = on_failure;
    solve.use_float = options_.use_float;
    return mass_solve_code(solve);
  }

  // A waypoint spline's segments: one per point on a closed path, one fewer on an open one.
  int spline_segments() const {
    const std::size_t n = model_.waypoints->points.size();
    return static_cast<int>(model_.closed ? n : n - 1);
  }

  // A waypoint path: the spline's tables, the projection (templates/spline_path.inc, the
  // text pfgen's own checks compile), project_output for the state functions, and the API's
  // PathState, init_path_state and path_point/path_tangent/path_interval.
  void add_waypoint_path() {
    const WaypointSpline spline(model_.waypoints->points, model_.closed);
    auto table = [&](const std::vector<double>& v) {
      std::string t;
      for (std::size_t i = 0; i < v.size(); ++i)
        t += (i % 4 == 0 ? "\n    " : " ") + lit(v[i]) + ",";
      return t;
    };
    const bool f = options_.use_float;
    const int p = spline.dimension();
    // p = 3: the frame's normal and its derivative at every knot (spline_frame).
    std::string frame_table;
    if (p == 3) {
      frame_table = fmt::format(
          "// The frame's first normal u and du/dtheta at every knot (SplineTable::frame).\n"
          "constexpr Scalar kPathFrame[({} + 1) * 6] = {{{}}};\n",
          spline.segments(), table(spline.frame()));
    }
    path_definitions_ = fmt::format(
        "namespace {{\n\n"
        "// The spline through the model's {0} waypoints ({1}), in the chord length.\n"
        "constexpr Scalar kPathKnots[{2} + 1] = {{{3}}};\n"
        "constexpr Scalar kPathCoefficients[{2} * kOutputs * 4] = {{{4}}};\n{10}\n"
        "{5}\n"
        "// The radius of the tube of unique projection (SplineTable::tube_radius).\n"
        "constexpr SplineTable kSpline = {{{2}, kOutputs, {6}, kPathKnots, kPathCoefficients, "
        "{11}, {9}}};\n"
        "// Newton steps from a PathState (each at most one segment long), their tolerance\n"
        "// relative to 1 + the length, and the smallest 1 - curvature * lambda accepted.\n"
        "constexpr int kPathIterations = 16;\n"
        "constexpr Scalar kPathTolerance = {7};\n"
        "constexpr Scalar kPathTube = {8};\n\n"
        "Status path_status(PathResult r) {{\n"
        "  switch (r) {{\n"
        "    case PathResult::ok:\n      return Status::ok;\n"
        "    case PathResult::non_finite:\n      return Status::non_finite_input;\n"
        "    case PathResult::not_converged:\n      return Status::path_not_converged;\n"
        "    case PathResult::outside_tube:\n      return Status::outside_path_tube;\n"
        "    case PathResult::beyond_end:\n      return Status::beyond_path_end;\n"
        "  }}\n  return Status::path_not_converged;\n}}\n\n"
        "// y projected onto the spline by Halley's method from s.theta; s is updated only on\n"
        "// success.\n"
        "Status project_path(const Scalar* y, PathState& s, PathLocal& path) {{\n"
        "  if (!all_finite(y, kOutputs)) return Status::non_finite_result;\n"
        "  if (!std::isfinite(s.theta)) return Status::non_finite_input;\n"
        "  Scalar theta = spline_reduce(kSpline, s.theta);\n"
        "  int segment = s.segment;\n"
        "  Scalar d[12];\n"
        "  PathResult r = spline_newton<kOutputs>(kSpline, y, theta, segment, kPathIterations,\n"
        "                                         kPathTolerance, d);\n"
        "  if (r == PathResult::ok)\n"
        "    r = spline_local<kOutputs>(kSpline, y, theta, segment, d, kPathTube, path);\n"
        "  if (r != PathResult::ok) return path_status(r);\n"
        "  s.theta = theta;\n  s.segment = segment;\n"
        "  return Status::ok;\n}}\n\n"
        "// The same for y = h(q).\n"
        "Status project_output(const Params& p, const Scalar* q, PathState& s, PathLocal& path) "
        "{{\n"
        "  Scalar y[kOutputs];\n"
        "  const Status status = output(p, q, y);\n"
        "  if (status != Status::ok) return status;\n"
        "  return project_path(y, s, path);\n}}\n\n"
        "// The PathState of the output at x, by a global search (the overloads without one).\n"
        "Status path_state_of(const Params& p, const Scalar* x, PathState& s) {{\n"
        "  if (!all_finite(x, kStates)) return Status::non_finite_input;\n"
        "  Scalar y[kOutputs];\n"
        "  const Status status = output(p, x, y);\n"
        "  if (status != Status::ok) return status;\n"
        "  return init_path_state(p, y, s);\n}}\n\n"
        "}}  // namespace\n\n",
        model_.waypoints->points.size(), model_.closed ? "closed, periodic" : "open, natural ends",
        spline.segments(), table(spline.knots()), table(spline.coefficients()),
        templates::kSplinePath, model_.closed ? "true" : "false", lit(f ? 1e-6 : 1e-13), lit(1e-3),
        lit(spline.tube_radius()), frame_table, p == 3 ? "kPathFrame" : "nullptr");
    path_types_ =
        "// A waypoint path's projection state (docs/paths.md): the parameter of the closest\n"
        "// point found last, where the next projection starts, and its segment. One per\n"
        "// controlled system, owned by the caller; init_path_state fills it.\n"
        "struct PathState {\n  Scalar theta;\n  int segment;\n};\n\n";
    path_types_ = sig(path_types_);
    add_function(
        "init_path_state", "Status", "const Params& p, const Scalar* y, PathState& s",
        "s for the output y (kOutputs): the closest point of the whole path (a global "
        "search, O(segments)); not ok (s zero) where y has no smooth projection",
        "  (void)p;\n  s = PathState{Scalar(0), 0};\n  if (!all_finite(y, kOutputs)) "
        "return Status::non_finite_input;\n  Scalar theta = Scalar(0);\n  PathResult r "
        "= spline_closest<kOutputs>(kSpline, y, theta, kPathTolerance);\n  PathLocal "
        "local;\n  if (r == PathResult::ok) r = spline_local<kOutputs>(kSpline, y, "
        "theta, kPathTube, local);\n  if (r != PathResult::ok) return path_status(r);\n  s.theta = "
        "theta;\n  s.segment = spline_segment(kSpline, theta);\n  return "
        "Status::ok;\n",
        ir::OpCounts{});
    auto curve_function = [&](const std::string& name, const std::string& doc, int order) {
      add_function(name, "bool", "const Params& p, Scalar theta, Scalar* y",
                   doc +
                       " on the spline, theta wrapped (closed) or clamped (open) into "
                       "[0, length]; false (and zeros) for a theta that is not finite",
                   fmt::format("  (void)p;\n  if (!std::isfinite(theta)) {{\n    set_zero(y, "
                               "kOutputs);\n    return false;\n  }}\n  const Scalar t = "
                               "spline_reduce(kSpline, theta);\n  Scalar d[12];\n  "
                               "spline_derivatives<kOutputs>(kSpline, spline_segment(kSpline, "
                               "t), t, d);\n  for (int i = 0; i < kOutputs; ++i) y[i] = "
                               "d[{0} + i];\n  return true;\n",
                               3 * order),
                   ir::OpCounts{});
    };
    curve_function("path_point", "y = sigma(theta) (kOutputs)", 0);
    curve_function("path_tangent", "d sigma / d theta (kOutputs)", 1);
    add_function("path_interval", "bool", "const Params& p, Scalar* interval",
                 "[begin, end] of the curve parameter (2): [0, the spline's length]",
                 "  (void)p;\n  interval[0] = Scalar(0);\n  interval[1] = "
                 "spline_length(kSpline);\n  return true;\n",
                 ir::OpCounts{});
  }

  // One of the curve's functions (path_point, path_tangent, path_interval) from `exprs`
  // over the inputs `in`. Like every emitted function, never NaN: a theta that is not finite,
  // no curve, or a result that is not finite (a parameter 0 or NaN, theta = 1e308) gives
  // zeros and false (true = ok).
  void add_curve_function(const FunctionInputs& in, const std::string& name, const std::string& doc,
                          const std::vector<ex>& exprs, const std::string& args,
                          const std::string& out, unsigned count) {
    CodeBlock block(in, options_.use_float, options_.stats);
    for (const ex& e : exprs) block.add(e);
    std::vector<std::string> roots;
    ir::OpCounts counts;
    const std::string size = sized(out, static_cast<int>(count));
    const bool has_theta = args.find("theta") != std::string::npos;
    std::string body = has_theta ? "  (void)p;\n  (void)theta;\n" : "  (void)p;\n";
    if (exprs.empty()) {
      body += fmt::format("  set_zero({}, {});\n  return false;\n", out, size);
    } else {
      if (has_theta) {
        body += fmt::format(
            "  if ({}) {{\n    set_zero({}, {});\n"
            "    return false;\n  }}\n",
            set_dimension_ == 1 ? "!std::isfinite(theta)" : "!all_finite(theta, kSetDimension)",
            out, size);
      }
      body += block.code(roots, counts);
      for (std::size_t k = 0; k < roots.size(); ++k)
        body += fmt::format("  {}[{}] = {};\n", out, k, roots[k]);
      body += fmt::format(
          "  if (!all_finite({0}, {1})) {{\n    set_zero({0}, {1});\n"
          "    return false;\n  }}\n  return true;\n",
          out, size);
    }
    add_function(name, "bool", args, doc, body, counts);
  }

  // sigma(theta), its derivative and the interval, so that firmware and the runtime can
  // place states on the path without the generator. A set of dimension c > 1
  // (docs/sets.md): sigma of the c parameters theta[0..c), its Jacobian (column k:
  // d sigma / d theta_k) and the parameters' box.
  void add_path() {
    if (control_.numeric_path) {
      add_waypoint_path();
      return;
    }
    FunctionInputs in = parameter_inputs(model_);
    std::vector<ex> point, tangent, interval;
    if (set_dimension_ == 1) {
      in.add(model_.theta, "theta");
      for (const auto& c : model_.curve) {
        point.push_back(c.value);
        tangent.push_back(derivative(c.value, model_.theta));
      }
      if (model_.has_curve()) interval = {model_.interval_begin->value, model_.interval_end->value};
      const std::string theta_args = "const Params& p, Scalar theta, Scalar* ";
      add_curve_function(in, "path_point",
                         "y = sigma(theta) on the path (kOutputs); false (and zeros) without a "
                         "curve or a finite result",
                         point, theta_args + "y", "y", output_count_);
      add_curve_function(in, "path_tangent",
                         "d sigma / d theta (kOutputs); false (and zeros) without a curve or a "
                         "finite result",
                         tangent, theta_args + "dy", "dy", output_count_);
      add_curve_function(in, "path_interval",
                         "[begin, end] of the curve parameter (2); false (and zeros) without a "
                         "curve or a finite result",
                         interval, "const Params& p, Scalar* interval", "interval", 2);
      return;
    }
    for (unsigned k = 0; k < set_dimension_; ++k)
      in.add(model_.set_parameters[k].symbol, fmt::format("theta[{}]", k));
    for (const auto& c : model_.curve) {
      point.push_back(c.value);
      for (const auto& sp : model_.set_parameters)
        tangent.push_back(derivative(c.value, sp.symbol));
    }
    for (const auto& sp : model_.set_parameters) {
      if (!model_.has_curve()) break;
      interval.push_back(sp.begin->value);
      interval.push_back(sp.end->value);
    }
    const std::string theta_args = "const Params& p, const Scalar* theta, Scalar* ";
    add_curve_function(in, "path_point",
                       "y = sigma(theta) on the set (kOutputs), theta: kSetDimension parameters; "
                       "false (and zeros) without a curve or a finite result",
                       point, theta_args + "y", "y", output_count_);
    add_curve_function(in, "path_tangent",
                       "d sigma / d theta (kOutputs x kSetDimension, column k the derivative in "
                       "theta[k]); false (and zeros) without a curve or a finite result",
                       tangent, theta_args + "dy", "dy", output_count_ * set_dimension_);
    add_curve_function(in, "path_interval",
                       "[begin, end] of each parameter (2 * kSetDimension: begin_1, end_1, ...); "
                       "false (and zeros) without a curve or a finite result",
                       interval, "const Params& p, Scalar* interval", "interval",
                       2 * set_dimension_);
  }

  void add_dynamics() {
    Pieces pc;
    pc.mass = true;
    pc.rhs_with_u = true;
    ir::OpCounts counts;
    std::string body = state_prelude(true, static_cast<int>(2 * dof_), "xdot");
    body += pieces_code(pc, counts, "dynamics");
    body += solve_call("r", 1, "xdot", static_cast<int>(2 * dof_));
    body +=
        "  for (int i = 0; i < kDof; ++i) {\n    xdot[i] = dq[i];\n    xdot[kDof + i] = r[i];\n  "
        "}\n";
    body += finish("xdot", sized("xdot", static_cast<int>(2 * dof_)));
    add_function("dynamics", "Status",
                 "const Params& p, const Scalar* x, const Scalar* u, Scalar* xdot",
                 "xdot = f(x) + g(x) u (3.10): (dq, M^-1 (B u - C dq - dR/ddq - G)), solved with "
                 "M numerically",
                 body, counts);
  }

  // bias_forces h = C dq + dR/ddq + G and inverse_dynamics tau = M ddq + h: the right-hand
  // side's own sweeps (free_rhs), and M ddq as a Hessian-vector product of K, so that
  // neither forms the Christoffel matrix or M.
  void add_inverse_dynamics() {
    const std::string prelude =
        "  if (!all_finite(q, kDof) || !all_finite(dq, kDof){0}) {{\n    set_zero({1}, kDof);\n"
        "    return Status::non_finite_input;\n  }}\n  (void)p;\n";
    for (const bool with_acceleration : {false, true}) {
      FunctionInputs inputs = inputs_;
      const int acceleration = static_cast<int>(inputs.names.size());
      for (unsigned i = 0; i < dof_; ++i)
        inputs.add(GiNaC::realsymbol(fmt::format("ddq{}", i)), fmt::format("ddq[{}]", i));
      CodeBlock block(inputs, options_.use_float, options_.stats);
      const std::string out = with_acceleration ? "tau" : "h";
      const std::vector<int> forces = generalized_forces(block, with_acceleration, acceleration);
      for (const int n : forces) block.add_node(n);
      verify(with_acceleration ? "inverse_dynamics" : "bias_forces",
             with_acceleration ? Quantity::inverse_dynamics : Quantity::bias_forces, block, inputs,
             forces, acceleration);
      std::vector<std::string> roots;
      ir::OpCounts counts;
      std::string body =
          fmt::format(prelude, with_acceleration ? " || !all_finite(ddq, kDof)" : "", out);
      body += block.code(roots, counts);
      for (std::size_t k = 0; k < roots.size(); ++k)
        body += fmt::format("  {}[{}] = {};\n", out, k, roots[k]);
      body += finish(out, sized(out, static_cast<int>(dof_)));
      const std::string q_args = "const Params& p, const Scalar* q, const Scalar* dq, ";
      if (with_acceleration) {
        add_function("inverse_dynamics", "Status", q_args + "const Scalar* ddq, Scalar* tau",
                     "tau = M(q) ddq + C(q, dq) dq + dR/ddq + G(q) (kDof): the generalized forces "
                     "that give the acceleration ddq",
                     body, counts);
      } else {
        add_function("bias_forces", "Status", q_args + "Scalar* h",
                     "h = C(q, dq) dq + dR/ddq + G(q) (kDof): everything of the equations of "
                     "motion but the inertial term M ddq",
                     body, counts);
      }
    }
  }

  // tau = M ddq + h, or h alone: from the sweeps of a [robot] chain (which give both in one
  // pass), else h = -free_rhs and M ddq as a Hessian-vector product of K. The accelerations
  // are the block's inputs from `acceleration` on.
  std::vector<int> generalized_forces(CodeBlock& block, bool with_acceleration, int acceleration) {
    if (mechanics_.rigid_body) {
      return block.timed([&] {
        NewtonEuler ne = sweeps(block);
        if (!with_acceleration) return ne.bias_forces();
        std::vector<int> a;
        for (unsigned i = 0; i < dof_; ++i)
          a.push_back(block.graph().input(acceleration + static_cast<int>(i)));
        return ne.inverse_dynamics(a);
      });
    }
    const std::vector<int> free = free_rhs(block, differentiate_rhs());
    std::vector<int> inertial;
    if (with_acceleration) {
      inertial = block.timed([&] {
        const ex kinetic = model_.form == ModelForm::kLagrangian
                               ? model_.kinetic.value
                               : kinetic_energy(mechanics_.mass, model_.dq);
        return inertial_forces(block.graph(), block.lowering().lower(kinetic), state_,
                               acceleration);
      });
    }
    std::vector<int> forces;
    for (unsigned i = 0; i < dof_; ++i) {
      std::vector<std::pair<double, int>> terms = {{-1.0, free[i]}};
      if (with_acceleration) terms.emplace_back(1.0, inertial[i]);
      forces.push_back(block.graph().linear(0.0, terms));
    }
    return forces;
  }

  void add_coordinates() {
    auto coordinates = [&](const std::string& name, const std::string& doc,
                           const std::vector<const VirtualOutput*>& outs, const std::string& out) {
      CodeBlock block(inputs_, options_.use_float, options_.stats);
      for (const auto* v : outs) {
        const int value = block.node(v->value);
        block.add_node(value);
        if (control_.numeric_path) {
          block.add_node(output_pieces(block, *v, true).lie_f);
        } else if (control_.symbolic_derivatives) {
          block.add(v->lie_f);
        } else {
          block.add_node(
              block.timed([&] { return output_derivatives(block.graph(), value, state_); }).lie_f);
        }
      }
      std::vector<std::string> roots;
      ir::OpCounts counts;
      const int count = static_cast<int>(2 * outs.size());
      std::string body = state_prelude(false, count, out) + path_prelude(out, count);
      body += block.code(roots, counts);
      for (std::size_t k = 0; k < roots.size(); ++k)
        body += fmt::format("  {}[{}] = {};\n", out, k, roots[k]);
      body += finish(out, sized(out, count));
      add_state_function(name, "const Scalar* x, Scalar* " + out, doc, body, counts);
    };
    std::vector<const VirtualOutput*> lambdas;
    for (const auto& l : control_.lambda) lambdas.push_back(&l);
    coordinates("transversal_coordinates",
                set_dimension_ == 1
                    ? "xi = (lambda_1, Lf lambda_1, ..., lambda_{p-1}, Lf lambda_{p-1}) "
                      "(kTransversal), lambda = s(h(q))"
                    : "xi = (lambda_1, Lf lambda_1, ..., lambda_{p-c}, Lf lambda_{p-c}) "
                      "(kTransversal), lambda = s(h(q))",
                lambdas, "xi");
    // Always emitted so that code can be written for any model; without a projection
    // kTangential is 0 and nothing is written.
    std::vector<const VirtualOutput*> pis;
    for (const auto& pi : control_.pi) pis.push_back(&pi);
    coordinates("tangential_coordinates",
                control_.pi.empty()
                    ? "eta: the model has no projection (kTangential = 0), nothing is written"
                : set_dimension_ == 1
                    ? "eta = (pi, Lf pi) (kTangential), pi = varpi(h(q))"
                    : "eta = (pi_1, Lf pi_1, ..., pi_c, Lf pi_c) (kTangential), pi = varpi(h(q))",
                pis, "eta");
  }

  // D = Z' B (3.4)/(3.24), where grad holds Z = M^-1 grad' (kDof x rows) after the solve:
  // D[k][j] = sum_i Z[i][k] B[i][j], unrolled over B's structural non-zeros with constant
  // entries folded in.
  std::string decoupling_code(unsigned rows, const std::string& d) const {
    std::string s;
    for (unsigned k = 0; k < rows; ++k) {
      for (unsigned j = 0; j < input_count_; ++j) {
        std::string sum;
        for (unsigned i = 0; i < dof_; ++i) {
          const ex& bij = mechanics_.input(i, j);
          if (bij.is_zero()) continue;
          const std::string z = fmt::format("grad[{}]", i * rows + k);
          std::string term;
          bool negative = false;
          if (GiNaC::is_a<GiNaC::numeric>(bij)) {
            const double c = GiNaC::ex_to<GiNaC::numeric>(bij).to_double();
            negative = c < 0;
            term = std::abs(c) == 1.0 ? z : lit(std::abs(c)) + " * " + z;
          } else {
            term = fmt::format("{} * B[{}]", z, i * input_count_ + j);
          }
          if (sum.empty()) {
            sum = (negative ? "-" : "") + term;
          } else {
            sum += (negative ? " - " : " + ") + term;
          }
        }
        s += fmt::format("  {}[{}] = {};\n", d, k * input_count_ + j, sum.empty() ? lit(0.0) : sum);
      }
    }
    return s;
  }

  // b[k] = vel[k] + sum_i grad[i][k] f[i] with f = M^-1 r (or grad = M^-1 grad' and f = r):
  // the drift terms Lf^2 phi_k.
  std::string drift_code(unsigned rows, const std::string& b) const {
    return replace_all(
        fmt::format("  for (int k = 0; k < {0}; ++k) {{\n    Scalar sum = vel[k];\n    for (int "
                    "i = 0; i < kDof; ++i) sum += grad[i * {0} + k] * r[i];\n    {1}[k] = "
                    "sum;\n  }}\n",
                    rows, b),
        "Scalar", scalar());
  }

  void add_decoupling() {
    Pieces pc;
    pc.mass = pc.input = pc.grads = true;
    pc.rows = decoupling_rows_;
    ir::OpCounts counts;
    const int count = static_cast<int>(decoupling_rows_ * input_count_);
    std::string body = state_prelude(false, count, "D") + path_prelude("D", count);
    body += pieces_code(pc, counts, "decoupling_matrix");
    body += solve_call("grad", decoupling_rows_, "D", count);
    body += decoupling_code(decoupling_rows_, "D");
    body += finish("D", sized("D", count));
    add_state_function(
        "decoupling_matrix", "const Scalar* x, Scalar* D",
        set_dimension_ == 1
            ? "Decoupling matrix (kDecouplingRows x kInputs): rows LgLf lambda_1..p-1, then LgLf pi"
            : "Decoupling matrix (kDecouplingRows x kInputs): rows LgLf lambda_1..p-c, then LgLf "
              "pi_1..c",
        body, counts);
  }

  void add_drift() {
    Pieces pc;
    pc.mass = pc.rhs_free = pc.grads = pc.velocity = true;
    pc.rows = decoupling_rows_;
    ir::OpCounts counts;
    const int count = static_cast<int>(decoupling_rows_);
    std::string body = state_prelude(false, count, "b") + path_prelude("b", count);
    body += pieces_code(pc, counts, "drift_terms");
    body += solve_call("r", 1, "b", count);
    body += drift_code(decoupling_rows_, "b");
    body += finish("b", sized("b", count));
    add_state_function("drift_terms", "const Scalar* x, Scalar* b",
                       set_dimension_ == 1
                           ? "Drift terms (kDecouplingRows): Lf^2 lambda_1..p-1, then Lf^2 pi"
                           : "Drift terms (kDecouplingRows): Lf^2 lambda_1..p-c, then Lf^2 "
                             "pi_1..c",
                       body, counts);
  }

  // Columns of the projector onto ker D that span it near the reference configuration.
  std::vector<int> kernel_columns(unsigned rows) const {
    const unsigned free = input_count_ > rows ? input_count_ - rows : 0;
    std::vector<int> cols;
    if (free == 0) return cols;
    Evaluator ev(model_, mechanics_, control_);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(dof_);
    for (unsigned i = 0; i < model_.seed.size(); ++i) q[i] = model_.seed[i];
    const Evaluation e = ev.evaluate(q, Eigen::VectorXd::Zero(dof_));
    Eigen::MatrixXd d(rows, input_count_);
    for (unsigned k = 0; k < rows; ++k)
      d.row(k) = k < transversal_rows_ ? Eigen::RowVectorXd(e.LgLf_lambda.row(k))
                                       : Eigen::RowVectorXd(e.LgLf_pi.row(k - transversal_rows_));
    Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(input_count_, input_count_);
    if (d.allFinite()) projector -= d.transpose() * (d * d.transpose()).ldlt().solve(d);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(projector);
    for (unsigned c = 0; c < free; ++c) cols.push_back(qr.colsPermutation().indices()[c]);
    std::sort(cols.begin(), cols.end());
    return cols;
  }

  // D and b of the first kFeedbackRows virtual outputs, one internal function that feedback
  // and transversal_feedback both call (the expressions exist once in the firmware's flash).
  // x is finite (the callers check); a singular M is its only failure.
  void add_feedback_terms() {
    const unsigned rows = feedback_rows_;
    Pieces pc;
    pc.mass = pc.input = pc.rhs_free = pc.grads = pc.velocity = true;
    pc.rows = rows;
    std::string body = replace_all(
        "  const Scalar* q = x;\n  const Scalar* dq = x + kDof;\n  (void)p;\n  (void)x;\n  "
        "(void)q;\n  (void)dq;\n",
        "Scalar", scalar());
    pc.on_projection_failure = "return found;";
    body += pieces_code(pc, feedback_counts_, "feedback_terms");
    // LgLf phi_k = grad_k' M^-1 B and the M^-1 r part of Lf^2 phi_k both come from
    // Z = M^-1 grad' (M is symmetric): one solve with `rows` right-hand sides.
    body += solve_code("grad", rows, "return Status::singular_mass_matrix;");
    body += decoupling_code(rows, "D");
    body += drift_code(rows, "b");
    body += "  return Status::ok;\n";
    internal_definitions_ += fmt::format(
        "// D (kFeedbackRows x kInputs) and b (kFeedbackRows) for feedback and "
        "transversal_feedback.\n"
        "static Status feedback_terms(const Params& p, {2}const {0}* x, {0}* D, {0}* b) noexcept "
        "{{\n{1}}}\n\n",
        scalar(), without_unused(body), control_.numeric_path ? "PathState& s, " : "");
  }

  void add_feedback(const std::string& name, unsigned rows, const std::string& doc) {
    std::string body = fmt::format(
        "  if (!all_finite(x, kStates) || !all_finite(v, kInputs)) {{\n    set_zero(u, kInputs);\n "
        "   return Status::non_finite_input;\n  }}\n");
    body += fmt::format("  {0} D[kFeedbackRows * kInputs];\n  {0} b[kFeedbackRows];\n", scalar());
    body += fmt::format("  Status status = feedback_terms(p, {}x, D, b);\n",
                        control_.numeric_path ? "s, " : "");
    const std::vector<int> cols = kernel_columns(rows);
    std::string list;
    for (std::size_t i = 0; i < cols.size(); ++i) list += (i ? ", " : "") + std::to_string(cols[i]);
    // The first `rows` rows of D and b (row-major: they come first).
    if (cols.empty()) {
      body += fmt::format(
          "  if (status == Status::ok) status = linearizing_input<{}>(D, b, v, u, nullptr);\n",
          rows);
    } else {
      body += fmt::format("  static constexpr int kKernelColumns[] = {{{}}};\n", list);
      body += fmt::format(
          "  if (status == Status::ok) status = linearizing_input<{}>(D, b, v, u, "
          "kKernelColumns);\n",
          rows);
    }
    body += "  if (status != Status::ok) {\n    set_zero(u, kInputs);\n    return status;\n  }\n";
    body += finish("u", sized("u", static_cast<int>(input_count_)));
    add_state_function(
        name, "const Scalar* x, const Scalar* v, Scalar* u",
        doc + (cols.empty() ? "" : fmt::format(" (kernel: projector columns {})", list)), body,
        feedback_counts_);
  }

  std::string banner() const {
    std::string b = fmt::format(
        "// Generated by pfgen {} from {} (content hash fnv1a64:{}) -- DO NOT EDIT.\n"
        "// Model: {}{}\n"
        "// Scalar type: {}. Regenerate with: pfgen generate {} -o DIR{}\n"
        "// SPDX-License-Identifier: MIT (code emitted by pfgen may be used without restriction)\n"
        "// Operation counts of each function's expressions after common-subexpression\n"
        "// elimination (the numeric solves with M and D D' come on top):\n",
        options_.generator_version, model_.file, model_.content_hash, model_.name,
        model_.description.empty() ? "" : " -- " + one_line(model_.description), scalar(),
        shell_word(model_.file), options_.use_float ? " --scalar float" : "");
    for (const auto& f : functions_)
      b += fmt::format("//   {:<24} {}\n", f.name, counts_text(f.counts));
    return b;
  }

  GeneratedFiles files() const {
    std::string fields, from_array, to_array, names, declarations, definitions;
    std::size_t count = 0;  // independent parameters: the fields of Params
    for (const auto& prm : model_.parameters) {
      if (prm.is_derived()) continue;
      fields += fmt::format("  {} {} = {};\n", scalar(), prm.name, lit(prm.value));
      from_array += fmt::format("  p.{} = values[{}];\n", prm.name, count);
      to_array += fmt::format("  values[{}] = p.{};\n", count, prm.name);
      names += fmt::format("{}\"{}\"", count ? ", " : "", prm.name);
      ++count;
    }
    if (count == 0) {
      from_array = "  (void)values;\n";
      to_array = "  (void)p;\n  (void)values;\n";
      names = "nullptr";
    }
    for (const auto* list : {&functions_, &overloads_}) {
      for (const auto& f : *list) {
        declarations += f.declaration + "\n";
        definitions += f.definition + "\n";
      }
    }
    declarations = path_types_ + declarations;
    definitions = path_definitions_ + internal_definitions_ + definitions;
    const TemplateValues values = {
        {"BANNER", banner()},
        {"CONSTANTS", constants()},
        {"NAMESPACE", model_.name},
        {"NAME", model_.name},
        {"SCALAR", scalar()},
        {"DOF", std::to_string(dof_)},
        {"INPUTS", std::to_string(input_count_)},
        {"OUTPUTS", std::to_string(output_count_)},
        {"STATES", std::to_string(2 * dof_)},
        {"TRANSVERSAL", std::to_string(2 * transversal_rows_)},
        {"TANGENTIAL", std::to_string(2 * tangential_rows_)},
        {"DECOUPLING_ROWS", std::to_string(decoupling_rows_)},
        {"FEEDBACK_ROWS", std::to_string(feedback_rows_)},
        {"PARAMETER_COUNT", std::to_string(count)},
        {"HAS_CURVE", model_.has_curve() ? "true" : "false"},
        {"PATH_CLOSED", model_.closed ? "true" : "false"},
        {"PARAMETER_ARRAY", std::to_string(std::max<std::size_t>(1, count))},
        // The templates put each of these on its own line.
        {"PARAMS_FIELDS", without_final_newline(fields)},
        {"PARAMS_FROM_ARRAY", without_final_newline(from_array)},
        {"PARAMS_TO_ARRAY", without_final_newline(to_array)},
        {"PARAMETER_NAMES", names},
        {"DECLARATIONS", declarations},
        {"DEFINITIONS", definitions},
        {"PIVOT_TOLERANCE", lit(options_.use_float ? 1e-6 : 1e-12)},
        {"RANK_TOLERANCE", lit(options_.use_float ? 1e-6 : 1e-13)},
    };
    auto fill = [&](const std::string& t) { return fill_template(t, values); };
    return GeneratedFiles{fill(templates::kHeader), fill(templates::kSource), self_test()};
  }

  // NAME_test.cpp: the checks of templates/controller_test.cpp.in with the runner of the
  // chosen variant (the part of the runner template after its "runner" line).
  std::string self_test() const {
    if (options_.tests == SelfTest::none) return "";
    const bool gtest = options_.tests == SelfTest::gtest;
    const std::string runner = gtest ? templates::kRunnerGtest : templates::kRunnerPlain;
    const std::string split = "// ---- runner ----\n";
    const std::size_t at = runner.find(split);
    const std::string prelude = runner.substr(runner.find('\n') + 1, at - runner.find('\n') - 1);
    std::string seed;
    for (unsigned i = 0; i < dof_; ++i) {
      seed += (i ? ", " : "") + format_literal(model_.seed.empty() ? 0.0 : model_.seed[i], false);
    }
    // The configuration check's inverse kinematics starts the path from (the seed if none).
    const Evaluator evaluator(model_, mechanics_, control_);
    const std::optional<PathStart> path_start = find_path_start(model_, evaluator);
    std::string start;
    for (unsigned i = 0; i < dof_; ++i) {
      const double v = path_start ? path_start->q[i] : (model_.seed.empty() ? 0.0 : model_.seed[i]);
      start += (i ? ", " : "") + format_literal(v, false);
    }
    const std::string flags = "-std=c++17 -O2 -Wall -Wextra -Wpedantic -Werror";
    TemplateValues values = {
        {"INCLUDES", gtest ? "#include <gtest/gtest.h>\n\n" : ""},
        {"GTEST_NOTE", gtest ? " and GoogleTest (link gtest_main)" : ""},
        {"VARIANT", gtest ? "GoogleTest" : "plain"},
        {"BUILD_HINT",
         fmt::format(gtest ? "c++ {0} {1}.cpp {1}_test.cpp -lgtest -lgtest_main -pthread"
                           : "c++ {0} {1}.cpp {1}_test.cpp && ./a.out",
                     flags, model_.name)},
        {"VERSION", options_.generator_version},
        {"MODEL_FILE", model_.file},
        {"HASH", model_.content_hash},
        {"NAME", model_.name},
        {"SCALAR", scalar()},
        {"SEED", seed},
        {"PATH_START", start},
        {"PATH_START_FOUND", path_start ? "true" : "false"},
        {"SET_GEOMETRY", set_geometry(path_start)},
        {"SPREAD", format_literal(seed_spread(model_, evaluator, 0.2), false)},
        {"HAS_SEED", model_.seed.empty() ? "false" : "true"},
        {"SKETCH_AT_SEED", sketch_at_seed()},
        {"CHRISTOFFEL",
         model_.form == ModelForm::kLagrangian || model_.coriolis.empty() ? "true" : "false"},
    };
    // The runner's own placeholders first; then it is a value like any other.
    values["RUNNER_PRELUDE"] = fill_template(prelude, values);
    values["RUNNER"] = fill_template(runner.substr(at + split.size()), values);
    const std::string t = fill_template(templates::kSelfTest, values);
    return t;
  }

  // The header's constants, their comments aligned in one column.
  std::string constants() const {
    std::vector<std::array<std::string, 4>> rows = {
        {"int", "kDof", std::to_string(dof_), "N, generalized coordinates"},
        {"int", "kInputs", std::to_string(input_count_), "m"},
        {"int", "kOutputs", std::to_string(output_count_), "p"},
        {"int", "kStates", std::to_string(2 * dof_), "2N"},
        {"int", "kTransversal", std::to_string(2 * transversal_rows_),
         set_dimension_ == 1 ? "2(p - 1): xi = (lambda_1, Lf lambda_1, ...)"
                             : "2(p - c): xi = (lambda_1, Lf lambda_1, ...)"},
        {"int", "kTangential", std::to_string(2 * tangential_rows_),
         set_dimension_ == 1 ? "2 with a projection: eta = (pi, Lf pi)"
                             : "2c with a projection: eta = (pi_1, Lf pi_1, ...)"},
        {"int", "kDecouplingRows", std::to_string(decoupling_rows_),
         "rows of decoupling_matrix / drift_terms"},
        {"int", "kFeedbackRows", std::to_string(feedback_rows_), "rows that feedback linearizes"},
        {"int", "kParameters", std::to_string(independent_parameter_count()), "fields of Params"},
        {"bool", "kHasCurve", model_.has_curve() ? "true" : "false",
         "the model gives sigma(theta)"},
        {"bool", "kPathClosed", model_.closed && set_dimension_ == 1 ? "true" : "false",
         set_dimension_ == 1 ? "the curve is closed" : "a path's curve is closed (kSetClosed)"},
        {"bool", "kWaypointPath", control_.numeric_path ? "true" : "false",
         "the path is a spline through waypoints (PathState)"},
        {"int", "kPathSegments", std::to_string(model_.has_waypoints() ? spline_segments() : 0),
         "the spline's segments (0: no waypoints)"}};
    if (set_dimension_ > 1) {
      // A set (docs/sets.md): its parameters and which of them are periodic.
      std::string closed;
      for (const auto& sp : model_.set_parameters)
        closed += std::string(closed.empty() ? "" : ", ") + (sp.closed ? "true" : "false");
      rows.push_back({"int", "kSetDimension", std::to_string(set_dimension_),
                      "c: the set's parameters (theta of path_point)"});
      rows.push_back({"bool", "kSetClosed[kSetDimension]", "{" + closed + "}",
                      "whether each parameter is periodic"});
    }
    std::vector<std::string> code;
    std::size_t width = 0;
    for (const auto& r : rows) {
      code.push_back(fmt::format("inline constexpr {} {} = {};", r[0], r[1], r[2]));
      width = std::max(width, code.back().size());
    }
    std::string out;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      out += fmt::format("{:<{}}  // {}\n", code[k], width, rows[k][3]);
    }
    out += fmt::format(
        "// The model file's content hash (with its URDF's): pfsim runs this code for a file "
        "only when\n// they match.\ninline constexpr const char kContentHash[] = \"{}\";\n",
        model_.content_hash);
    out += names_and_units();
    out += sketch_constants();
    out += joint_limits();
    out.pop_back();  // the template ends the line
    return out;
  }

  static Matrix sketch_matrix(const Model& m) {
    if (m.sketch_points.empty()) return Matrix(0, 0);
    Matrix s(static_cast<unsigned>(m.sketch_points.size()),
             static_cast<unsigned>(m.sketch_points[0].size()));
    for (unsigned i = 0; i < s.rows(); ++i) {
      for (unsigned k = 0; k < s.cols(); ++k) s(i, k) = m.sketch_points[i][k].value;
    }
    return s;
  }

  // The sketch's points at the seed (zeros without one) and the default parameters, for the
  // self-test; "0.0" without a sketch.
  std::string sketch_at_seed() const {
    if (sketch_.rows() == 0)
      return format_literal(0.0, false);  // a double table, whatever Scalar is
    // Numerically on the IR (a robot's frames share subtrees that GiNaC's subs would walk
    // once per path through them).
    std::vector<GiNaC::ex> inputs, outputs;
    std::vector<double> values = model_.parameter_values();
    for (const auto& symbol : model_.parameter_symbols()) inputs.push_back(symbol);
    for (std::size_t i = 0; i < model_.dof(); ++i) {
      inputs.push_back(model_.q[i]);
      values.push_back(i < model_.seed.size() ? model_.seed[i] : 0.0);
    }
    for (unsigned i = 0; i < sketch_.rows(); ++i) {
      for (unsigned k = 0; k < sketch_.cols(); ++k) outputs.push_back(sketch_(i, k));
    }
    const std::vector<double> points = NumericFunction(outputs, inputs)(values);
    std::string out;
    for (double v : points) out += (out.empty() ? "" : ", ") + format_literal(v, false);
    return out;
  }

  // The sketch's size and polylines (point indices, -1 after each line).
  std::string sketch_constants() const {
    std::string lines;
    std::size_t count = 0;
    for (const auto& line : model_.sketch_lines) {
      for (int i : line) lines += std::to_string(i) + ", ";
      lines += "-1, ";
      count += line.size() + 1;
    }
    if (count == 0) {
      lines = "-1, ";
      count = 1;
    }
    lines.resize(lines.size() - 2);
    return fmt::format(
        "\n// [sketch]: kSketchPoints points of kSketchDimension coordinates (sketch()), joined by "
        "the\n// polylines of kSketchLines (point indices, each line ended by -1).\n"
        "inline constexpr int kSketchPoints = {};\ninline constexpr int kSketchDimension = {};\n"
        "inline constexpr int kSketchLines[{}] = {{{}}};\n",
        sketch_.rows(), sketch_.cols(), count, lines);
  }

  // The coordinates' and inputs' names and the [units] of the model file, for plots and logs
  // (pfsim labels its axes with them). Names are identifiers and units are checked to hold
  // no quotes or backslashes, so they are string literals as they are.
  std::string names_and_units() const {
    const auto list = [](const std::vector<std::string>& items) {
      std::string out;
      for (const auto& i : items) out += (out.empty() ? "\"" : ", \"") + i + "\"";
      return out;
    };
    std::vector<std::string> q, u;
    for (const auto& s : model_.q) q.push_back(s.get_name());
    for (const auto& s : model_.u) u.push_back(s.get_name());
    const auto& units = model_.units;
    return fmt::format(
        "\n// Names and units ([coordinates], [inputs], [units] of the model file; \"\": none "
        "given).\n"
        "inline constexpr const char* kCoordinateNames[kDof] = {{{}}};\n"
        "inline constexpr const char* kInputNames[kInputs] = {{{}}};\n"
        "inline constexpr const char* kCoordinateUnits[kDof] = {{{}}};\n"
        "inline constexpr const char* kInputUnits[kInputs] = {{{}}};\n"
        "inline constexpr const char* kOutputUnit = \"{}\";      // of y\n"
        "inline constexpr const char* kProjectionUnit = \"{}\";  // of pi\n"
        "inline constexpr const char* kConstraintUnit = \"{}\";  // of lambda = s(y)\n",
        list(q), list(u), list(units.coordinates), list(units.inputs), units.output,
        units.projection, units.constraint);
  }

  // A [robot] model's URDF limits, one entry per coordinate, for the runtime (or firmware) to
  // saturate positions, velocities and efforts with; a joint without a limit has the largest
  // finite Scalar.
  std::string joint_limits() const {
    const double none = options_.use_float ? double(std::numeric_limits<float>::max())
                                           : std::numeric_limits<double>::max();
    // Every model: the inputs' limits (a robot's actuated joints' efforts), for saturation.
    std::string inputs;
    std::size_t actuated = 0;
    for (const ChainJoint& j : model_.robot_joints()) {
      if (!j.actuated) continue;
      inputs += (inputs.empty() ? "" : ", ") + lit(j.effort > 0 ? j.effort : none);
      ++actuated;
    }
    if (actuated != model_.inputs()) {  // inputs that are not one joint's effort each
      inputs.clear();
      for (std::size_t i = 0; i < model_.inputs(); ++i)
        inputs += (inputs.empty() ? "" : ", ") + lit(none);
    }
    const std::string input_limits = fmt::format(
        "\n// |u_i| limits: a URDF's effort limits of the actuated joints (no limit: the largest "
        "finite\n// value).\ninline constexpr {} kInputLimit[kInputs] = {{{}}};\n",
        scalar(), inputs);
    if (model_.robot_joints().empty()) return input_limits;
    std::string lower, upper, velocity, effort;
    for (const ChainJoint& j : model_.robot_joints()) {
      const auto item = [&](std::string& list, double v) {
        list += (list.empty() ? "" : ", ") + lit(v);
      };
      item(lower, j.lower ? *j.lower : -none);
      item(upper, j.upper ? *j.upper : none);
      item(velocity, j.velocity > 0 ? j.velocity : none);
      item(effort, j.effort > 0 ? j.effort : none);
    }
    const auto array = [&](const char* name, const std::string& values, const char* what) {
      return fmt::format("// {}\ninline constexpr {} {}[kDof] = {{{}}};\n", what, scalar(), name,
                         values);
    };
    return "\n// The URDF's joint limits (no limit: the largest finite value).\n" +
           array("kPositionLower", lower, "lower position limits (rad or m)") +
           array("kPositionUpper", upper, "upper position limits (rad or m)") +
           array("kVelocityLimit", velocity, "velocity limits (rad/s or m/s)") +
           array("kEffortLimit", effort, "effort limits (N m or N)") + input_limits;
  }

  std::size_t independent_parameter_count() const {
    return static_cast<std::size_t>(
        std::count_if(model_.parameters.begin(), model_.parameters.end(),
                      [](const Parameter& p) { return !p.is_derived(); }));
  }

  // The curve's [begin, end] at the default parameters, for the self-test ("0.0, 0.0"
  // without a curve).
  // The self-test's view of the curve parameters (templates/controller_test.cpp.in): the
  // start's parameters, the interval at the default parameters, and the path functions
  // called with c parameters on a path as on a set.
  std::string set_geometry(const std::optional<PathStart>& start) const {
    std::string parameters;
    for (unsigned k = 0; k < set_dimension_; ++k) {
      const double v =
          start && start->parameters.size() == set_dimension_ ? start->parameters[k] : 0.0;
      parameters += (k ? ", " : "") + format_literal(v, false);
    }
    std::string s = fmt::format(
        "constexpr int kSetDimension = {};\n"
        "constexpr double kPathStartParameters[kSetDimension] = {{{}}};\n"
        "constexpr double kExpectedInterval[2 * kSetDimension] = {{{}}};\n",
        set_dimension_ == 1 ? "1" : "model::kSetDimension", parameters, interval_at_defaults());
    if (set_dimension_ == 1) {
      return s +
             "bool set_interval(Scalar* interval) { return model::path_interval(kParams, "
             "interval); }\n"
             "bool set_point(const Scalar* theta, Scalar* y) {\n  return "
             "model::path_point(kParams, theta[0], y);\n}\n"
             "bool set_tangent(const Scalar* theta, Scalar* dy) {\n  return "
             "model::path_tangent(kParams, theta[0], dy);\n}\n"
             "bool parameter_closed(int) { return model::kPathClosed; }\n";
    }
    return s +
           "bool set_interval(Scalar* interval) { return model::path_interval(kParams, "
           "interval); }\n"
           "bool set_point(const Scalar* theta, Scalar* y) {\n  return "
           "model::path_point(kParams, theta, y);\n}\n"
           "bool set_tangent(const Scalar* theta, Scalar* dy) {\n  return "
           "model::path_tangent(kParams, theta, dy);\n}\n"
           "bool parameter_closed(int j) { return model::kSetClosed[j]; }\n";
  }

  // The curve parameters' [begin, end] at the default parameters, each pair in turn.
  std::string interval_at_defaults() const {
    if (!model_.has_curve()) {
      std::string zeros;
      for (unsigned k = 0; k < 2 * set_dimension_; ++k) zeros += (k ? ", " : "") + lit(0.0);
      return zeros;
    }
    GiNaC::exmap values;
    for (const auto& prm : model_.parameters) values[prm.symbol] = prm.exact;
    auto at = [&](const LocatedExpr& e) {
      return format_literal(precise_to_double(e.value.subs(values)), options_.use_float);
    };
    if (set_dimension_ == 1) return at(*model_.interval_begin) + ", " + at(*model_.interval_end);
    std::string pairs;
    for (const auto& sp : model_.set_parameters)
      pairs += (pairs.empty() ? "" : ", ") + at(*sp.begin) + ", " + at(*sp.end);
    return pairs;
  }

  const Model& model_;
  const Mechanics& mechanics_;
  const ControlQuantities& control_;
  const EmitOptions& options_;
  FunctionInputs inputs_;
  unsigned dof_, input_count_, output_count_;
  unsigned set_dimension_;     // c (docs/sets.md): 1 for a path
  unsigned transversal_rows_;  // lambda's components, p - c
  unsigned tangential_rows_;   // pi's, c (0 without a projection)
  bool diagonal_;
  Matrix mass_pattern_;  // M's structure for the emitted solve
  Matrix sketch_;        // [sketch] points, one per row (0 x 0 without)
  StateInputs state_;
  std::optional<bool> differentiate_rhs_, differentiate_outputs_;
  unsigned decoupling_rows_ = 0, feedback_rows_ = 0;
  std::vector<Function> functions_;
  std::vector<Function> overloads_;   // a waypoint path's functions without a PathState
  std::string internal_definitions_;  // functions of the .cpp only, before the API's
  std::string path_definitions_;      // a waypoint path's tables and projection, before them
  std::string path_types_;            // PathState, at the top of the header's declarations
  ir::OpCounts feedback_counts_;      // of feedback_terms, which both feedbacks call
};

}  // namespace

GeneratedFiles emit_controller(const Model& model, const Mechanics& mechanics,
                               const ControlQuantities& control, const EmitOptions& options) {
  return Emitter(model, mechanics, control, options).run();
}

std::string write_generated(const GeneratedFiles& files, const std::string& dir,
                            const std::string& name, bool force) {
  const std::filesystem::path target = output_folder(dir);
  refuse_foreign_files(
      target, force,
      [](const std::filesystem::path& file) {
        std::ifstream in(file, std::ios::binary);
        std::string first(22, '\0');
        in.read(first.data(), static_cast<std::streamsize>(first.size()));
        return std::filesystem::is_regular_file(file) && first == "// Generated by pfgen ";
      },
      "which pfgen did not generate");
  NamedTexts texts;
  for (const auto& [file, text] : {std::pair{name + ".hpp", &files.header},
                                   {name + ".cpp", &files.source},
                                   {name + "_test.cpp", &files.test}}) {
    if (!text->empty()) texts.emplace_back(file, *text);
  }
  return replace_folder(target, texts);
}

}  // namespace pfgen
