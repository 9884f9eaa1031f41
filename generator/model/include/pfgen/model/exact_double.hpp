// Exact numbers into doubles, without silent rounding to a wrong value.
//
// The model's numbers are exact rationals (0.32 is 8/25) and stay exact through the
// derivation; emitted code and pfgen's own evaluation compute in double. A conversion
// must give the double nearest to the exact value, and a value that double cannot hold
// (beyond the largest double, or so small that it would be subnormal or flush to zero
// and drop its term) must stop generation with a range error, not become inf or 0.
// CLN's own conversion returns 0 for anything below the smallest normal double.
#pragma once

#include <ginac/ginac.h>

#include <stdexcept>
#include <string>

namespace pfgen {

inline constexpr double kSmallestNormal = 2.2250738585072014e-308;
inline constexpr double kLargestDouble = 1.7976931348623157e308;

// A value the emitted code's scalar type cannot represent.
class RangeError : public std::runtime_error {
 public:
  RangeError(const std::string& value, bool overflow, const char* type = "double");
  const std::string& value() const { return value_; }  // e.g. "1e-310"
  bool overflow() const { return overflow_; }
  const std::string& type() const { return type_; }

 private:
  std::string value_;
  bool overflow_;
  std::string type_;
};

// The double nearest to the real number `n` (for a rational: correctly rounded, ties to
// even). Throws RangeError when n != 0 lies outside [kSmallestNormal, kLargestDouble] in
// magnitude. Complex numbers are an InternalError.
double exact_to_double(const GiNaC::numeric& n);

// True when `n` is 0 or its magnitude lies in double's normal range.
bool in_double_range(const GiNaC::numeric& n);

// a * b, or RangeError when both are non-zero and finite but the product is not a normal
// finite double (pfgen folds coefficients in double while lowering; see ir.cpp).
double checked_product(double a, double b);
// a / b, with the same checks (b != 0).
double checked_quotient(double a, double b);

// `v` when it is 0 or normal and finite; RangeError otherwise. `type` names the scalar
// type the value must fit ("double", or "float" for --scalar float literals).
double checked_value(double v, const char* type = "double");

// The value of an expression without symbols (sin(1e100), exp(-800), sqrt(2), Pi/2): exact
// where it is rational, otherwise evaluated with doubling precision (from 50 digits) until
// two evaluations agree to 30 digits, so that argument reduction and cancellation
// (exp(1e-300) - 1) cannot give a wrong value. Throws std::domain_error when the value is
// not real or does not settle within 3200 digits.
GiNaC::numeric precise_value(const GiNaC::ex& constant);
// precise_value as the nearest double: RangeError outside double's range (exp(-800)).
double precise_to_double(const GiNaC::ex& constant);

// True when `e` contains no symbol (a constant expression).
bool symbol_free(const GiNaC::ex& e);

// About three significant digits of `n` for messages ("1e-310", "3.33e+400"), for any
// magnitude (no conversion to double, which could not hold it).
std::string approximate_text(const GiNaC::numeric& n);

}  // namespace pfgen
