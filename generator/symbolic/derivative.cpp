#include "pfgen/symbolic/derivative.hpp"

#include <optional>
#include <unordered_map>
#include <utility>

namespace pfgen {
namespace {

using GiNaC::ex;

class Differentiator {
 public:
  explicit Differentiator(const GiNaC::symbol& s) : s_(s) {}

  ex operator()(const ex& e) {
    if (GiNaC::is_a<GiNaC::symbol>(e)) return e.is_equal(s_) ? ex(1) : ex(0);
    if (GiNaC::is_a<GiNaC::numeric>(e) || GiNaC::is_a<GiNaC::constant>(e)) return 0;
    const GiNaC::basic* key = &GiNaC::ex_to<GiNaC::basic>(e);
    if (auto it = memo_.find(key); it != memo_.end()) return it->second.second;
    ex d = differentiate(e);
    memo_.emplace(key, std::make_pair(e, d));
    return d;
  }

 private:
  ex differentiate(const ex& e) {
    if (GiNaC::is_a<GiNaC::add>(e)) {
      GiNaC::exvector terms;
      for (std::size_t i = 0; i < e.nops(); ++i) {
        ex d = (*this)(e.op(i));
        if (!d.is_zero()) terms.push_back(d);
      }
      return GiNaC::add(terms);
    }
    if (GiNaC::is_a<GiNaC::mul>(e)) {
      // Product rule: each factor in turn replaced by its derivative.
      GiNaC::exvector factors;
      for (std::size_t i = 0; i < e.nops(); ++i) factors.push_back(e.op(i));
      GiNaC::exvector terms;
      for (std::size_t i = 0; i < factors.size(); ++i) {
        ex d = (*this)(factors[i]);
        if (d.is_zero()) continue;
        GiNaC::exvector product = factors;
        product[i] = d;
        terms.push_back(GiNaC::mul(product));
      }
      return GiNaC::add(terms);
    }
    if (GiNaC::is_a<GiNaC::power>(e)) {
      const ex& basis = e.op(0);
      const ex& exponent = e.op(1);
      const ex db = (*this)(basis);
      if (GiNaC::is_a<GiNaC::numeric>(exponent) || !exponent.has(s_)) {
        if (db.is_zero()) return 0;
        return exponent * GiNaC::pow(basis, exponent - 1) * db;  // D b^r = r b^(r-1) Db
      }
      // D b^x = b^x (Dx log b + x Db / b)
      return e * ((*this)(exponent)*GiNaC::log(basis) + exponent * db / basis);
    }
    if (GiNaC::is_a<GiNaC::function>(e)) {
      if (e.nops() == 1) {
        const ex& a = e.op(0);
        const ex da = (*this)(a);
        if (da.is_zero()) return 0;
        if (const auto outer = elementary(e, a)) return *outer * da;
      } else if (is_ex_the_function(e, GiNaC::atan2)) {
        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
        const ex& y = e.op(0);
        const ex& x = e.op(1);
        const ex dy = (*this)(y), dx = (*this)(x);
        if (dy.is_zero() && dx.is_zero()) return 0;
        return (x * dy - y * dx) / (GiNaC::pow(x, 2) + GiNaC::pow(y, 2));
      }
    }
    return e.diff(s_);  // anything else (abs, ...): GiNaC's own rules
  }

  // f'(a) for the elementary functions of the model format, or nothing.
  static std::optional<ex> elementary(const ex& f, const ex& a) {
    if (is_ex_the_function(f, GiNaC::sin)) return GiNaC::cos(a);
    if (is_ex_the_function(f, GiNaC::cos)) return -GiNaC::sin(a);
    if (is_ex_the_function(f, GiNaC::tan)) return 1 + GiNaC::pow(GiNaC::tan(a), 2);
    if (is_ex_the_function(f, GiNaC::exp)) return GiNaC::exp(a);
    if (is_ex_the_function(f, GiNaC::log)) return 1 / a;
    if (is_ex_the_function(f, GiNaC::asin)) return 1 / GiNaC::sqrt(1 - GiNaC::pow(a, 2));
    if (is_ex_the_function(f, GiNaC::acos)) return -1 / GiNaC::sqrt(1 - GiNaC::pow(a, 2));
    if (is_ex_the_function(f, GiNaC::atan)) return 1 / (1 + GiNaC::pow(a, 2));
    if (is_ex_the_function(f, GiNaC::sinh)) return GiNaC::cosh(a);
    if (is_ex_the_function(f, GiNaC::cosh)) return GiNaC::sinh(a);
    if (is_ex_the_function(f, GiNaC::tanh)) return 1 - GiNaC::pow(GiNaC::tanh(a), 2);
    return std::nullopt;
  }

  const GiNaC::symbol& s_;
  // Keyed by node; the entry holds the node too, so that its address cannot be reused by a
  // temporary (mul's factors are rebuilt by op()) while the memo lives.
  std::unordered_map<const GiNaC::basic*, std::pair<ex, ex>> memo_;
};

}  // namespace

GiNaC::ex derivative(const GiNaC::ex& e, const GiNaC::symbol& s) {
  return Differentiator(s)(e);
}

}  // namespace pfgen
