// The one gate for text that comes from the user (a description, a file path, a TOML key)
// and leaves pfgen in emitted C++, a Markdown report, a diagnostic or a terminal.
//
// Such text must not be able to change what it lands in: a newline ends a `//` comment
// and starts live code, a trailing backslash or `??/` continues a comment onto the next
// line, a bidirectional control (U+202E, "Trojan Source") makes code read differently
// from how it compiles, ESC sequences drive terminals, and a newline in a diagnostic
// forges a `file:1:1: error:` line that editors and CI parse.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace pfgen {

// A character that display_text would rewrite: its byte offset and what it is
// ("byte 0x1B (a control character)", "U+202E (a bidirectional control)", ...).
struct UnsafeCharacter {
  std::size_t offset = 0;
  std::string what;
};

// The first control character, invalid UTF-8 byte or invisible formatting character
// (bidirectional controls, line separators, zero-width characters, U+FEFF) of `text`;
// `allow_whitespace` lets tab and newline pass.
std::optional<UnsafeCharacter> find_unsafe_character(std::string_view text,
                                                     bool allow_whitespace = false);

// `text` as one line that is inert wherever it is placed: printable ASCII and printable
// non-ASCII UTF-8 are kept; every character find_unsafe_character reports is shown as
// <0x1B> (a byte) or <U+202E> (a code point); trigraph sequences (`??/`) and a final
// backslash are shown as <0x3F> and <0x5C>.
std::string display_text(std::string_view text);

// Runs of tab, newline and space become one space, then display_text: free text such as a
// model's description, on one line.
std::string one_line(std::string_view text);

// one_line, with every character that Markdown, HTML or the report's LaTeX math would
// interpret escaped, so that the text renders literally.
std::string markdown_text(std::string_view text);

}  // namespace pfgen
