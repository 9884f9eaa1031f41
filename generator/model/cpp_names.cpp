#include "pfgen/model/cpp_names.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <set>
#include <string_view>

namespace pfgen {
namespace {

#include "reserved_names.inc"

const std::set<std::string_view>& cpp_keywords() {
  static const std::set<std::string_view> words = {
      "alignas",       "alignof",     "and",
      "and_eq",        "asm",         "auto",
      "bitand",        "bitor",       "bool",
      "break",         "case",        "catch",
      "char",          "char8_t",     "char16_t",
      "char32_t",      "class",       "compl",
      "concept",       "const",       "consteval",
      "constexpr",     "constinit",   "const_cast",
      "continue",      "co_await",    "co_return",
      "co_yield",      "decltype",    "default",
      "delete",        "do",          "double",
      "dynamic_cast",  "else",        "enum",
      "explicit",      "export",      "extern",
      "false",         "float",       "for",
      "friend",        "goto",        "if",
      "inline",        "int",         "long",
      "mutable",       "namespace",   "new",
      "noexcept",      "not",         "not_eq",
      "nullptr",       "operator",    "or",
      "or_eq",         "private",     "protected",
      "public",        "register",    "reinterpret_cast",
      "requires",      "return",      "short",
      "signed",        "sizeof",      "static",
      "static_assert", "static_cast", "struct",
      "switch",        "template",    "this",
      "thread_local",  "throw",       "true",
      "try",           "typedef",     "typeid",
      "typename",      "union",       "unsigned",
      "using",         "virtual",     "void",
      "volatile",      "wchar_t",     "while",
      "xor",           "xor_eq",      "std"};
  return words;
}

template <std::size_t N>
bool contains(const char* const (&sorted)[N], const std::string& name) {
  return std::binary_search(std::begin(sorted), std::end(sorted), name,
                            [](std::string_view a, std::string_view b) { return a < b; });
}

// Names the emitted header and source declare in the model's namespace, and the global
// names of its self-test (the runner's main, the namespace of everything else).
bool is_emitted_name(const std::string& name, NameUse use) {
  static const std::set<std::string_view> in_namespace = {"Params", "Status"};
  static const std::set<std::string_view> global = {"main", "pfgen_self_test"};
  return in_namespace.count(name) > 0 || (use == NameUse::kNamespace && global.count(name) > 0);
}

}  // namespace

bool is_identifier(const std::string& name) {
  if (name.empty()) return false;
  if (!(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

bool is_reserved_cpp_name(const std::string& name) {
  if (cpp_keywords().count(name)) return true;
  if (name.size() >= 2 && name[0] == '_' && std::isupper(static_cast<unsigned char>(name[1]))) {
    return true;
  }
  return name.find("__") != std::string::npos;
}

bool is_header_macro(const std::string& name) {
  return contains(kHeaderMacros, name);
}

std::optional<std::string> unusable_name_reason(const std::string& name, NameUse use) {
  if (name.size() > kMaxNameLength) {
    return fmt::format("{} characters long; names may have at most {}", name.size(),
                       kMaxNameLength);
  }
  if (is_reserved_cpp_name(name)) return std::string("a reserved C++ name");
  if (use == NameUse::kNamespace && name[0] == '_') {
    // The standard reserves them at global scope; newlib and glibc use them (_reent,
    // _tolower).
    return std::string("reserved at global scope (it begins with an underscore)");
  }
  if (is_emitted_name(name, use)) return std::string("reserved by the emitted code");
  if (use == NameUse::kUnemitted) return std::nullopt;
  if (is_header_macro(name)) {
    return std::string(
        "a macro of the C or C++ standard headers or of the compiler (the emitted code would not "
        "compile)");
  }
  if (use == NameUse::kNamespace && contains(kGlobalNames, name)) {
    return std::string(
        "declared at global scope by the C or C++ library (the emitted namespace would clash "
        "with it)");
  }
  return std::nullopt;
}

}  // namespace pfgen
