#include "pfgen/symbolic/condition_simplify.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <vector>

#include "pfgen/symbolic/canonical_print.hpp"
#include "pfgen/symbolic/expression_size.hpp"

namespace pfgen {

using GiNaC::ex;

namespace {

struct Term {
  GiNaC::numeric coefficient = 1;
  std::vector<ex> factors;  // non-numeric factors
};

Term split_term(const ex& t) {
  Term term;
  if (GiNaC::is_a<GiNaC::mul>(t)) {
    for (std::size_t i = 0; i < t.nops(); ++i) {
      if (GiNaC::is_a<GiNaC::numeric>(t.op(i))) {
        term.coefficient *= GiNaC::ex_to<GiNaC::numeric>(t.op(i));
      } else {
        term.factors.push_back(t.op(i));
      }
    }
  } else if (GiNaC::is_a<GiNaC::numeric>(t)) {
    term.coefficient = GiNaC::ex_to<GiNaC::numeric>(t);
  } else {
    term.factors.push_back(t);
  }
  return term;
}

bool is_call(const ex& f, const char* name) {
  return GiNaC::is_a<GiNaC::function>(f) && GiNaC::ex_to<GiNaC::function>(f).get_name() == name;
}

// 's' or 'c' for sin(x) / cos(x) (first power), 'S' / 'C' for their squares, else 0.
char trig_kind(const ex& f, ex& argument) {
  if (is_call(f, "sin") || is_call(f, "cos")) {
    argument = f.op(0);
    return is_call(f, "sin") ? 's' : 'c';
  }
  if (GiNaC::is_a<GiNaC::power>(f) && f.op(1).is_equal(2) &&
      (is_call(f.op(0), "sin") || is_call(f.op(0), "cos"))) {
    argument = f.op(0).op(0);
    return is_call(f.op(0), "sin") ? 'S' : 'C';
  }
  return 0;
}

ex product_except(const Term& t, std::size_t skip1, std::size_t skip2) {
  ex p = 1;
  for (std::size_t i = 0; i < t.factors.size(); ++i) {
    if (i != skip1 && i != skip2) p *= t.factors[i];
  }
  return p;
}

// Terms `keep` and `drop` become the one term `merged`; both go when it is zero (sin(x - x)
// from two terms whose rests are equal only once expanded).
void merge_pair(std::vector<Term>& terms, std::size_t keep, std::size_t drop, const ex& merged) {
  if (merged.is_zero()) {
    terms.erase(terms.begin() + static_cast<long>(std::max(keep, drop)));
    terms.erase(terms.begin() + static_cast<long>(std::min(keep, drop)));
    return;
  }
  terms[keep] = split_term(merged);
  terms.erase(terms.begin() + static_cast<long>(drop));
}

// One application of an identity to a pair of terms; true when something changed.
bool combine_once(std::vector<Term>& terms) {
  const std::size_t none = static_cast<std::size_t>(-1);
  for (std::size_t a = 0; a < terms.size(); ++a) {
    for (std::size_t b = a + 1; b < terms.size(); ++b) {
      const Term& s = terms[a];
      const Term& t = terms[b];
      const GiNaC::numeric ratio = t.coefficient / s.coefficient;
      if (!(ratio.is_equal(1) || ratio.is_equal(-1))) continue;
      // sin(x)^2 and cos(x)^2 with equal coefficients and equal rests.
      for (std::size_t i = 0; i < s.factors.size(); ++i) {
        ex x;
        const char ks = trig_kind(s.factors[i], x);
        if (ks != 'S' && ks != 'C') continue;
        for (std::size_t j = 0; j < t.factors.size(); ++j) {
          ex y;
          const char kt = trig_kind(t.factors[j], y);
          if (!ratio.is_equal(1) || kt == ks || (kt != 'S' && kt != 'C') || !x.is_equal(y))
            continue;
          const ex rest = product_except(s, i, none);
          if (!(rest - product_except(t, j, none)).expand().is_zero()) continue;
          merge_pair(terms, a, b, s.coefficient * rest);
          return true;
        }
      }
      // a R - a R cos(x)^2 = a R sin(x)^2 (and with sin and cos exchanged): t is s times
      // one squared factor, with the opposite coefficient.
      if (ratio.is_equal(-1)) {
        for (const auto& [small, large] : {std::pair<std::size_t, std::size_t>{a, b}, {b, a}}) {
          const Term& u = terms[small];
          const Term& v = terms[large];
          if (v.factors.size() != u.factors.size() + 1) continue;
          for (std::size_t j = 0; j < v.factors.size(); ++j) {
            ex x;
            const char k = trig_kind(v.factors[j], x);
            if (k != 'S' && k != 'C') continue;
            if (!(product_except(v, j, none) - product_except(u, none, none)).expand().is_zero())
              continue;
            const ex other = GiNaC::pow(k == 'S' ? GiNaC::cos(x) : GiNaC::sin(x), 2);
            merge_pair(terms, small, large, u.coefficient * product_except(u, none, none) * other);
            return true;
          }
        }
      }
      // Pairs of first-power sin/cos factors with arguments {x, y} in both terms.
      for (std::size_t i1 = 0; i1 < s.factors.size(); ++i1) {
        for (std::size_t i2 = i1 + 1; i2 < s.factors.size(); ++i2) {
          ex x1, x2;
          const char k1 = trig_kind(s.factors[i1], x1), k2 = trig_kind(s.factors[i2], x2);
          if ((k1 != 's' && k1 != 'c') || (k2 != 's' && k2 != 'c')) continue;
          for (std::size_t j1 = 0; j1 < t.factors.size(); ++j1) {
            for (std::size_t j2 = 0; j2 < t.factors.size(); ++j2) {
              if (j1 == j2) continue;
              ex y1, y2;
              const char l1 = trig_kind(t.factors[j1], y1), l2 = trig_kind(t.factors[j2], y2);
              if ((l1 != 's' && l1 != 'c') || (l2 != 's' && l2 != 'c')) continue;
              if (!x1.is_equal(y1) || !x2.is_equal(y2)) continue;
              const ex rest = product_except(s, i1, i2);
              if (!(rest - product_except(t, j1, j2)).expand().is_zero()) continue;
              ex replacement;
              const bool plus = ratio.is_equal(1);
              if (k1 == 's' && k2 == 'c' && l1 == 'c' && l2 == 's') {
                replacement = GiNaC::sin(plus ? x1 + x2 : x1 - x2);
              } else if (k1 == 'c' && k2 == 's' && l1 == 's' && l2 == 'c') {
                replacement = GiNaC::sin(plus ? x1 + x2 : x2 - x1);
              } else if (k1 == 'c' && k2 == 'c' && l1 == 's' && l2 == 's') {
                replacement = GiNaC::cos(plus ? x1 - x2 : x1 + x2);
              } else if (k1 == 's' && k2 == 's' && l1 == 'c' && l2 == 'c') {
                replacement = plus ? GiNaC::cos(x1 - x2) : -GiNaC::cos(x1 + x2);
              } else {
                continue;
              }
              merge_pair(terms, a, b, s.coefficient * rest * replacement);
              return true;
            }
          }
        }
      }
    }
  }
  return false;
}

// Replaces non-polynomial atoms (function calls, non-integer powers, constants) by
// symbols so that GiNaC's polynomial factorization applies.
class AtomMap {
 public:
  ex to_symbols(const ex& e) {
    if (GiNaC::is_a<GiNaC::function>(e) || GiNaC::is_a<GiNaC::constant>(e) ||
        (GiNaC::is_a<GiNaC::power>(e) && !(GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
                                           GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_integer()))) {
      const std::string key = canonical_string(e);
      auto it = by_key_.find(key);
      if (it != by_key_.end()) return it->second;
      GiNaC::realsymbol s("atom" + std::to_string(by_key_.size()));
      by_key_.emplace(key, s);
      back_[s] = e;
      return s;
    }
    if (e.nops() == 0) return e;
    return e.map(mapper_);
  }
  ex from_symbols(const ex& e) const { return e.subs(back_); }

 private:
  struct Mapper : GiNaC::map_function {
    explicit Mapper(AtomMap& m) : owner(m) {}
    ex operator()(const ex& e) override { return owner.to_symbols(e); }
    AtomMap& owner;
  };
  std::map<std::string, ex> by_key_;
  GiNaC::exmap back_;
  Mapper mapper_{*this};
};

ex smallest_expanded(const ex& e);

// Each factor in its smallest expanded form (smallest_expanded): the factors of one product may
// each want a different one (sin(q3) stays, m2 + m3 sin(q3)^2 comes from a reduced form).
ex combine_factors(const ex& e) {
  if (GiNaC::is_a<GiNaC::mul>(e)) {
    ex p = 1;
    for (std::size_t i = 0; i < e.nops(); ++i) p *= combine_factors(e.op(i));
    return p;
  }
  if (GiNaC::is_a<GiNaC::power>(e)) return GiNaC::pow(smallest_expanded(e.op(0)), e.op(1));
  return smallest_expanded(e);
}

// sin and cos of sums and integer multiples written in sines and cosines of the single
// angles: sin(q1+q2) = sin(q1)cos(q2) + cos(q1)sin(q2), sin(2q) = 2 sin(q)cos(q).
struct ExpandAngles : GiNaC::map_function {
  ex operator()(const ex& e) override {
    const ex mapped = e.nops() == 0 ? e : e.map(*this);
    if (!is_call(mapped, "sin") && !is_call(mapped, "cos")) return mapped;
    return angle(mapped.op(0), is_call(mapped, "sin"));
  }
  // sin(x) (sine) or cos(x), expanded.
  ex angle(const ex& x, bool sine) {
    if (GiNaC::is_a<GiNaC::add>(x) && x.nops() > 1) {
      const ex first = x.op(0), rest = x - x.op(0);
      const ex s1 = angle(first, true), c1 = angle(first, false);
      const ex s2 = angle(rest, true), c2 = angle(rest, false);
      return sine ? s1 * c2 + c1 * s2 : c1 * c2 - s1 * s2;
    }
    if (GiNaC::is_a<GiNaC::mul>(x) && GiNaC::is_a<GiNaC::numeric>(x.op(x.nops() - 1))) {
      const GiNaC::numeric k = GiNaC::ex_to<GiNaC::numeric>(x.op(x.nops() - 1));
      const ex base = x / k;
      if (k.is_integer() && k.is_negative()) return sine ? -angle(-x, true) : angle(-x, false);
      if (k.is_integer() && k > 1 && k <= 6) {
        const ex one = angle(base, true), one_c = angle(base, false);
        const ex rest_s = angle(base * (k - 1), true), rest_c = angle(base * (k - 1), false);
        return sine ? one * rest_c + one_c * rest_s : one_c * rest_c - one * rest_s;
      }
    }
    return sine ? GiNaC::sin(x) : GiNaC::cos(x);
  }
};

// The polynomial e (expanded) with every even power of sin(x) replaced through
// sin(x)^2 = 1 - cos(x)^2 (or cos through sin when `keep_sine`): a canonical form modulo
// sin^2 + cos^2 = 1, in which such identities cancel.
struct ReducePythagoras : GiNaC::map_function {
  explicit ReducePythagoras(bool keep) : keep_sine(keep) {}
  ex operator()(const ex& e) override {
    if (GiNaC::is_a<GiNaC::power>(e) && GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
        GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_pos_integer() &&
        is_call(e.op(0), keep_sine ? "cos" : "sin")) {
      const int k = GiNaC::ex_to<GiNaC::numeric>(e.op(1)).to_int();
      const ex x = e.op(0).op(0);
      const ex other = keep_sine ? GiNaC::sin(x) : GiNaC::cos(x);
      return GiNaC::pow(1 - GiNaC::pow(other, 2), k / 2) * GiNaC::pow(e.op(0), k % 2);
    }
    return e.nops() == 0 ? e : e.map(*this);
  }
  bool keep_sine;
};

// The shape of simplify_condition on one input: rational normal form with function calls
// as atoms, factors of numerator and denominator, identities inside each factor.
ex factor_and_combine(const ex& e);

}  // namespace

ex reduce_trig(const ex& e, bool keep_sine) {
  ExpandAngles expand;
  ReducePythagoras reduce(keep_sine);
  return reduce(expand(e).expand()).expand();
}

ex combine_trig(const ex& e) {
  const ex expanded = e.expand();
  if (!GiNaC::is_a<GiNaC::add>(expanded)) return expanded;
  std::vector<Term> terms;
  for (std::size_t i = 0; i < expanded.nops(); ++i) terms.push_back(split_term(expanded.op(i)));
  for (int guard = 0; guard < 10000 && combine_once(terms); ++guard) {
  }
  ex sum = 0;
  for (const Term& t : terms) {
    ex p = t.coefficient;
    for (const ex& f : t.factors) p *= f;
    sum += p;
  }
  return sum;
}

namespace {

ex factor_and_combine(const ex& e) {
  AtomMap atoms;
  const ex rational = GiNaC::normal(atoms.to_symbols(e));
  const ex nd = GiNaC::numer_denom(rational);
  const ex numerator = atoms.from_symbols(GiNaC::factor(nd.op(0), GiNaC::factor_options::all));
  const ex denominator = atoms.from_symbols(GiNaC::factor(nd.op(1), GiNaC::factor_options::all));
  return combine_factors(numerator) / combine_factors(denominator);
}

// The smallest of the candidates as printed (the first on a tie).
ex smallest(const std::vector<ex>& candidates) {
  constexpr std::size_t kCountAll = std::numeric_limits<std::size_t>::max() - 1;
  ex best = candidates.front();
  std::size_t best_size = expression_size(best, kCountAll);
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    const std::size_t size = expression_size(candidates[i], kCountAll);
    if (size < best_size) {
      best = candidates[i];
      best_size = size;
    }
  }
  return best;
}

}  // namespace

ex simplify_condition(const ex& e) {
  // As written, and in the two canonical forms modulo sin^2 + cos^2 = 1 (which cancel
  // what the pairwise identities cannot see, such as
  // 2 c1 c12 s1 s12 - c1^2 s12^2 - c12^2 s1^2 = -sin(q2)^2).
  // The factorization of the expression as written (sines and cosines of sums as atoms) can
  // take minutes where the reduced forms take milliseconds (a minor of the three-link arm's
  // decoupling matrix: over 100 s against 5 ms), so it is tried only on small inputs.
  constexpr std::size_t kDirectNodes = 1000;
  std::vector<ex> candidates = {factor_and_combine(reduce_trig(e, true)),
                                factor_and_combine(reduce_trig(e, false))};
  if (candidates.front().is_zero()) return candidates.front();
  if (expression_size(e, kDirectNodes) <= kDirectNodes) {
    candidates.insert(candidates.begin(), factor_and_combine(e));
  }
  return smallest(candidates);
}

namespace {

// The expanded candidates only: a factor as GiNaC's factor() returns it is nested in an order
// that follows memory addresses (GINAC-NOTES), so it could win on size in one run and lose
// in the next.
ex smallest_expanded(const ex& e) {
  return smallest(
      {combine_trig(e), combine_trig(reduce_trig(e, true)), combine_trig(reduce_trig(e, false))});
}

}  // namespace

ex simplify_for_display(const ex& e) {
  return smallest({e, smallest_expanded(e)});
}

}  // namespace pfgen
