#include "pfgen/model/exact_double.hpp"

#include <fmt/format.h>

#include <cfloat>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {
namespace {

using GiNaC::numeric;

numeric power_of_two(long k) {
  return numeric(2).power(numeric(k));
}

// floor(log10(x)) for a rational x > 0, exactly.
long decimal_exponent(const numeric& x) {
  long e = 0;
  if (x.is_rational()) {
    const long bits = x.numer().int_length() - x.denom().int_length();
    e = static_cast<long>(std::floor(static_cast<double>(bits) * 0.30102999566398120));
  } else {
    e = static_cast<long>(std::floor(GiNaC::log(x).to_double() / std::log(10.0)));
  }
  const auto ten_to = [](long k) { return numeric(10).power(numeric(k)); };
  while (ten_to(e) > x) --e;
  while (ten_to(e + 1) <= x) ++e;
  return e;
}

}  // namespace

RangeError::RangeError(const std::string& value, bool overflow, const char* type)
    : std::runtime_error(
          fmt::format("{} is {} {}'s range", value, overflow ? "beyond" : "below", type)),
      value_(value),
      overflow_(overflow),
      type_(type) {}

double exact_to_double(const numeric& n) {
  if (!n.is_real()) throw InternalError("complex number where a real one is needed");
  if (n.is_zero()) return 0.0;
  if (!n.is_rational()) {
    // A floating-point number from precise_value: its precision far exceeds double's.
    if (!in_double_range(n)) throw RangeError(approximate_text(n), GiNaC::abs(n) > 1);
    return checked_value(n.to_double());
  }
  if (!in_double_range(n)) throw RangeError(approximate_text(n), GiNaC::abs(n) > 1);
  const bool negative = n.is_negative();
  const numeric a = GiNaC::abs(n.numer()), b = n.denom();
  // q = floor(|n| 2^s) has 54 or 55 bits; its top 53 bits are the mantissa, the rest and
  // the remainder decide the rounding.
  const long s = 54 - (a.int_length() - b.int_length());
  const numeric scaled_a = s > 0 ? a * power_of_two(s) : a;
  const numeric scaled_b = s < 0 ? b * power_of_two(-s) : b;
  const numeric q = GiNaC::iquo(scaled_a, scaled_b);
  const bool inexact = !GiNaC::irem(scaled_a, scaled_b).is_zero();
  const long drop = q.int_length() - 53;
  const numeric unit = power_of_two(drop);
  numeric mantissa = GiNaC::iquo(q, unit);
  const numeric rest = q - mantissa * unit, half = unit / 2;
  if (rest > half || (rest == half && (inexact || GiNaC::irem(mantissa, 2) == 1))) {
    mantissa += 1;
  }
  // mantissa <= 2^53 is exact in a double, and so is the scaling by a power of two.
  const double value = std::ldexp(mantissa.to_double(), static_cast<int>(drop - s));
  return checked_value(negative ? -value : value);
}

bool in_double_range(const numeric& n) {
  if (n.is_zero()) return true;
  if (!n.is_real()) return false;
  const numeric m = GiNaC::abs(n);
  // The largest double is (2 - 2^-52) 2^1023; values up to half an ulp above it round
  // down to it, but nothing that large is worth the subtlety.
  static const numeric largest = (2 - power_of_two(-52)) * power_of_two(1023);
  static const numeric smallest = power_of_two(-1022);
  return m <= largest && m >= smallest;
}

double checked_product(double a, double b) {
  const double r = a * b;
  if (a == 0.0 || b == 0.0 || !std::isfinite(a) || !std::isfinite(b)) return r;
  if (!std::isfinite(r) || !std::isnormal(r)) {
    throw RangeError(fmt::format("{:.3g} * {:.3g}", a, b), !std::isfinite(r));
  }
  return r;
}

double checked_quotient(double a, double b) {
  const double r = a / b;
  if (a == 0.0 || !std::isfinite(a) || !std::isfinite(b)) return r;
  if (!std::isfinite(r) || !std::isnormal(r)) {
    throw RangeError(fmt::format("{:.3g} / {:.3g}", a, b), !std::isfinite(r));
  }
  return r;
}

double checked_value(double v, const char* type) {
  const bool is_float = std::string_view(type) == "float";
  const double largest = is_float ? FLT_MAX : DBL_MAX;
  const double smallest = is_float ? FLT_MIN : DBL_MIN;
  const double m = std::abs(v);
  if (v == 0.0 || (m >= smallest && m <= largest)) return v;
  throw RangeError(fmt::format("{:.3g}", v), !(m < smallest), type);
}

numeric precise_value(const GiNaC::ex& constant) {
  if (GiNaC::is_a<numeric>(constant)) {
    const numeric& n = GiNaC::ex_to<numeric>(constant);
    if (!n.is_real()) throw std::domain_error("is not a real number");
    return n;
  }
  // Digits is GiNaC's global precision; restored however this ends.
  struct Precision {
    long saved = GiNaC::Digits;
    ~Precision() { GiNaC::Digits = saved; }
  } precision;
  std::optional<numeric> previous;
  for (long digits = 50; digits <= 3200; digits *= 2) {
    GiNaC::Digits = digits;
    const GiNaC::ex v = GiNaC::evalf(constant);
    if (!GiNaC::is_a<numeric>(v)) throw std::domain_error("cannot be evaluated to a number");
    const numeric n = GiNaC::ex_to<numeric>(v);
    if (!n.is_real()) {
      // A tiny imaginary part at one precision may be rounding: decide at the next.
      if (GiNaC::abs(n.imag()) > GiNaC::abs(n.real()) * numeric(1, 1000000) || digits >= 1600) {
        throw std::domain_error("is not a real number");
      }
      previous.reset();
      continue;
    }
    // Zero agrees with nothing: exp(1e-300) - 1 is exactly 0 at 50 to 200 digits.
    if (previous && !n.is_zero() &&
        GiNaC::abs(n - *previous) <= GiNaC::abs(n) * numeric(1, 10).power(30)) {
      return n;
    }
    previous = n;
  }
  throw std::domain_error("cannot be evaluated accurately (it does not settle within 3200 digits)");
}

double precise_to_double(const GiNaC::ex& constant) {
  return exact_to_double(precise_value(constant));
}

bool symbol_free(const GiNaC::ex& e) {
  if (GiNaC::is_a<GiNaC::symbol>(e)) return false;
  for (std::size_t i = 0; i < e.nops(); ++i) {
    if (!symbol_free(e.op(i))) return false;
  }
  return true;
}

std::string approximate_text(const numeric& n) {
  if (n.is_zero()) return "0";
  const numeric m = GiNaC::abs(n);
  const long e = decimal_exponent(m);
  const double lead = (m / numeric(10).power(numeric(e))).to_double();  // in [1, 10)
  return fmt::format("{}{:.3g}e{}", n.is_negative() ? "-" : "", lead, e);
}

}  // namespace pfgen
