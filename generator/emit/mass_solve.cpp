#include "pfgen/emit/mass_solve.hpp"

#include <fmt/format.h>

#include <vector>

#include "pfgen/emit/literals.hpp"
#include "pfgen/mechanics/mechanics.hpp"

namespace pfgen {

std::string mass_solve_code(const MassSolve& solve) {
  const GiNaC::matrix& mass = *solve.mass;
  const unsigned n = mass.rows();
  const std::string s = solve.use_float ? "float" : "double";
  const std::string one = format_literal(1.0, solve.use_float);
  const std::string cols = std::to_string(solve.cols);
  const std::string x = solve.rhs;
  auto pivot = [&](unsigned j, const std::string& value) {
    return fmt::format(
        "    const {0} d{1} = {2};\n    if (!pivot_ok(d{1}, M[{3}])) {4}\n"
        "    const {0} inv{1} = {5} / d{1};\n",
        s, j, value, j * n + j, solve.on_failure, one);
  };
  // Entry (i, c) of the right-hand sides; with one column there is no loop over c.
  const bool one_column = solve.cols == 1;
  const std::string indent = one_column ? "    " : "      ";
  auto entry = [&](unsigned i) {
    return one_column ? fmt::format("{}[{}]", x, i) : fmt::format("{}[{} * {} + c]", x, i, cols);
  };
  const std::string loop =
      one_column ? "" : fmt::format("    for (int c = 0; c < {}; ++c) {{\n", cols);
  const std::string end_loop = one_column ? "" : "    }\n";
  std::string out = fmt::format("  {{  // {0} = M^-1 {0}, by LDL' of M\n", x);
  if (is_diagonal(mass)) {
    for (unsigned i = 0; i < n; ++i) out += pivot(i, fmt::format("M[{}]", i * n + i));
    out += loop;
    for (unsigned i = 0; i < n; ++i) out += fmt::format("{}{} *= inv{};\n", indent, entry(i), i);
    return out + end_loop + "  }\n";
  }
  // Structure of L: non-zero where M is, plus fill-in.
  std::vector<std::vector<bool>> nz(n, std::vector<bool>(n, false));
  for (unsigned i = 0; i < n; ++i) {
    for (unsigned j = 0; j < i; ++j) nz[i][j] = !mass(i, j).is_zero();
  }
  for (unsigned j = 0; j < n; ++j) {
    for (unsigned i = j + 1; i < n; ++i) {
      for (unsigned k = 0; k < j; ++k) nz[i][j] = nz[i][j] || (nz[i][k] && nz[j][k]);
    }
  }
  // Column j: e_ij = M_ij - sum_k e_ik l_jk (= l_ij d_j), d_j = M_jj - sum_k e_jk l_jk,
  // l_ij = e_ij / d_j: one division per pivot.
  for (unsigned j = 0; j < n; ++j) {
    std::string d = fmt::format("M[{}]", j * n + j);
    for (unsigned k = 0; k < j; ++k) {
      if (nz[j][k]) d += fmt::format(" - e{0}_{1} * l{0}_{1}", j, k);
    }
    out += pivot(j, d);
    for (unsigned i = j + 1; i < n; ++i) {
      if (!nz[i][j]) continue;
      std::string e = mass(i, j).is_zero() ? format_literal(0.0, solve.use_float)
                                           : fmt::format("M[{}]", i * n + j);
      for (unsigned k = 0; k < j; ++k) {
        if (nz[i][k] && nz[j][k]) e += fmt::format(" - e{0}_{2} * l{1}_{2}", i, j, k);
      }
      out += fmt::format(
          "    const {0} e{1}_{2} = {3};\n    const {0} l{1}_{2} = e{1}_{2} * inv{2};\n", s, i, j,
          e);
    }
  }
  out += loop;
  for (unsigned i = 0; i < n; ++i) {
    std::string z = entry(i);
    for (unsigned k = 0; k < i; ++k) {
      if (nz[i][k]) z += fmt::format(" - l{}_{} * z{}", i, k, k);
    }
    out += fmt::format("{}const {} z{} = {};\n", indent, s, i, z);
  }
  for (unsigned i = n; i-- > 0;) {
    std::string w = fmt::format("z{} * inv{}", i, i);
    for (unsigned k = i + 1; k < n; ++k) {
      if (nz[k][i]) w += fmt::format(" - l{}_{} * w{}", k, i, k);
    }
    out += fmt::format("{}const {} w{} = {};\n", indent, s, i, w);
  }
  for (unsigned i = 0; i < n; ++i) out += fmt::format("{}{} = w{};\n", indent, entry(i), i);
  return out + end_loop + "  }\n";
}

}  // namespace pfgen
