#include "pfgen/symbolic/canonical_print.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

namespace pfgen {

using GiNaC::ex;

namespace {

struct Printed {
  bool negative = false;
  std::string text;  // without the leading sign
};

Printed print(const ex& e);

std::string print_number(const GiNaC::numeric& n) {
  if (n.is_rational()) {
    std::ostringstream s;
    s << n;  // integers and p/q, exact
    return s.str();
  }
  return fmt::format("{}", n.to_double());
}

// The terms of a sum sorted by their text. A sum is "leading negative" when its first
// sorted term is negative; a product or an odd function may then absorb the sign.
std::vector<Printed> sorted_terms(const ex& e) {
  std::vector<Printed> terms;
  for (std::size_t i = 0; i < e.nops(); ++i) terms.push_back(print(e.op(i)));
  std::sort(terms.begin(), terms.end(), [](const Printed& a, const Printed& b) {
    return a.text != b.text ? a.text < b.text : a.negative < b.negative;
  });
  return terms;
}

bool sum_leading_negative(const ex& e) {
  const auto terms = sorted_terms(e);
  return !terms.empty() && terms.front().negative;
}

// The sum's text, negated when `flip`.
std::string sum_text(const ex& e, bool flip) {
  std::string text;
  const auto terms = sorted_terms(e);
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const bool neg = terms[i].negative != flip;
    text += (neg ? "-" : (i == 0 ? "" : "+")) + terms[i].text;
  }
  return text;
}

bool is_negative_argument(const ex& e) {
  if (GiNaC::is_a<GiNaC::add>(e)) return sum_leading_negative(e);
  return print(e).negative;
}

bool is_odd_function(const std::string& name) {
  return name == "sin" || name == "tan" || name == "asin" || name == "atan" || name == "sinh" ||
         name == "tanh";
}

bool is_even_function(const std::string& name) {
  return name == "cos" || name == "cosh" || name == "abs";
}

// A factor as it appears inside a product; may flip the product's sign.
std::string factor_text(const ex& f, bool& negative) {
  if (GiNaC::is_a<GiNaC::add>(f)) {
    const bool flip = sum_leading_negative(f);
    if (flip) negative = !negative;
    return "(" + sum_text(f, flip) + ")";
  }
  Printed p = print(f);
  if (p.negative) negative = !negative;
  return p.text;
}

std::string power_text(const ex& base, const ex& exponent, bool& negative) {
  if (exponent.is_equal(GiNaC::numeric(1, 2))) {
    return "sqrt(" + print(base).text + ")";  // sqrt of a negative number is not real anyway
  }
  std::string b;
  if (GiNaC::is_a<GiNaC::add>(base)) {
    const bool integer = GiNaC::is_a<GiNaC::numeric>(exponent) &&
                         GiNaC::ex_to<GiNaC::numeric>(exponent).is_integer();
    const bool flip = integer && sum_leading_negative(base);
    if (flip && GiNaC::ex_to<GiNaC::numeric>(exponent).is_odd()) negative = !negative;
    b = "(" + sum_text(base, flip) + ")";
  } else if (GiNaC::is_a<GiNaC::symbol>(base) || GiNaC::is_a<GiNaC::function>(base) ||
             GiNaC::is_a<GiNaC::constant>(base)) {
    Printed p = print(base);
    if (p.negative) negative = !negative;
    b = p.text;
  } else {
    Printed p = print(base);
    b = "(" + std::string(p.negative ? "-" : "") + p.text + ")";
  }
  std::string x;
  if (GiNaC::is_a<GiNaC::numeric>(exponent) &&
      GiNaC::ex_to<GiNaC::numeric>(exponent).is_integer()) {
    x = print_number(GiNaC::ex_to<GiNaC::numeric>(exponent));
  } else {
    Printed p = print(exponent);
    x = "(" + std::string(p.negative ? "-" : "") + p.text + ")";
  }
  return b + "^" + x;
}

Printed print_product(const std::vector<ex>& operands) {
  GiNaC::numeric coefficient = 1;
  std::vector<ex> numerator, denominator;
  for (const ex& f : operands) {
    if (GiNaC::is_a<GiNaC::numeric>(f)) {
      coefficient *= GiNaC::ex_to<GiNaC::numeric>(f);
    } else if (GiNaC::is_a<GiNaC::power>(f) && GiNaC::is_a<GiNaC::numeric>(f.op(1)) &&
               GiNaC::ex_to<GiNaC::numeric>(f.op(1)).is_negative()) {
      const GiNaC::numeric n = -GiNaC::ex_to<GiNaC::numeric>(f.op(1));
      denominator.push_back(n.is_equal(1) ? f.op(0) : GiNaC::pow(f.op(0), n));
    } else {
      numerator.push_back(f);
    }
  }
  bool negative = coefficient.is_negative();
  coefficient = GiNaC::abs(coefficient);
  auto texts = [&](const std::vector<ex>& fs) {
    std::vector<std::string> t;
    for (const ex& f : fs) {
      if (GiNaC::is_a<GiNaC::power>(f)) {
        t.push_back(power_text(f.op(0), f.op(1), negative));
      } else {
        t.push_back(factor_text(f, negative));
      }
    }
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<std::string> num = texts(numerator), den = texts(denominator);
  const GiNaC::numeric cn = coefficient.numer(), cd = coefficient.denom();
  if (!cn.is_equal(1) || num.empty()) num.insert(num.begin(), print_number(cn));
  if (!cd.is_equal(1)) den.insert(den.begin(), print_number(cd));
  Printed p;
  p.negative = negative;
  for (std::size_t i = 0; i < num.size(); ++i) p.text += (i ? "*" : "") + num[i];
  if (!den.empty()) {
    std::string d;
    for (std::size_t i = 0; i < den.size(); ++i) d += (i ? "*" : "") + den[i];
    p.text += den.size() > 1 ? "/(" + d + ")" : "/" + d;
  }
  return p;
}

Printed print(const ex& e) {
  if (GiNaC::is_a<GiNaC::numeric>(e)) {
    const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(e);
    if (n.is_rational()) return print_product({e});
    return Printed{n.to_double() < 0, print_number(GiNaC::abs(n))};
  }
  if (GiNaC::is_a<GiNaC::symbol>(e))
    return Printed{false, GiNaC::ex_to<GiNaC::symbol>(e).get_name()};
  if (GiNaC::is_a<GiNaC::constant>(e)) return Printed{false, "Pi"};
  if (GiNaC::is_a<GiNaC::add>(e)) return Printed{false, sum_text(e, false)};
  if (GiNaC::is_a<GiNaC::mul>(e)) {
    std::vector<ex> ops;
    for (std::size_t i = 0; i < e.nops(); ++i) ops.push_back(e.op(i));
    return print_product(ops);
  }
  if (GiNaC::is_a<GiNaC::power>(e)) {
    if (GiNaC::is_a<GiNaC::numeric>(e.op(1)) &&
        GiNaC::ex_to<GiNaC::numeric>(e.op(1)).is_negative()) {
      return print_product({e});
    }
    Printed p;
    p.text = power_text(e.op(0), e.op(1), p.negative);
    return p;
  }
  if (GiNaC::is_a<GiNaC::function>(e)) {
    const std::string name = GiNaC::ex_to<GiNaC::function>(e).get_name();
    Printed p;
    std::vector<std::string> args;
    if (e.nops() == 1 && (is_odd_function(name) || is_even_function(name)) &&
        is_negative_argument(e.op(0))) {
      p.negative = is_odd_function(name);
      args.push_back(GiNaC::is_a<GiNaC::add>(e.op(0)) ? sum_text(e.op(0), true)
                                                      : print(e.op(0)).text);
    } else {
      for (std::size_t i = 0; i < e.nops(); ++i) {
        Printed a = print(e.op(i));
        args.push_back((a.negative ? "-" : "") + a.text);
      }
    }
    p.text = name + "(";
    for (std::size_t i = 0; i < args.size(); ++i) p.text += (i ? "," : "") + args[i];
    p.text += ")";
    return p;
  }
  std::ostringstream s;
  s << e;
  return Printed{false, s.str()};
}

}  // namespace

std::string canonical_string(const ex& e) {
  Printed p = print(e);
  return (p.negative ? "-" : "") + p.text;
}

}  // namespace pfgen
