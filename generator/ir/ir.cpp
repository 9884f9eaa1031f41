#include "pfgen/ir/ir.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/model/exact_double.hpp"

namespace pfgen::ir {

using GiNaC::ex;

namespace {

std::uint64_t bits(double v) {
  if (v == 0.0) v = 0.0;  // -0 and +0 are one constant
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  v *= 0x9e3779b97f4a7c15ull;
  v ^= v >> 32;
  h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  return h * 0xff51afd7ed558ccdull;
}

bool is_odd(Op op) {
  return op == Op::kSin || op == Op::kTan || op == Op::kAsin || op == Op::kAtan ||
         op == Op::kSinh || op == Op::kTanh;
}

double apply(Op op, double a, double b = 0.0) {
  switch (op) {
    case Op::kSqrt:
      return std::sqrt(a);
    case Op::kPow:
      return std::pow(a, b);
    case Op::kSin:
      return std::sin(a);
    case Op::kCos:
      return std::cos(a);
    case Op::kTan:
      return std::tan(a);
    case Op::kAsin:
      return std::asin(a);
    case Op::kAcos:
      return std::acos(a);
    case Op::kAtan:
      return std::atan(a);
    case Op::kAtan2:
      return std::atan2(a, b);
    case Op::kSinh:
      return std::sinh(a);
    case Op::kCosh:
      return std::cosh(a);
    case Op::kTanh:
      return std::tanh(a);
    case Op::kExp:
      return std::exp(a);
    case Op::kLog:
      return std::log(a);
    case Op::kAbs:
      return std::abs(a);
    default:
      throw InternalError("apply: not a function");
  }
}

double power(double x, int n) {
  double r = 1.0;
  for (int i = 0; i < std::abs(n); ++i) r *= x;
  return n < 0 ? 1.0 / r : r;
}

// Coefficients are folded in double while building the graph; a product that leaves
// double's normal range throws RangeError (exact_double.hpp) instead of dropping a term as
// 0 or emitting inf. (Evaluation at a state uses plain `power`: there underflow is the
// usual arithmetic of doubles.)
double folded_power(double x, int n) {
  double r = 1.0;
  for (int i = 0; i < std::abs(n); ++i) r = checked_product(r, x);
  return n < 0 ? checked_quotient(1.0, r) : r;
}

}  // namespace

const char* function_name(Op op) {
  switch (op) {
    case Op::kSqrt:
      return "sqrt";
    case Op::kPow:
      return "pow";
    case Op::kSin:
      return "sin";
    case Op::kCos:
      return "cos";
    case Op::kTan:
      return "tan";
    case Op::kAsin:
      return "asin";
    case Op::kAcos:
      return "acos";
    case Op::kAtan:
      return "atan";
    case Op::kAtan2:
      return "atan2";
    case Op::kSinh:
      return "sinh";
    case Op::kCosh:
      return "cosh";
    case Op::kTanh:
      return "tanh";
    case Op::kExp:
      return "exp";
    case Op::kLog:
      return "log";
    case Op::kAbs:
      return "abs";
    default:
      return "?";
  }
}

Graph::Graph() {
  one_ = constant(1.0);
}

int Graph::intern(Node n) {
  std::vector<std::uint64_t> coeff_bits;
  for (double c : n.coeffs) coeff_bits.push_back(bits(c));
  Key key{static_cast<int>(n.op), bits(n.value), n.input, n.args, coeff_bits};
  auto it = table_.find(key);
  if (it != table_.end()) return it->second;
  std::uint64_t h = mix(static_cast<std::uint64_t>(n.op) + 17, bits(n.value));
  h = mix(h, static_cast<std::uint64_t>(n.input + 2));
  for (std::size_t i = 0; i < n.args.size(); ++i) {
    h = mix(h, nodes_[static_cast<std::size_t>(n.args[i])].key);
    if (i < n.coeffs.size()) h = mix(h, bits(n.coeffs[i]));
  }
  n.key = h;
  nodes_.push_back(std::move(n));
  const int id = static_cast<int>(nodes_.size() - 1);
  table_.emplace(std::move(key), id);
  return id;
}

int Graph::constant(double v) {
  Node n;
  n.op = Op::kConst;
  n.value = v;
  return intern(n);
}

int Graph::input(int index) {
  Node n;
  n.op = Op::kInput;
  n.input = index;
  return intern(n);
}

int Graph::add(double c0, std::vector<std::pair<double, int>> terms) {
  return make_sum(c0, std::move(terms), true);
}

int Graph::linear(double c0, std::vector<std::pair<double, int>> terms) {
  return make_sum(c0, std::move(terms), false);
}

namespace {

// Floating-point sums and products depend on their order, and the order in which GiNaC
// hands over the terms changes from run to run, and so does its sign normalization of sums
// inside products ((a - b) c or (b - a) (-c)): folded coefficients are combined in the order
// of their magnitudes (ties: negative first), which no reordering or change of signs alters,
// so that the emitted code is the same in every run.
bool magnitude_less(double a, double b) {
  if (std::abs(a) != std::abs(b)) return std::abs(a) < std::abs(b);
  return a < b;
}

double ordered_sum(std::vector<double>& parts) {
  std::sort(parts.begin(), parts.end(), magnitude_less);
  double s = 0.0;
  for (const double v : parts) s += v;
  return s;
}

double ordered_product(std::vector<double>& factors) {
  std::sort(factors.begin(), factors.end(), magnitude_less);
  double p = 1.0;
  bool negative = false;
  for (const double v : factors) {
    p = checked_product(p, std::abs(v));
    negative = negative != std::signbit(v);
  }
  return negative ? -p : p;
}

// prod (m_i 2^e_i)^n_i, in sorted order, with the binary exponent kept apart from the
// mantissa so that no partial product leaves double's range: a numerator and a denominator
// whose integer coefficients GiNaC made large (6.25e164 from a URDF's rounded pi, cleared of
// its denominators) may overflow on their own while their quotient is an ordinary number.
struct PowerFactor {
  double mantissa;
  long exponent;
  int power;
  bool operator<(const PowerFactor& o) const {  // magnitudes first, as ordered_product
    return std::make_tuple(exponent, std::abs(mantissa), power) <
           std::make_tuple(o.exponent, std::abs(o.mantissa), o.power);
  }
};

std::pair<double, long> product_of_powers(std::vector<PowerFactor>& factors) {
  std::sort(factors.begin(), factors.end());
  double mantissa = 1.0;
  long exponent = 0;
  bool negative = false;
  for (const PowerFactor& f : factors) {
    if (f.mantissa == 0.0) {
      if (f.power > 0) return {0.0, 0};
      return {checked_quotient(1.0, 0.0), 0};
    }
    if (!std::isfinite(f.mantissa))
      return {power(f.mantissa, f.power), 0};  // as before: not folded
    if (std::signbit(f.mantissa) && f.power % 2 != 0) negative = !negative;
    int e = 0;
    const double m = std::frexp(std::abs(f.mantissa), &e);
    for (int i = 0; i < std::abs(f.power); ++i) {
      int renormalized = 0;
      mantissa = std::frexp(f.power > 0 ? mantissa * m : mantissa / m, &renormalized);
      exponent += renormalized + (f.power > 0 ? 1 : -1) * (e + f.exponent);
    }
  }
  return {negative ? -mantissa : mantissa, exponent};
}

}  // namespace

int Graph::make_sum(double c0_in, std::vector<std::pair<double, int>> terms, bool flatten) {
  // Collect equal nodes (and, when flattening, the terms of nested sums).
  std::map<int, std::vector<double>> collected;
  std::vector<double> constant_parts{c0_in};
  std::function<void(double, int)> take = [&](double c, int id) {
    const Node& n = node(id);
    if (n.op == Op::kConst) {
      constant_parts.push_back(checked_product(c, n.value));
    } else if (n.op == Op::kAdd && (flatten || (n.args.size() == 1 && n.value == 0.0))) {
      // c x is always folded: that costs no repeated work.
      constant_parts.push_back(checked_product(c, n.value));
      for (std::size_t i = 0; i < n.args.size(); ++i) {
        take(checked_product(c, n.coeffs[i]), n.args[i]);
      }
    } else {
      collected[id].push_back(c);
    }
  };
  for (const auto& [c, id] : terms) take(c, id);
  const double c0 = ordered_sum(constant_parts);
  std::vector<std::pair<double, int>> kept;
  for (auto& [id, parts] : collected) {
    const double c = ordered_sum(parts);
    if (c != 0.0) kept.emplace_back(c, id);
  }
  if (kept.empty()) return constant(c0);
  if (kept.size() == 1 && c0 == 0.0 && kept[0].first == 1.0) return kept[0].second;
  std::sort(kept.begin(), kept.end(),
            [&](const auto& a, const auto& b) { return node(a.second).key < node(b.second).key; });
  Node n;
  n.op = Op::kAdd;
  n.value = c0;
  for (const auto& [c, id] : kept) {
    n.args.push_back(id);
    n.coeffs.push_back(c);
  }
  return intern(n);
}

int Graph::pow_int(int base, int exponent) {
  Node n;
  n.op = Op::kPowInt;
  n.value = exponent;
  n.args.push_back(base);
  // x^e from x^(e/2): a square and at most one more multiplication.
  if (exponent >= 4) n.args.push_back(pow_int(base, exponent / 2));
  return intern(n);
}

int Graph::mul(double coefficient, const std::vector<std::pair<int, int>>& factors) {
  return make_product(coefficient, factors, true);
}

int Graph::product(double coefficient, const std::vector<std::pair<int, int>>& factors) {
  return make_product(coefficient, factors, false);
}

int Graph::make_product(double coefficient_in, const std::vector<std::pair<int, int>>& factors,
                        bool flatten) {
  std::map<int, int> exponents;
  std::vector<double> coefficient_factors{coefficient_in};
  std::function<void(int, int)> take = [&](int id, int e) {
    const Node& n = node(id);
    if (n.op == Op::kConst) {
      coefficient_factors.push_back(folded_power(n.value, e));
    } else if (n.op == Op::kMul && (flatten || n.args.size() == 1)) {
      coefficient_factors.push_back(folded_power(n.value, e));
      for (std::size_t i = 0; i < n.args.size(); ++i) {
        take(n.args[i], e * static_cast<int>(n.coeffs[i]));
      }
    } else if (n.op == Op::kPowInt) {
      take(n.args[0], e * static_cast<int>(n.value));
    } else {
      exponents[id] += e;
    }
  };
  for (const auto& [id, e] : factors) take(id, e);
  const double coefficient = ordered_product(coefficient_factors);
  std::vector<std::pair<int, int>> kept;  // (node with |exponent| folded in, sign)
  for (const auto& [id, e] : exponents) {
    if (e == 0) continue;
    const int magnitude = std::abs(e);
    kept.emplace_back(magnitude == 1 ? id : pow_int(id, magnitude), e > 0 ? 1 : -1);
  }
  if (kept.empty() || coefficient == 0.0) return constant(coefficient);
  if (kept.size() == 1 && kept[0].second == 1 && coefficient == 1.0) return kept[0].first;
  std::sort(kept.begin(), kept.end(), [&](const auto& a, const auto& b) {
    return node(a.first).key != node(b.first).key ? node(a.first).key < node(b.first).key
                                                  : a.second < b.second;
  });
  Node n;
  n.op = Op::kMul;
  n.value = coefficient;
  for (const auto& [id, sign] : kept) {
    n.args.push_back(id);
    n.coeffs.push_back(sign);
  }
  return intern(n);
}

int Graph::call(Op op, std::vector<int> args) {
  bool constant_args = true;
  for (int a : args) constant_args = constant_args && node(a).op == Op::kConst;
  if (constant_args) {
    const double v = apply(op, node(args[0]).value, args.size() > 1 ? node(args[1]).value : 0.0);
    return constant(checked_value(v));
  }
  Node n;
  n.op = op;
  n.args = std::move(args);
  return intern(n);
}

// ---- lowering ----------------------------------------------------------------------

Lowering::Lowering(Graph& graph, const std::vector<std::pair<ex, int>>& inputs,
                   GiNaC::exmap substitutions)
    : g_(graph), substitutions_(std::move(substitutions)) {
  for (const auto& [symbol, index] : inputs) inputs_[symbol] = index;
}

int Lowering::lower(const ex& e) {
  return materialize(lower_scaled(e));
}

namespace {

// A scale m 2^e as Scaled keeps it: folded into `scale` (exponent 0) whenever double holds
// it, so that ordinary models are lowered exactly as before.
Scaled extended(double mantissa, long exponent, int node) {
  if (mantissa == 0.0 || !std::isfinite(mantissa)) return Scaled{mantissa, node};
  int e = 0;
  const double m = std::frexp(mantissa, &e);
  const long total = exponent + e;
  if (total >= std::numeric_limits<double>::min_exponent &&
      total <= std::numeric_limits<double>::max_exponent) {
    return Scaled{std::ldexp(m, static_cast<int>(total)), node};
  }
  return Scaled{m, node, total};
}

// The value of a scale, which must be a normal double (or 0) where the graph takes it.
double value_of(const Scaled& s) {
  if (s.exponent == 0) return s.scale;
  // |scale 2^exponent| in decimal: 3.6e308, not the 1e308 that double does hold.
  const double digits =
      std::log10(std::abs(s.scale)) + static_cast<double>(s.exponent) * std::log10(2.0);
  const double exponent10 = std::floor(digits);
  throw RangeError(
      fmt::format("a coefficient of about {:.2g}e{} (2^{})", std::pow(10.0, digits - exponent10),
                  static_cast<long>(exponent10), s.exponent),
      s.exponent > 0);
}

// An exact number as a scale: a double when it is in double's range, else m 2^e.
Scaled numeric_scale(const GiNaC::numeric& n, int one) {
  if (in_double_range(n)) return Scaled{exact_to_double(n), one};
  if (!n.is_rational()) return Scaled{exact_to_double(n), one};  // throws: no such float
  const long k = n.numer().int_length() - n.denom().int_length();
  const GiNaC::numeric unit =
      k >= 0 ? n / GiNaC::numeric(2).power(k) : n * GiNaC::numeric(2).power(-k);
  return extended(exact_to_double(unit), k, one);
}

}  // namespace

// Derived parameters are substituted into the expression first, in GiNaC's exact arithmetic,
// so that their numbers fold into the expression's rational coefficients before anything is
// rounded to double. Substituting node by node instead rounds each factor's coefficient and
// multiplies the rounded doubles in GiNaC's operand order, which changes from run to run: the
// emitted literals differed in their last digits between two runs (issue 30).
Scaled Lowering::lower_scaled(const ex& e) {
  if (substitutions_.empty()) return scaled_of(e);
  return scaled_of(e.subs(substitutions_, GiNaC::subs_options::no_pattern));
}

int Lowering::materialize(const Scaled& s) {
  const double scale = value_of(s);
  if (scale == 1.0) return s.node;
  const Node& n = g_.node(s.node);
  if (n.op == Op::kConst) return g_.constant(checked_product(scale, n.value));
  if (n.op == Op::kAdd) return g_.add(0.0, {{scale, s.node}});
  return g_.mul(scale, {{s.node, 1}});
}

Scaled Lowering::normalize_sum(double c0, std::vector<std::pair<double, int>> terms) {
  const int id = g_.add(c0, std::move(terms));
  const Node& n = g_.node(id);
  if (n.op == Op::kConst) return Scaled{n.value, g_.one()};
  if (n.op != Op::kAdd) return Scaled{1.0, id};
  // The largest coefficient (in magnitude; the first in the canonical order on a tie) made 1: a
  // sum and its multiples share one node. Dividing by the first coefficient instead made a
  // rounding residue the unit: 4.9e-12 (cos of a URDF's 1.57079632679) turned its partner
  // into 2.0e11, and products of such sums overflowed double on a chain of 8 joints.
  double lead = n.coeffs.front();
  for (const double c : n.coeffs) {
    if (std::abs(c) > std::abs(lead)) lead = c;
  }
  if (lead == 1.0) return Scaled{1.0, id};
  // Where a coefficient (or the constant) divided by the largest is no normal double (1e-160
  // beside 1e160), the sum keeps its coefficients as they are: nothing is rounded away.
  std::vector<std::pair<double, int>> scaled;
  for (std::size_t i = 0; i < n.args.size(); ++i) {
    const double ratio = n.coeffs[i] / lead;
    if (!std::isnormal(ratio)) return Scaled{1.0, id};
    scaled.emplace_back(ratio, n.args[i]);
  }
  const double ratio = n.value / lead;
  if (n.value != 0.0 && !std::isnormal(ratio)) return Scaled{1.0, id};
  return Scaled{lead, g_.add(ratio, scaled)};
}

namespace {

bool is_square_of(const ex& f, const char* function) {
  return GiNaC::is_a<GiNaC::power>(f) && f.op(1).is_equal(2) &&
         GiNaC::is_a<GiNaC::function>(f.op(0)) &&
         GiNaC::ex_to<GiNaC::function>(f.op(0)).get_name() == function;
}

// r sin(u)^2 + r cos(u)^2 -> r for every such pair of terms of a sum (a kinetic energy
// written in Cartesian velocities has them: m3 (l3^2 sin^2 + l3^2 cos^2) cost 6 operations).
// Exact: GiNaC's canonical products make the partner term compare equal.
bool has_sine_square(const ex& term) {
  if (!GiNaC::is_a<GiNaC::mul>(term)) return is_square_of(term, "sin");
  for (std::size_t k = 0; k < term.nops(); ++k) {
    if (is_square_of(term.op(k), "sin")) return true;
  }
  return false;
}

ex pythagorean(const ex& sum) {
  // Most sums have no sin^2 at all: nothing to build for them.
  if (std::none_of(sum.begin(), sum.end(), has_sine_square)) return sum;
  std::vector<ex> terms(sum.begin(), sum.end());
  std::map<ex, std::size_t, GiNaC::ex_is_less> where;
  for (std::size_t i = 0; i < terms.size(); ++i) where.emplace(terms[i], i);
  std::vector<bool> used(terms.size(), false);
  std::vector<ex> out;
  bool combined = false;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (used[i]) continue;
    const ex& t = terms[i];
    std::vector<ex> factors;
    if (GiNaC::is_a<GiNaC::mul>(t)) {
      for (std::size_t k = 0; k < t.nops(); ++k) factors.push_back(t.op(k));
    } else {
      factors.push_back(t);
    }
    for (const ex& f : factors) {
      if (!is_square_of(f, "sin")) continue;
      const ex rest = t / f;
      const auto partner = where.find(rest * GiNaC::pow(GiNaC::cos(f.op(0).op(0)), 2));
      if (partner == where.end() || partner->second == i || used[partner->second]) continue;
      used[i] = used[partner->second] = true;
      out.push_back(rest);
      combined = true;
      break;
    }
  }
  if (!combined) return sum;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    if (!used[i]) out.push_back(terms[i]);
  }
  GiNaC::exvector all(out.begin(), out.end());
  return GiNaC::add(all);
}

}  // namespace

Scaled Lowering::lower_add(const ex& e) {
  const ex simplified = pythagorean(e);
  if (!simplified.is_equal(e)) return scaled_of(simplified);
  std::vector<Scaled> parts;
  bool extended_range = false;
  for (std::size_t i = 0; i < e.nops(); ++i) {
    parts.push_back(scaled_of(e.op(i)));
    if (parts.back().exponent != 0) extended_range = true;
  }
  // Terms whose scales double cannot hold (a URDF's rounded rotations give 6.25e164 beside
  // 5.2e15 in a numerator whose denominator brings the quotient back) are written relative to
  // the largest term's binary exponent, which the sum's scale keeps. A term below 2^-1021 of
  // the largest has no normal coefficient there: a range error, as for any number double
  // cannot hold (no term is dropped).
  long reference = 0;
  if (extended_range) {
    long top = std::numeric_limits<long>::min(), bottom = std::numeric_limits<long>::max();
    for (const Scaled& p : parts) {
      if (p.scale == 0.0) continue;
      const long magnitude = p.exponent + std::ilogb(p.scale);
      top = std::max(top, magnitude);
      bottom = std::min(bottom, magnitude);
    }
    reference = top;
    if (bottom - reference < std::numeric_limits<double>::min_exponent) {
      const auto decimal = [](long binary) {
        return fmt::format("1e{}",
                           static_cast<long>(std::floor(static_cast<double>(binary) * 0.30103)));
      };
      throw RangeError(fmt::format("a term of about {} beside one of about {} in one sum (2^{} "
                                   "and 2^{}: no double scale holds both)",
                                   decimal(bottom), decimal(top), bottom, top),
                       top > std::numeric_limits<double>::max_exponent);  // which end is out
    }
  }
  std::vector<std::pair<double, int>> terms;
  std::vector<double> constant_parts;  // summed in sorted order: GiNaC's term order varies
  for (const Scaled& p : parts) {
    const double c =
        extended_range ? std::ldexp(p.scale, static_cast<int>(p.exponent - reference)) : p.scale;
    if (p.node == g_.one()) {
      constant_parts.push_back(c);
    } else {
      terms.emplace_back(c, p.node);
    }
  }
  const Scaled sum = normalize_sum(ordered_sum(constant_parts), std::move(terms));
  if (!extended_range) return sum;
  return extended(sum.scale, reference, sum.node);
}

Scaled Lowering::lower_mul(const std::vector<ex>& operands) {
  // The factors' scales are multiplied in sorted order (ordered_product), not in GiNaC's
  // operand order, which changes from run to run: with three or more inexact scales (a
  // model whose parameters are expressions of others) the rounding differed between runs.
  std::vector<PowerFactor> scales;  // scale^power of each factor
  std::vector<std::pair<int, int>> factors;
  for (const ex& f : operands) {
    if (GiNaC::is_a<GiNaC::power>(f) && GiNaC::is_a<GiNaC::numeric>(f.op(1)) &&
        GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_integer()) {
      const int n = GiNaC::ex_to<GiNaC::numeric>(f.op(1)).to_int();
      const Scaled b = scaled_of(f.op(0));
      scales.push_back(PowerFactor{b.scale, b.exponent, n});
      if (b.node != g_.one()) factors.emplace_back(b.node, n);
      continue;
    }
    const Scaled s = scaled_of(f);
    scales.push_back(PowerFactor{s.scale, s.exponent, 1});
    if (s.node != g_.one()) factors.emplace_back(s.node, 1);
  }
  const auto [mantissa, exponent] = product_of_powers(scales);
  const int id = g_.mul(1.0, factors);
  const Node& n = g_.node(id);
  if (n.op == Op::kConst) return extended(mantissa * n.value, exponent, g_.one());
  if (n.op == Op::kMul && n.value != 1.0) {
    // Keep the coefficient outside so that equal products share a node.
    std::vector<std::pair<int, int>> same;
    for (std::size_t i = 0; i < n.args.size(); ++i)
      same.emplace_back(n.args[i], static_cast<int>(n.coeffs[i]));
    return extended(mantissa * n.value, exponent, g_.mul(1.0, same));
  }
  return extended(mantissa, exponent, id);
}

Scaled Lowering::lower_power(const ex& base, const ex& exponent) {
  if (GiNaC::is_a<GiNaC::numeric>(exponent)) {
    const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(exponent);
    if (n.is_integer()) return lower_mul({GiNaC::pow(base, exponent)});
    if (n.is_rational() && n.denom().is_equal(2)) {
      // x^(p/2) = sqrt(x)^p.
      const int root = g_.call(Op::kSqrt, {lower(base)});
      const int p = n.numer().to_int();
      return Scaled{1.0, p == 1 ? root : g_.mul(1.0, {{root, p}})};
    }
    return Scaled{1.0, g_.call(Op::kPow, {lower(base), g_.constant(exact_to_double(n))})};
  }
  return Scaled{1.0, g_.call(Op::kPow, {lower(base), lower(exponent)})};
}

Scaled Lowering::lower_function(const ex& e) {
  static const std::unordered_map<std::string, Op> kFunctions = {
      {"sin", Op::kSin},   {"cos", Op::kCos},   {"tan", Op::kTan},     {"asin", Op::kAsin},
      {"acos", Op::kAcos}, {"atan", Op::kAtan}, {"atan2", Op::kAtan2}, {"sinh", Op::kSinh},
      {"cosh", Op::kCosh}, {"tanh", Op::kTanh}, {"exp", Op::kExp},     {"log", Op::kLog},
      {"abs", Op::kAbs}};
  const std::string name = GiNaC::ex_to<GiNaC::function>(e).get_name();
  auto it = kFunctions.find(name);
  if (it == kFunctions.end()) throw InternalError("unsupported function " + name);
  const Op op = it->second;
  if (op == Op::kAtan2) return Scaled{1.0, g_.call(op, {lower(e.op(0)), lower(e.op(1))})};
  Scaled a = scaled_of(e.op(0));
  double sign = 1.0;
  if (a.scale < 0 && (is_odd(op) || op == Op::kCos || op == Op::kCosh || op == Op::kAbs)) {
    // f(-x) = -f(x) for odd f, f(x) for even f: the argument keeps a canonical sign.
    if (is_odd(op)) sign = -1.0;
    a.scale = -a.scale;
  }
  if (op == Op::kAbs && a.node != g_.one()) {
    return Scaled{a.scale, g_.call(op, {a.node}), a.exponent};  // |s x| = s |x| for s > 0
  }
  const int node = g_.call(op, {materialize(a)});
  if (g_.node(node).op == Op::kConst) return Scaled{sign * g_.node(node).value, g_.one()};
  return Scaled{sign, node};
}

Scaled Lowering::scaled_of(const ex& e) {
  auto found = memo_.find(e);
  if (found != memo_.end()) return found->second;
  Scaled s;
  if (GiNaC::is_a<GiNaC::numeric>(e)) {
    const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(e);
    if (!n.is_real()) throw InternalError("complex constant in emitted code");
    s = numeric_scale(n, g_.one());
  } else if ((GiNaC::is_a<GiNaC::constant>(e) || GiNaC::is_a<GiNaC::function>(e) ||
              GiNaC::is_a<GiNaC::power>(e)) &&
             symbol_free(e)) {
    // A constant such as Pi, cos(1e100) or 2^(1/3): its value is found with the precision it
    // needs (argument reduction of 1e100), not from double arithmetic on rounded operands.
    try {
      s = Scaled{precise_to_double(e), g_.one()};
    } catch (const std::domain_error& error) {
      throw std::domain_error(std::string("a constant of the model ") + error.what());
    }
  } else if (GiNaC::is_a<GiNaC::symbol>(e) && substitutions_.count(e) != 0) {
    s = scaled_of(substitutions_.at(e));
  } else if (GiNaC::is_a<GiNaC::symbol>(e)) {
    auto it = inputs_.find(e);
    if (it == inputs_.end()) {
      throw InternalError("unbound symbol " + GiNaC::ex_to<GiNaC::symbol>(e).get_name());
    }
    s = Scaled{1.0, g_.input(it->second)};
  } else if (GiNaC::is_a<GiNaC::add>(e)) {
    s = lower_add(e);
  } else if (GiNaC::is_a<GiNaC::mul>(e)) {
    std::vector<ex> ops;
    for (std::size_t i = 0; i < e.nops(); ++i) ops.push_back(e.op(i));
    s = lower_mul(ops);
  } else if (GiNaC::is_a<GiNaC::power>(e)) {
    s = lower_power(e.op(0), e.op(1));
  } else if (GiNaC::is_a<GiNaC::function>(e)) {
    s = lower_function(e);
  } else {
    throw InternalError("unsupported expression in emitted code");
  }
  memo_[e] = s;
  return s;
}

// ---- scheduling, counting, evaluation -------------------------------------------------

std::vector<int> schedule(const Graph& graph, const std::vector<int>& roots) {
  std::vector<int> order;
  std::vector<char> seen(graph.size(), 0);
  std::vector<std::pair<int, std::size_t>> stack;  // iterative DFS: deep graphs are fine
  for (int root : roots) {
    if (seen[static_cast<std::size_t>(root)]) continue;
    stack.emplace_back(root, 0);
    seen[static_cast<std::size_t>(root)] = 1;
    while (!stack.empty()) {
      auto& [id, next] = stack.back();
      const Node& n = graph.node(id);
      if (next < n.args.size()) {
        const int child = n.args[next++];
        if (!seen[static_cast<std::size_t>(child)]) {
          seen[static_cast<std::size_t>(child)] = 1;
          stack.emplace_back(child, 0);
        }
      } else {
        order.push_back(id);
        stack.pop_back();
      }
    }
  }
  return order;
}

OpCounts count_ops(const Graph& graph, const std::vector<int>& scheduled) {
  OpCounts c;
  for (int id : scheduled) {
    const Node& n = graph.node(id);
    switch (n.op) {
      case Op::kConst:
      case Op::kInput:
        break;
      case Op::kAdd: {
        c.adds += static_cast<long>(n.args.size()) - 1 + (n.value != 0.0 ? 1 : 0);
        for (double k : n.coeffs) c.muls += std::abs(k) != 1.0 ? 1 : 0;
        break;
      }
      case Op::kMul: {
        long num = 0, den = 0;
        for (double e : n.coeffs) (e > 0 ? num : den) += 1;
        const bool coefficient = std::abs(n.value) != 1.0;
        c.muls += std::max(0L, num - 1) + std::max(0L, den - 1) + (coefficient && num > 0 ? 1 : 0);
        c.divs += den > 0 ? 1 : 0;
        break;
      }
      case Op::kPowInt: {
        const int e = static_cast<int>(n.value);
        c.muls += e == 2 ? 1 : e == 3 ? 2 : (e % 2 ? 2 : 1);
        break;
      }
      default:
        c.calls += 1;
    }
  }
  return c;
}

void evaluate_nodes(const Graph& graph, const std::vector<int>& order, const double* inputs,
                    double* v) {
  for (int id : order) {
    const Node& n = graph.node(id);
    auto arg = [&](std::size_t i) { return v[static_cast<std::size_t>(n.args[i])]; };
    double& out = v[static_cast<std::size_t>(id)];
    switch (n.op) {
      case Op::kConst:
        out = n.value;
        break;
      case Op::kInput:
        out = inputs[n.input];
        break;
      case Op::kAdd: {
        double s = n.value;
        for (std::size_t i = 0; i < n.args.size(); ++i) s += n.coeffs[i] * arg(i);
        out = s;
        break;
      }
      case Op::kMul: {
        double p = n.value;
        for (std::size_t i = 0; i < n.args.size(); ++i)
          p = n.coeffs[i] > 0 ? p * arg(i) : p / arg(i);
        out = p;
        break;
      }
      case Op::kPowInt:
        out = power(arg(0), static_cast<int>(n.value));
        break;
      default:
        out = apply(n.op, arg(0), n.args.size() > 1 ? arg(1) : 0.0);
    }
  }
}

std::vector<double> evaluate(const Graph& graph, const std::vector<double>& inputs) {
  // Nodes are created after their operands, so index order is a valid schedule.
  std::vector<int> order(graph.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::vector<double> v(graph.size());
  evaluate_nodes(graph, order, inputs.data(), v.data());
  return v;
}

}  // namespace pfgen::ir
