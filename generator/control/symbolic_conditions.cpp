#include "pfgen/control/symbolic_conditions.hpp"

#include <fmt/format.h>

#include <string>

#include "pfgen/common/child_process.hpp"
#include "pfgen/symbolic/canonical_print.hpp"
#include "pfgen/symbolic/condition_simplify.hpp"
#include "pfgen/symbolic/expression_size.hpp"

namespace pfgen {

using GiNaC::ex;
using GiNaC::matrix;

namespace {

// Expressions larger than this many nodes are not simplified or printed.
constexpr std::size_t kMaxSymbolicSize = 20000;

// g_v = M^-1 B symbolically, or nullopt when that is not attempted.
std::optional<matrix> symbolic_input_field(const Mechanics& mech) {
  if (!mech.has_symbolic_dynamics()) return std::nullopt;  // a [robot] chain's sweeps only
  const unsigned n = mech.mass.rows(), m = mech.input.cols();
  matrix gv(n, m);
  if (is_diagonal(mech.mass)) {
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < m; ++j) gv(i, j) = mech.input(i, j) / mech.mass(i, i);
    }
    return gv;
  }
  // A dense symbolic solve swells beyond small cases (GINAC-NOTES: a 3 x 3 pendulum mass
  // matrix does not invert in 500 s); attempt it only for M with few coupling entries,
  // such as the arrowhead M of a flexible link.
  unsigned coupling = 0;
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < n; ++j) coupling += i != j && !mech.mass(i, j).is_zero();
  }
  if (n > 2 && coupling > 2 * (n - 1)) return std::nullopt;
  matrix vars(n, m);
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < m; ++j) vars(i, j) = GiNaC::symbol(fmt::format("x{}_{}", i, j));
  }
  return mech.mass.solve(vars, mech.input, GiNaC::solve_algo::gauss);
}

// Fills `c` from a determinant: simplified, printed, or a note when too large.
void describe_determinant(const ex& det, SymbolicCondition& c) {
  // Memoized on shared nodes, so the exact count is cheap even for a huge determinant.
  constexpr std::size_t kCountAll = std::numeric_limits<std::size_t>::max() - 1;
  if (const std::size_t size = expression_size(det, kCountAll); size > kMaxSymbolicSize) {
    c.note =
        fmt::format("symbolic form too large to print ({} nodes); checked numerically only", size);
    return;
  }
  const ex simplified = simplify_condition(det);
  if (simplified.is_zero()) {
    c.identically_zero = true;
    c.expression = "0";
    c.note = "the expression is identically zero: the condition fails everywhere";
    return;
  }
  if (const std::size_t size = expression_size(simplified, kCountAll); size > kMaxSymbolicSize) {
    c.note =
        fmt::format("symbolic form too large to print ({} nodes); checked numerically only", size);
    return;
  }
  c.expression = canonical_string(simplified);
}

// kappa spanning ker(ds/dy): kappa_i = det([ds/dy; e_i']), so that (ds/dy) kappa = 0.
matrix kernel_vector(const matrix& s) {
  const unsigned p = s.cols();
  matrix kappa(p, 1);
  for (unsigned i = 0; i < p; ++i) {
    matrix full(p, p);
    for (unsigned r = 0; r + 1 < p; ++r) {
      for (unsigned c = 0; c < p; ++c) full(r, c) = s(r, c);
    }
    for (unsigned c = 0; c < p; ++c) full(p - 1, c) = c == i ? 1 : 0;
    kappa(i, 0) = full.determinant();
  }
  return kappa;
}

void add_condition(std::string& out, const SymbolicCondition& c) {
  append_record(out, c.applies ? "1" : "0");
  append_record(out, c.expression ? "1" + *c.expression : "0");
  append_record(out, c.form);
  append_record(out, c.identically_zero ? "1" : "0");
  append_record(out, c.sufficient_only ? "1" : "0");
  append_record(out, c.note);
}

bool read_condition(const std::string& data, std::size_t& at, SymbolicCondition& c) {
  std::string applies, expression, zero, sufficient;
  if (!read_record(data, at, applies) || !read_record(data, at, expression) ||
      !read_record(data, at, c.form) || !read_record(data, at, zero) ||
      !read_record(data, at, sufficient) || !read_record(data, at, c.note)) {
    return false;
  }
  c.applies = applies == "1";
  if (!expression.empty() && expression[0] == '1') c.expression = expression.substr(1);
  c.identically_zero = zero == "1";
  c.sufficient_only = sufficient == "1";
  return true;
}

}  // namespace

std::pair<SymbolicCondition, SymbolicCondition> symbolic_conditions(
    const Model& model, const Mechanics& mech, const ControlQuantities& control) {
  const std::size_t m = model.inputs(), p = model.outputs();
  SymbolicCondition c315, c326;
  c326.form = m == p ? "det(dh*g_v)" : "det((dh*g_v)*(dh*g_v)')";
  // m >= p: (3.15) is decided through (3.26) (Remark 3.3.1), with or without a symbolic form.
  c315.form = m + 1 == p ? "det([dh*g_v | kappa])" : c326.form;
  c315.sufficient_only = m >= p;
  c315.applies = m + 1 >= p;
  c326.applies = m >= p;
  if (!c315.applies) {
    c315.note = "m < p - 1: the inputs cannot span the directions transverse to the path";
  }
  if (!c326.applies) {
    c326.note = "m < p: dh*g_v cannot have rank p";
  }
  if (!c315.applies && !c326.applies) return {c315, c326};
  const auto gv = symbolic_input_field(mech);
  if (!gv) {
    c315.note = c326.note =
        "M is dense: no symbolic form of g_v = M^-1 B is attempted; checked numerically only";
    return {c315, c326};
  }
  const matrix a = control.output_jacobian.mul(*gv);
  if (c326.applies) {
    describe_determinant(m == p ? a.determinant() : a.mul(a.transpose()).determinant(), c326);
  }
  if (m + 1 == p) {
    GiNaC::exmap y_to_h;
    for (std::size_t i = 0; i < p; ++i) y_to_h[model.y[i]] = model.output[i].value;
    const matrix kappa = kernel_vector(control.constraint_jacobian);
    matrix full(static_cast<unsigned>(p), static_cast<unsigned>(p));
    for (unsigned i = 0; i < p; ++i) {
      for (unsigned j = 0; j < m; ++j) full(i, j) = a(i, j);
      full(i, static_cast<unsigned>(m)) = kappa(i, 0).subs(y_to_h);
    }
    describe_determinant(full.determinant(), c315);
  } else if (c315.applies) {
    // m >= p: where dh*g_v has rank p, (3.15) holds for every path (Remark 3.3.1).
    if (c326.identically_zero) {
      c315.sufficient_only = false;
      c315.note =
          "m >= p but (3.26) fails everywhere, so it decides nothing about (3.15); "
          "checked numerically only";
    } else {
      c315.expression = c326.expression;
      c315.note =
          "m >= p: (3.26) implies (3.15); where it fails, (3.15) is decided along the "
          "path";
      if (!c326.expression) c315.note += "; " + c326.note;
    }
  }
  return {c315, c326};
}

std::string serialize_conditions(const SymbolicCondition& c315, const SymbolicCondition& c326) {
  std::string out;
  add_condition(out, c315);
  add_condition(out, c326);
  return out;
}

bool deserialize_conditions(const std::string& data, SymbolicCondition& c315,
                            SymbolicCondition& c326) {
  std::size_t at = 0;
  return read_condition(data, at, c315) && read_condition(data, at, c326) && at == data.size();
}

}  // namespace pfgen
