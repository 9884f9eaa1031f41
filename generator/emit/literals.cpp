#include "pfgen/emit/literals.hpp"

#include <charconv>
#include <string>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/model/exact_double.hpp"

namespace pfgen {

std::string format_literal(double value, bool use_float) {
  // A literal the scalar type cannot hold (a float beyond 3.4e38, or one that would flush
  // to zero or be subnormal) is a range error of the model, never an inf or a lost term.
  checked_value(value, use_float ? "float" : "double");
  char buffer[64];
  // A float literal is printed from the double (the nearest to the model's exact value),
  // and the compiler rounds that decimal to float once: printing the float instead would
  // round twice (1.0000000596046448 would become 1.0f, not the nearest float 1.0000001f).
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string s(buffer, r.ptr);
  if (s == "inf" || s == "-inf" || s == "nan") throw InternalError("non-finite literal");
  if (s.find_first_of(".e") == std::string::npos) {
    s += ".0";
  } else if (s.find('.') == std::string::npos) {
    s.insert(s.find('e'), ".0");
  }
  return use_float ? s + "f" : s;
}

}  // namespace pfgen
