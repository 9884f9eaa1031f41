// libFuzzer target over the model loader and the expression parser. Any input must end in
// a model or an InputError, never a crash, hang or sanitizer report. Inputs starting with
// '=' go to the expression parser alone (with a small scope), the rest to the loader.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pfgen/expression_parser.hpp"
#include "pfgen/model_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (!text.empty() && text[0] == '=') {
    static const GiNaC::realsymbol x("x"), y("y"), a("a");
    static const pfgen::Scope scope = [] {
      pfgen::Scope s;
      s.add("x", x, pfgen::NameKind::kCoordinate);
      s.add("y", y, pfgen::NameKind::kOutput);
      s.add("a", a, pfgen::NameKind::kParameter);
      return s;
    }();
    pfgen::Diagnostics diagnostics("fuzz");
    pfgen::parse_expression({text.substr(1), {1, 1}, true}, scope, {"[fuzz].e", ~0u, "anything"},
                            diagnostics);
    return 0;
  }
  try {
    pfgen::load_model_from_string(text, "fuzz.toml");
  } catch (const pfgen::InputError&) {
  }
  return 0;
}
