// The one gate for user text that reaches emitted code, reports, diagnostics or terminals
// (issue 14.1-14.4).
#include "pfgen/common/text_safety.hpp"

#include <gtest/gtest.h>

namespace pfgen {
namespace {

TEST(TextSafetyTest, ControlCharactersAndInvalidUtf8AreShownAsBytes) {
  EXPECT_EQ(display_text("ok\nint injected = 42;"), "ok<0x0A>int injected = 42;");
  EXPECT_EQ(display_text("a\rb\x1b[2J\a"), "a<0x0D>b<0x1B>[2J<0x07>");
  EXPECT_EQ(display_text(std::string("nul\0byte", 8)), "nul<0x00>byte");
  EXPECT_EQ(display_text("bad \xff utf8 \xc3"), "bad <0xFF> utf8 <0xC3>");
  EXPECT_EQ(display_text("\xc0\xaf overlong"), "<0xC0><0xAF> overlong");
  EXPECT_EQ(display_text("\xed\xa0\x80 surrogate"), "<0xED><0xA0><0x80> surrogate");
}

TEST(TextSafetyTest, LineContinuationsAndTrigraphsAreDefused) {
  EXPECT_EQ(display_text("trailing \\"), "trailing <0x5C>");
  EXPECT_EQ(display_text("in \\ the middle"), "in \\ the middle");
  EXPECT_EQ(display_text("trigraph ?\?/"), "trigraph ?<0x3F>/");  // ?\? keeps it out of this file
  EXPECT_EQ(display_text("what?? no"), "what?? no");
}

TEST(TextSafetyTest, BidiAndInvisibleCharactersAreShownAsCodePoints) {
  EXPECT_EQ(display_text("a\u202eb"), "a<U+202E>b");
  EXPECT_EQ(display_text("a\u2066b\u2069"), "a<U+2066>b<U+2069>");
  EXPECT_EQ(display_text("a\u200bb\ufeff"), "a<U+200B>b<U+FEFF>");
  EXPECT_EQ(display_text("a\u2028b"), "a<U+2028>b");
  EXPECT_EQ(display_text("\xc2\x85"), "<U+0085>");  // C1 control (NEL)
  // Default-ignorable code points: they render as nothing.
  for (const char* invisible : {"\u00ad", "\u034f", "\u115f", "\u3164", "\uffa0", "\u180e",
                                "\u206a", "\ufe0f", "\U000e0100", "\U0001d173"}) {
    EXPECT_TRUE(find_unsafe_character(invisible)) << invisible;
  }
  // Printable non-ASCII text cannot change how code parses: kept.
  EXPECT_EQ(display_text("Fünf-Gelenk θ ≠ 0"), "Fünf-Gelenk θ ≠ 0");
}

TEST(TextSafetyTest, FindUnsafeCharacterGivesOffsetAndKind) {
  EXPECT_FALSE(find_unsafe_character("plain text, θ"));
  EXPECT_FALSE(find_unsafe_character("two\nlines\tand a tab", true));
  auto bad = find_unsafe_character("ab\u202e", true);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->offset, 2u);
  EXPECT_EQ(bad->what, "U+202E (a bidirectional control)");
  bad = find_unsafe_character("a\nb");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->what, "byte 0x0A (a control character)");
  bad = find_unsafe_character("x\xff");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->offset, 1u);
  EXPECT_EQ(bad->what, "byte 0xFF (not valid UTF-8)");
}

TEST(TextSafetyTest, OneLineCollapsesWhitespace) {
  EXPECT_EQ(one_line("  line one\n\tline two \\\n"), "line one line two <0x5C>");
}

TEST(TextSafetyTest, MarkdownTextRendersLiterally) {
  EXPECT_EQ(markdown_text("<script>alert(1)</script>"), "&lt;script&gt;alert(1)&lt;/script&gt;");
  EXPECT_EQ(markdown_text("# fake heading"), "\\# fake heading");
  EXPECT_EQ(markdown_text("```"), "\\`\\`\\`");
  EXPECT_EQ(markdown_text("$$\\input{/etc/passwd}$$"), "\\$\\$\\\\input\\{/etc/passwd\\}\\$\\$");
  EXPECT_EQ(markdown_text("a | b *c* _d_ [e](f) & g"),
            "a \\| b \\*c\\* \\_d\\_ \\[e\\](f) &amp; g");
}

}  // namespace
}  // namespace pfgen
