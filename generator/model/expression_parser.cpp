#include "pfgen/model/expression_parser.hpp"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

#include "pfgen/model/exact_double.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

struct FunctionInfo {
  int arity;
  std::function<ex(const std::vector<ex>&)> build;
};

const std::map<std::string, FunctionInfo>& function_table() {
  static const std::map<std::string, FunctionInfo> table = {
      {"sin", {1, [](const std::vector<ex>& a) { return GiNaC::sin(a[0]); }}},
      {"cos", {1, [](const std::vector<ex>& a) { return GiNaC::cos(a[0]); }}},
      {"tan", {1, [](const std::vector<ex>& a) { return GiNaC::tan(a[0]); }}},
      {"asin", {1, [](const std::vector<ex>& a) { return GiNaC::asin(a[0]); }}},
      {"acos", {1, [](const std::vector<ex>& a) { return GiNaC::acos(a[0]); }}},
      {"atan", {1, [](const std::vector<ex>& a) { return GiNaC::atan(a[0]); }}},
      {"atan2", {2, [](const std::vector<ex>& a) { return GiNaC::atan2(a[0], a[1]); }}},
      {"sinh", {1, [](const std::vector<ex>& a) { return GiNaC::sinh(a[0]); }}},
      {"cosh", {1, [](const std::vector<ex>& a) { return GiNaC::cosh(a[0]); }}},
      {"tanh", {1, [](const std::vector<ex>& a) { return GiNaC::tanh(a[0]); }}},
      {"exp", {1, [](const std::vector<ex>& a) { return GiNaC::exp(a[0]); }}},
      {"log", {1, [](const std::vector<ex>& a) { return GiNaC::log(a[0]); }}},
      {"sqrt", {1, [](const std::vector<ex>& a) { return GiNaC::sqrt(a[0]); }}},
      {"abs", {1, [](const std::vector<ex>& a) { return GiNaC::abs(a[0]); }}},
  };
  return table;
}

enum class TokenKind { kNumber, kName, kOperator, kEnd, kBad };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string text;
  std::size_t offset = 0;
};

// Thrown inside the parser to unwind to parse_expression, which reports it once.
struct ParseFailure {
  std::size_t offset;
  std::string message;
};

std::string describe(const Token& t) {
  switch (t.kind) {
    case TokenKind::kEnd:
      return "the end of the expression";
    case TokenKind::kBad: {
      const unsigned char c = static_cast<unsigned char>(t.text[0]);
      if (c < 0x20 || c >= 0x7f) return fmt::format("byte 0x{:02X}", c);
      return fmt::format("'{}'", t.text);
    }
    default:
      return fmt::format("'{}'", t.text);
  }
}

class Parser {
 public:
  Parser(const std::string& text, const Scope& scope, const ExpressionContext& context,
         std::function<SourcePos(std::size_t)> position)
      : text_(text), scope_(scope), context_(context), position_(std::move(position)) {
    advance();
  }

  ex parse() {
    ex result = parse_sum();
    if (token_.kind != TokenKind::kEnd) {
      fail(token_.offset, fmt::format("unexpected {} in {}", describe(token_), context_.where));
    }
    return result;
  }

 private:
  [[noreturn]] void fail(std::size_t offset, std::string message) {
    throw ParseFailure{offset, std::move(message)};
  }

  void advance() {
    std::size_t i = pos_;
    while (i < text_.size() &&
           (text_[i] == ' ' || text_[i] == '\t' || text_[i] == '\n' || text_[i] == '\r')) {
      ++i;
    }
    token_ = Token{};
    token_.offset = i;
    if (i >= text_.size()) {
      token_.kind = TokenKind::kEnd;
      pos_ = i;
      return;
    }
    const char c = text_[i];
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && i + 1 < text_.size() &&
         std::isdigit(static_cast<unsigned char>(text_[i + 1])))) {
      std::size_t j = i;
      while (j < text_.size() && std::isdigit(static_cast<unsigned char>(text_[j]))) ++j;
      if (j < text_.size() && text_[j] == '.') {
        ++j;
        while (j < text_.size() && std::isdigit(static_cast<unsigned char>(text_[j]))) ++j;
      }
      if (j < text_.size() && (text_[j] == 'e' || text_[j] == 'E')) {
        std::size_t k = j + 1;
        if (k < text_.size() && (text_[k] == '+' || text_[k] == '-')) ++k;
        if (k < text_.size() && std::isdigit(static_cast<unsigned char>(text_[k]))) {
          while (k < text_.size() && std::isdigit(static_cast<unsigned char>(text_[k]))) ++k;
          j = k;
        }
      }
      token_.kind = TokenKind::kNumber;
      token_.text = text_.substr(i, j - i);
      pos_ = j;
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[j])) || text_[j] == '_')) {
        ++j;
      }
      token_.kind = TokenKind::kName;
      token_.text = text_.substr(i, j - i);
      pos_ = j;
      return;
    }
    static const std::string kOperators = "+-*/^(),";
    token_.text = std::string(1, c);
    token_.kind = kOperators.find(c) != std::string::npos ? TokenKind::kOperator : TokenKind::kBad;
    pos_ = i + 1;
  }

  bool is_op(char c) const { return token_.kind == TokenKind::kOperator && token_.text[0] == c; }

  struct DepthGuard {
    DepthGuard(Parser& p, std::size_t offset) : parser(p) {
      if (++parser.depth_ > kMaxNestingDepth) {
        parser.fail(offset, fmt::format("expression in {} is nested deeper than {} levels",
                                        parser.context_.where, kMaxNestingDepth));
      }
    }
    ~DepthGuard() { --parser.depth_; }
    Parser& parser;
  };

  // Applies a GiNaC operation, turning its exceptions (poles, overflow) into errors; a
  // number it folds must fit in a double.
  template <typename F>
  ex guarded(std::size_t offset, const char* what, F&& f) {
    try {
      ex result = f();
      if (GiNaC::is_a<GiNaC::numeric>(result) && !GiNaC::ex_to<GiNaC::numeric>(result).is_real()) {
        fail(offset, fmt::format("{} in {} gives a number that is not real", what, context_.where));
      }
      if (GiNaC::is_a<GiNaC::numeric>(result) &&
          !in_double_range(GiNaC::ex_to<GiNaC::numeric>(result))) {
        fail(offset, fmt::format("{} in {} gives {}, outside the range of double "
                                 "(magnitude 2.2e-308 to 1.8e308)",
                                 what, context_.where,
                                 approximate_text(GiNaC::ex_to<GiNaC::numeric>(result))));
      }
      return result;
    } catch (const ParseFailure&) {
      throw;
    } catch (const GiNaC::pole_error&) {
      fail(offset,
           fmt::format("{} in {} is undefined (division by zero or a pole)", what, context_.where));
    } catch (const std::exception& e) {
      fail(offset, fmt::format("{} in {} cannot be evaluated: {}", what, context_.where, e.what()));
    }
  }

  // sum := product (('+' | '-') product)*
  ex parse_sum() {
    ex result = parse_product();
    while (is_op('+') || is_op('-')) {
      const bool minus = is_op('-');
      const std::size_t at = token_.offset;
      advance();
      ex rhs = parse_product();
      result = guarded(at, minus ? "'-'" : "'+'",
                       [&] { return minus ? ex(result - rhs) : ex(result + rhs); });
    }
    return result;
  }

  // product := unary (('*' | '/') unary)*
  ex parse_product() {
    ex result = parse_unary();
    while (is_op('*') || is_op('/')) {
      const bool divide = is_op('/');
      const std::size_t at = token_.offset;
      advance();
      if (is_op('*'))
        fail(token_.offset, fmt::format("unexpected '*' in {} (use ^ for powers)", context_.where));
      ex rhs = parse_unary();
      if (divide && rhs.is_zero()) {
        fail(at, fmt::format("division by zero in {}", context_.where));
      }
      result = guarded(at, divide ? "'/'" : "'*'",
                       [&] { return divide ? ex(result / rhs) : ex(result * rhs); });
    }
    return result;
  }

  // unary := ('-' | '+') unary | power.  Unary minus binds looser than '^': -x^2 = -(x^2).
  ex parse_unary() {
    DepthGuard guard(*this, token_.offset);
    if (is_op('-') || is_op('+')) {
      const bool minus = is_op('-');
      advance();
      ex operand = parse_unary();
      return minus ? ex(-operand) : operand;
    }
    return parse_power();
  }

  // power := primary ('^' unary)?   right-associative: x^y^z = x^(y^z); x^-1 is allowed.
  ex parse_power() {
    ex base = parse_primary();
    if (!is_op('^')) return base;
    const std::size_t at = token_.offset;
    advance();
    const std::size_t exponent_at = token_.offset;
    ex exponent = parse_unary();
    check_exponent(base, exponent, exponent_at);
    if (base.is_zero() && GiNaC::is_a<GiNaC::numeric>(exponent) &&
        !GiNaC::ex_to<GiNaC::numeric>(exponent).is_positive()) {
      fail(at, fmt::format("0 raised to a non-positive power in {}", context_.where));
    }
    return guarded(at, "'^'", [&] { return GiNaC::pow(base, exponent); });
  }

  void check_exponent(const ex& base, const ex& exponent, std::size_t at) {
    if (!GiNaC::is_a<GiNaC::numeric>(exponent)) return;
    const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(exponent);
    if (!n.is_rational()) return;
    const GiNaC::numeric magnitude = GiNaC::abs(n);
    if (magnitude > kMaxExponent) {
      fail(at, fmt::format("exponent in {} is too large: its magnitude may be at most {}",
                           context_.where, kMaxExponent));
    }
    // A numeric base is evaluated exactly: bound the size of the resulting number.
    if (GiNaC::is_a<GiNaC::numeric>(base) && GiNaC::ex_to<GiNaC::numeric>(base).is_rational()) {
      const GiNaC::numeric b = GiNaC::ex_to<GiNaC::numeric>(base);
      const long bits = std::max(b.numer().int_length(), b.denom().int_length());
      const double estimate = static_cast<double>(bits) * std::ceil(magnitude.to_double());
      if (estimate > 4096.0) {
        fail(at, fmt::format("number in {} is too large", context_.where));
      }
    }
  }

  ex parse_number() {
    const std::string text = token_.text;
    const std::size_t at = token_.offset;
    advance();
    std::string mantissa;
    long decimals = 0;
    long exponent10 = 0;
    std::size_t i = 0;
    bool after_point = false;
    for (; i < text.size() && text[i] != 'e' && text[i] != 'E'; ++i) {
      if (text[i] == '.') {
        after_point = true;
        continue;
      }
      mantissa += text[i];
      if (after_point) ++decimals;
    }
    if (i < text.size()) {
      const std::string e = text.substr(i + 1);
      if (e.size() > 6) {
        fail(at, fmt::format("number {} in {} is outside the range of double (magnitude "
                             "2.2e-308 to 1.8e308)",
                             text, context_.where));
      }
      exponent10 = std::stol(e);
    }
    // Strip leading zeros so the digit count measures magnitude.
    std::size_t first = mantissa.find_first_not_of('0');
    mantissa = first == std::string::npos ? "0" : mantissa.substr(first);
    if (mantissa == "0") return GiNaC::numeric(0);
    const long magnitude = static_cast<long>(mantissa.size()) - decimals + exponent10;
    const auto out_of_range = [&] {
      fail(at, fmt::format("number {} in {} is outside the range of double (magnitude "
                           "2.2e-308 to 1.8e308)",
                           text, context_.where));
    };
    // A cheap bound first, so that 1e-999999 is not computed exactly.
    if (magnitude > 310 || magnitude < -309 || mantissa.size() > 400) out_of_range();
    GiNaC::numeric value(mantissa.c_str());
    const long shift = exponent10 - decimals;
    if (shift > 0) value = value.mul(GiNaC::numeric(10).power(GiNaC::numeric(shift)));
    if (shift < 0) value = value.div(GiNaC::numeric(10).power(GiNaC::numeric(-shift)));
    if (!in_double_range(value)) out_of_range();
    if (context_.numbers != nullptr) {
      context_.numbers->note(NumberSite{value, text, position_(at), context_.where});
    }
    return value;
  }

  ex parse_primary() {
    if (token_.kind == TokenKind::kNumber) return parse_number();
    if (token_.kind == TokenKind::kName) return parse_name();
    if (is_op('(')) {
      const std::size_t open = token_.offset;
      advance();
      ex inner = parse_sum();
      if (!is_op(')')) {
        fail(token_.kind == TokenKind::kEnd ? open : token_.offset,
             token_.kind == TokenKind::kEnd
                 ? fmt::format("unbalanced '(' in {}", context_.where)
                 : fmt::format("expected ')' in {}, found {}", context_.where, describe(token_)));
      }
      advance();
      return inner;
    }
    if (token_.kind == TokenKind::kBad) {
      fail(token_.offset, fmt::format("unexpected {} in {}", describe(token_), context_.where));
    }
    if (token_.kind == TokenKind::kEnd && token_.offset == 0 &&
        text_.find_first_not_of(" \t\r\n") == std::string::npos) {
      fail(0, fmt::format("empty expression in {}", context_.where));
    }
    fail(token_.offset, fmt::format("expected a number, name or '(' in {}, found {}",
                                    context_.where, describe(token_)));
  }

  ex parse_name() {
    const std::string name = token_.text;
    const std::size_t at = token_.offset;
    advance();
    if (is_op('(')) return parse_call(name, at);
    if (name == "Pi") return GiNaC::Pi;
    if (function_table().count(name)) {
      fail(at,
           fmt::format("function {} in {} needs arguments in parentheses", name, context_.where));
    }
    const Scope::Entry* entry = scope_.find(name);
    if (entry == nullptr) {
      fail(at, fmt::format("unknown name \"{}\" in {}", name, context_.where));
    }
    if ((context_.allowed & static_cast<unsigned>(entry->kind)) == 0) {
      fail(at,
           fmt::format("{} \"{}\" may not appear in {}: it may use only {}",
                       name_kind_word(entry->kind), name, context_.where, context_.allowed_text));
    }
    return entry->value;
  }

  ex parse_call(const std::string& name, std::size_t at) {
    auto it = function_table().find(name);
    if (it == function_table().end()) {
      fail(at, scope_.find(name) != nullptr || name == "Pi"
                   ? fmt::format("\"{}\" in {} is not a function", name, context_.where)
                   : fmt::format("unknown function \"{}\" in {}", name, context_.where));
    }
    advance();  // '('
    std::vector<ex> args;
    if (!is_op(')')) {
      args.push_back(parse_sum());
      while (is_op(',')) {
        advance();
        args.push_back(parse_sum());
      }
    }
    if (!is_op(')')) {
      fail(token_.offset, token_.kind == TokenKind::kEnd
                              ? fmt::format("unbalanced '(' in {}", context_.where)
                              : fmt::format("expected ')' or ',' in {}, found {}", context_.where,
                                            describe(token_)));
    }
    advance();
    if (static_cast<int>(args.size()) != it->second.arity) {
      fail(at,
           fmt::format("function {} takes {} argument{}, {} given in {}", name, it->second.arity,
                       it->second.arity == 1 ? "" : "s", args.size(), context_.where));
    }
    const std::string what = "function " + name;
    return guarded(at, what.c_str(), [&] { return it->second.build(args); });
  }

  const std::string& text_;
  const Scope& scope_;
  const ExpressionContext& context_;
  std::function<SourcePos(std::size_t)> position_;  // file position of a text offset
  std::size_t pos_ = 0;
  Token token_;
  int depth_ = 0;
};

}  // namespace

const char* name_kind_word(NameKind kind) {
  switch (kind) {
    case NameKind::kParameter:
      return "parameter";
    case NameKind::kCoordinate:
      return "coordinate";
    case NameKind::kVelocity:
      return "velocity";
    case NameKind::kInput:
      return "input";
    case NameKind::kOutput:
      return "output";
    case NameKind::kCurveParameter:
      return "curve parameter";
  }
  return "name";
}

void NumberExtremes::note(const NumberSite& site) {
  if (site.magnitude.is_zero()) return;
  if (!smallest || site.magnitude < smallest->magnitude) smallest = site;
  if (!largest || site.magnitude > largest->magnitude) largest = site;
}

bool is_reserved_expression_name(const std::string& name) {
  return name == "Pi" || function_table().count(name) > 0;
}

std::optional<GiNaC::ex> parse_expression(const ExpressionText& source, const Scope& scope,
                                          const ExpressionContext& context,
                                          Diagnostics& diagnostics) {
  auto position_of = [&](std::size_t offset) {
    if (!source.positions.empty()) return source.positions[std::min(offset, source.text.size())];
    SourcePos p = source.pos;
    if (source.exact_columns) p.column += 1 + static_cast<int>(offset);
    return p;
  };
  if (source.text.size() > kMaxExpressionLength) {
    diagnostics.error(source.pos, fmt::format("expression in {} is longer than {} bytes",
                                              context.where, kMaxExpressionLength));
    return std::nullopt;
  }
  try {
    Parser parser(source.text, scope, context, position_of);
    return parser.parse();
  } catch (const ParseFailure& failure) {
    diagnostics.error(position_of(failure.offset), failure.message);
    return std::nullopt;
  }
}

}  // namespace pfgen
