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

// Largest dense M whose adjugate is formed: its entries are minors of order n - 1, which
// swell quickly beyond (GINAC-NOTES: symbolic inverses explode), and the budget
// (--symbolic-timeout) stops what still grows too far.
constexpr unsigned kMaxAdjugateDof = 3;

// g_v = M^-1 B symbolically as numerator / denominator, or nullopt when not attempted.
struct InputField {
  matrix numerator;
  ex denominator = 1;
};

// adj(M), by cofactors: M^-1 = adj(M) / det(M) without a symbolic division in every entry.
matrix adjugate(const matrix& mass) {
  const unsigned n = mass.rows();
  matrix adj(n, n);
  if (n == 1) {
    adj(0, 0) = 1;
    return adj;
  }
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < n; ++j) {
      matrix minor(n - 1, n - 1);
      for (unsigned r = 0, mr = 0; r < n; ++r) {
        if (r == i) continue;
        for (unsigned c = 0, mc = 0; c < n; ++c) {
          if (c != j) minor(mr, mc++) = mass(r, c);
        }
        ++mr;
      }
      // Cofactor C_ij goes to adj(j, i).
      adj(j, i) = ((i + j) % 2 ? -1 : 1) * minor.determinant();
    }
  }
  return adj;
}

std::optional<InputField> symbolic_input_field(const Mechanics& mech) {
  if (!mech.has_symbolic_dynamics()) return std::nullopt;  // a [robot] chain's sweeps only
  const unsigned n = mech.mass.rows(), m = mech.input.cols();
  InputField gv{matrix(n, m)};
  if (is_diagonal(mech.mass)) {
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < m; ++j) gv.numerator(i, j) = mech.input(i, j) / mech.mass(i, i);
    }
    return gv;
  }
  // M with few coupling entries, such as the arrowhead M of a flexible link: a direct solve.
  unsigned coupling = 0;
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < n; ++j) coupling += i != j && !mech.mass(i, j).is_zero();
  }
  if (n <= 2 || coupling <= 2 * (n - 1)) {
    matrix vars(n, m);
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < m; ++j) vars(i, j) = GiNaC::symbol(fmt::format("x{}_{}", i, j));
    }
    gv.numerator = mech.mass.solve(vars, mech.input, GiNaC::solve_algo::gauss);
    return gv;
  }
  if (n > kMaxAdjugateDof) return std::nullopt;
  // Each piece brought to its smallest form first (sin^2 + cos^2 = 1 shrinks the minors of a
  // chain's M a lot), so that the products stay small.
  const matrix adj = adjugate(mech.mass);
  matrix small_adj(n, n);
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < n; ++j) small_adj(i, j) = simplify_for_display(adj(i, j));
  }
  gv.numerator = small_adj.mul(mech.input);
  gv.denominator = simplify_for_display(mech.mass.determinant());
  return gv;
}

// Fills `c` from a determinant: simplified, printed, or a note when too large.
void describe_determinant(const ex& det, SymbolicCondition& c, bool simplified_already = false) {
  // Memoized on shared nodes, so the exact count is cheap even for a huge determinant.
  constexpr std::size_t kCountAll = std::numeric_limits<std::size_t>::max() - 1;
  if (const std::size_t size = expression_size(det, kCountAll); size > kMaxSymbolicSize) {
    c.note =
        fmt::format("symbolic form too large to print ({} nodes); checked numerically only", size);
    return;
  }
  const ex simplified = simplified_already ? det : simplify_condition(det);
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

// The p x p submatrices of the p x m matrix a, one per choice of p of its columns.
std::vector<matrix> column_subsets(const matrix& a) {
  const unsigned p = a.rows(), m = a.cols();
  std::vector<matrix> out;
  std::vector<unsigned> pick(p);
  for (unsigned i = 0; i < p; ++i) pick[i] = i;
  while (true) {
    matrix sub(p, p);
    for (unsigned r = 0; r < p; ++r) {
      for (unsigned c = 0; c < p; ++c) sub(r, c) = a(r, pick[c]);
    }
    out.push_back(sub);
    // The next p-subset in lexicographic order.
    int k = static_cast<int>(p) - 1;
    while (k >= 0 && pick[static_cast<unsigned>(k)] == m - p + static_cast<unsigned>(k)) --k;
    if (k < 0) return out;
    ++pick[static_cast<unsigned>(k)];
    for (unsigned j = static_cast<unsigned>(k) + 1; j < p; ++j) pick[j] = pick[j - 1] + 1;
  }
}

// det(A A') for A = a / d (p x m, m > p) by the Cauchy–Binet formula: the sum over the
// p-column subsets S of det(A_S)^2, each minor simplified on its own. The expanded product
// A A' of a chain's g_v is far larger (504486 nodes for the three-link arm, against a few
// hundred for this sum).
ex gram_determinant(const matrix& a, const ex& d) {
  ex sum = 0;
  for (const matrix& sub : column_subsets(a)) {
    const ex minor = simplify_condition(sub.determinant() / GiNaC::pow(d, a.rows()));
    if (!minor.is_zero()) sum += GiNaC::pow(minor, 2);
  }
  return sum;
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
  const std::size_t m = model.inputs(), p = model.outputs(), c = model.set_dimension();
  SymbolicCondition c315, c326;
  c326.form = m == p ? "det(dh*g_v)" : "det((dh*g_v)*(dh*g_v)')";
  // m >= p: (3.15) is decided through (3.26) (Remark 3.3.1), with or without a symbolic form.
  c315.form = m + c == p ? (c == 1 ? "det([dh*g_v | kappa])" : "det([dh*g_v | K])") : c326.form;
  c315.sufficient_only = m >= p;
  c315.applies = m + c >= p;
  c326.applies = m >= p;
  if (!c315.applies) {
    c315.note = c == 1 ? "m < p - 1: the inputs cannot span the directions transverse to the path"
                       : "m < p - c: the inputs cannot span the directions transverse to the set";
  }
  if (!c326.applies) {
    c326.note = "m < p: dh*g_v cannot have rank p";
  }
  if (!c315.applies && !c326.applies) return {c315, c326};
  const auto gv = symbolic_input_field(mech);
  if (!gv) {
    c315.note = c326.note = fmt::format(
        "M is dense and has more than {} rows: no symbolic form of g_v = M^-1 B is attempted; "
        "checked numerically only",
        kMaxAdjugateDof);
    return {c315, c326};
  }
  // dh*g_v = a / d with d = det(M) (or 1): a determinant of k columns of it is det(...) / d^k.
  matrix a = control.output_jacobian.mul(gv->numerator);
  // The adjugate's products, each in its smallest form before the minors multiply them.
  if (!gv->denominator.is_equal(1)) {
    for (unsigned i = 0; i < a.rows(); ++i) {
      for (unsigned j = 0; j < a.cols(); ++j) a(i, j) = simplify_for_display(a(i, j));
    }
  }

  const ex& d = gv->denominator;
  if (c326.applies && m == p) describe_determinant(a.determinant() / GiNaC::pow(d, p), c326);
  if (c326.applies && m > p) describe_determinant(gram_determinant(a, d), c326, true);
  if (m + c == p && c > 1) {
    // K, an orthonormal basis of ker(ds/dy), has no canonical symbolic form for c > 1.
    c315.note =
        "a set of dimension c > 1: (3.15) with K, a basis of ker(ds/dy), is checked "
        "numerically only";
  } else if (m + 1 == p) {
    GiNaC::exmap y_to_h;
    for (std::size_t i = 0; i < p; ++i) y_to_h[model.y[i]] = model.output[i].value;
    const matrix kappa = kernel_vector(control.constraint_jacobian);
    matrix full(static_cast<unsigned>(p), static_cast<unsigned>(p));
    for (unsigned i = 0; i < p; ++i) {
      for (unsigned j = 0; j < m; ++j) full(i, j) = a(i, j);
      full(i, static_cast<unsigned>(m)) = d * kappa(i, 0).subs(y_to_h);
    }
    // [a / d | kappa] = [a | d kappa] / d column by column: p columns divided by d.
    describe_determinant(full.determinant() / GiNaC::pow(d, p), c315);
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
