#include "pfgen/common/text_safety.hpp"

#include <fmt/format.h>

#include <cstdint>

namespace pfgen {
namespace {

// One decoded character of a UTF-8 string: its code point, or `valid == false` for a byte
// that does not start a well-formed sequence (RFC 3629: no overlong forms, no surrogates,
// nothing above U+10FFFF).
struct Decoded {
  std::uint32_t code = 0;
  std::size_t length = 1;
  bool valid = false;
};

Decoded decode(std::string_view text, std::size_t at) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[at + i]); };
  const unsigned char b0 = byte(0);
  if (b0 < 0x80) return {b0, 1, true};
  std::size_t length = 0;
  std::uint32_t code = 0;
  unsigned char low = 0x80, high = 0xBF;  // allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
    code = b0 & 0x1Fu;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    code = b0 & 0x0Fu;
    if (b0 == 0xE0) low = 0xA0;   // overlong
    if (b0 == 0xED) high = 0x9F;  // surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    code = b0 & 0x07u;
    if (b0 == 0xF0) low = 0x90;   // overlong
    if (b0 == 0xF4) high = 0x8F;  // above U+10FFFF
  } else {
    return {b0, 1, false};
  }
  if (at + length > text.size()) return {b0, 1, false};
  for (std::size_t i = 1; i < length; ++i) {
    const unsigned char b = byte(i);
    const unsigned char lo = i == 1 ? low : 0x80, hi = i == 1 ? high : 0xBF;
    if (b < lo || b > hi) return {b0, 1, false};
    code = (code << 6) | (b & 0x3Fu);
  }
  return {code, length, true};
}

// Why a well-formed code point may not pass, or nullptr.
const char* unsafe_kind(std::uint32_t c, bool allow_whitespace) {
  if (c < 0x20 || c == 0x7F) {
    if (allow_whitespace && (c == '\t' || c == '\n')) return nullptr;
    return "a control character";
  }
  if (c >= 0x80 && c <= 0x9F) return "a control character";
  if (c == 0x061C || c == 0x200E || c == 0x200F || (c >= 0x202A && c <= 0x202E) ||
      (c >= 0x2066 && c <= 0x2069)) {
    return "a bidirectional control";
  }
  if (c == 0x2028 || c == 0x2029) return "a line separator";
  // Unicode's default-ignorable code points (DerivedCoreProperties.txt): they render as
  // nothing, so text holding them reads differently from what it is.
  if (c == 0x00AD || c == 0x034F || (c >= 0x115F && c <= 0x1160) || (c >= 0x17B4 && c <= 0x17B5) ||
      (c >= 0x180B && c <= 0x180F) || (c >= 0x200B && c <= 0x200D) ||
      (c >= 0x2060 && c <= 0x206F) || c == 0x3164 || (c >= 0xFE00 && c <= 0xFE0F) || c == 0xFEFF ||
      c == 0xFFA0 || (c >= 0xFFF0 && c <= 0xFFFB) || (c >= 0x1BCA0 && c <= 0x1BCA3) ||
      (c >= 0x1D173 && c <= 0x1D17A) || (c >= 0xE0000 && c <= 0xE0FFF)) {
    return "an invisible formatting character";
  }
  return nullptr;
}

bool is_trigraph_end(char c) {
  return c == '=' || c == '/' || c == '\'' || c == '(' || c == ')' || c == '!' || c == '<' ||
         c == '>' || c == '-';
}

}  // namespace

std::optional<UnsafeCharacter> find_unsafe_character(std::string_view text, bool allow_whitespace) {
  for (std::size_t at = 0; at < text.size();) {
    const Decoded d = decode(text, at);
    if (!d.valid) {
      return UnsafeCharacter{at, fmt::format("byte 0x{:02X} (not valid UTF-8)", d.code)};
    }
    if (const char* kind = unsafe_kind(d.code, allow_whitespace)) {
      return UnsafeCharacter{at, d.code < 0x80 ? fmt::format("byte 0x{:02X} ({})", d.code, kind)
                                               : fmt::format("U+{:04X} ({})", d.code, kind)};
    }
    at += d.length;
  }
  return std::nullopt;
}

std::string display_text(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t at = 0; at < text.size();) {
    const Decoded d = decode(text, at);
    if (!d.valid || (d.code < 0x80 && unsafe_kind(d.code, false))) {
      out += fmt::format("<0x{:02X}>", d.code);
    } else if (unsafe_kind(d.code, false)) {
      out += fmt::format("<U+{:04X}>", d.code);
    } else if (d.code == '?' && at + 2 < text.size() && text[at + 1] == '?' &&
               is_trigraph_end(text[at + 2])) {
      out += "?<0x3F>";  // ??/ would be a backslash (and ??= a #) to a trigraph-aware reader
      at += 2;
      continue;
    } else if (d.code == '\\' && at + 1 == text.size()) {
      out += "<0x5C>";  // a final backslash would join the next line to a // comment
    } else {
      out.append(text.substr(at, d.length));
    }
    at += d.length;
  }
  return out;
}

std::string one_line(std::string_view text) {
  std::string collapsed;
  bool space = false;
  for (char c : text) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      space = true;
      continue;
    }
    if (space && !collapsed.empty()) collapsed += ' ';
    space = false;
    collapsed += c;
  }
  return display_text(collapsed);
}

std::string markdown_text(std::string_view text) {
  std::string out;
  for (char c : one_line(text)) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      default:
        // Every other ASCII punctuation character may be backslash-escaped in CommonMark;
        // escaping all of them keeps headings, fences, emphasis, links, tables and $ math
        // from starting inside the text.
        // Parentheses stay: escaped, \( would open math for MathJax-style renderers.
        if (std::string_view("\\`*_{}[]#+-.!|~$^").find(c) != std::string_view::npos) {
          out += '\\';
        }
        out += c;
    }
  }
  return out;
}

}  // namespace pfgen
