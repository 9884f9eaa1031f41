// Parser for the model format's expressions, building GiNaC expressions.
//
// Every number, as written and as folded by an operator (1e200*1e200), must be 0 or lie in
// double's normal range (exact_double.hpp); anything else is a positioned range error.
//
// GiNaC's own parser is not used: it mis-reads a sign after a binary operator
// (`a*-b+c` becomes a*(c-b)), turns decimals into inexact floats, treats `I` as the
// imaginary unit, creates unknown names silently and reports no usable column. This
// precedence-climbing parser gives `^` right associativity above unary minus, keeps
// decimals exact, allows only declared names and a fixed function list, limits nesting
// depth and exponents, and reports every error with its column.
#pragma once

#include <ginac/ginac.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pfgen/common/diagnostics.hpp"

namespace pfgen {

inline constexpr int kMaxNestingDepth = 256;
inline constexpr std::size_t kMaxExpressionLength = std::size_t{1} << 20;  // 1 MiB
inline constexpr int kMaxExponent = 100;  // largest |n| of a numeric exponent

enum class NameKind : unsigned {
  kParameter = 1u << 0,
  kCoordinate = 1u << 1,
  kVelocity = 1u << 2,
  kInput = 1u << 3,
  kOutput = 1u << 4,
  kCurveParameter = 1u << 5,
};

constexpr unsigned operator|(NameKind a, NameKind b) {
  return static_cast<unsigned>(a) | static_cast<unsigned>(b);
}
constexpr unsigned operator|(unsigned a, NameKind b) {
  return a | static_cast<unsigned>(b);
}

// The word a diagnostic uses for a kind of name ("velocity", "input", ...).
const char* name_kind_word(NameKind kind);

// Names an expression may refer to.
class Scope {
 public:
  struct Entry {
    GiNaC::ex value;
    NameKind kind;
  };
  void add(const std::string& name, const GiNaC::ex& value, NameKind kind) {
    entries_[name] = Entry{value, kind};
  }
  const Entry* find(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? nullptr : &it->second;
  }

 private:
  std::map<std::string, Entry> entries_;
};

// A number written in a model file, and where.
struct NumberSite {
  GiNaC::numeric magnitude;  // |value|, exact
  std::string text;          // as written
  SourcePos pos;
  std::string where;
};

// The non-zero numbers of smallest and of largest magnitude a model writes: where a range
// error of the derivation (a coefficient double cannot hold, exact_double.hpp) is reported.
struct NumberExtremes {
  std::optional<NumberSite> smallest, largest;
  void note(const NumberSite& site);
};

// Where an expression sits and which kinds of names it may use.
struct ExpressionContext {
  std::string where;                  // e.g. "[output].y[0]"
  unsigned allowed = 0;               // bitmask of NameKind
  std::string allowed_text;           // e.g. "coordinates and parameters"
  NumberExtremes* numbers = nullptr;  // noted when given
};

// The text of an expression and where it starts in the file. With exact_columns the
// text is a single-line TOML string without escapes, so character k of the text is at
// column pos.column + 1 + k; otherwise every error is reported at pos.
struct ExpressionText {
  std::string text;
  SourcePos pos;
  bool exact_columns = false;
  // The file position of every byte of `text` (and one past its end) when they are known: a
  // string without escapes, on one line or several. Empty otherwise (errors are then at
  // `pos`, or at `pos` plus the offset with exact_columns).
  std::vector<SourcePos> positions;
};

// Parses one expression; on failure reports one positioned error and returns nullopt.
std::optional<GiNaC::ex> parse_expression(const ExpressionText& source, const Scope& scope,
                                          const ExpressionContext& context,
                                          Diagnostics& diagnostics);

// Names the expression language reserves (the constant and the functions).
bool is_reserved_expression_name(const std::string& name);

}  // namespace pfgen
