#include "pfgen/symbolic/condition_simplify.hpp"

#include <map>
#include <vector>

#include "pfgen/symbolic/canonical_print.hpp"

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
          Term merged = split_term(s.coefficient * rest);
          terms[a] = merged;
          terms.erase(terms.begin() + static_cast<long>(b));
          return true;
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
              terms[a] = split_term(s.coefficient * rest * replacement);
              terms.erase(terms.begin() + static_cast<long>(b));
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

ex combine_factors(const ex& e) {
  if (GiNaC::is_a<GiNaC::mul>(e)) {
    ex p = 1;
    for (std::size_t i = 0; i < e.nops(); ++i) p *= combine_factors(e.op(i));
    return p;
  }
  if (GiNaC::is_a<GiNaC::power>(e)) return GiNaC::pow(combine_trig(e.op(0)), e.op(1));
  return combine_trig(e);
}

}  // namespace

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

ex simplify_condition(const ex& e) {
  AtomMap atoms;
  const ex rational = GiNaC::normal(atoms.to_symbols(e));
  const ex nd = GiNaC::numer_denom(rational);
  const ex numerator = atoms.from_symbols(GiNaC::factor(nd.op(0), GiNaC::factor_options::all));
  const ex denominator = atoms.from_symbols(GiNaC::factor(nd.op(1), GiNaC::factor_options::all));
  return combine_factors(numerator) / combine_factors(denominator);
}

}  // namespace pfgen
