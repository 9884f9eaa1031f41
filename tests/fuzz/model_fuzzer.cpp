// libFuzzer target over the model loader and the expression parser. Any input must end in
// a model or an InputError, never a crash, hang or sanitizer report. Inputs starting with
// '=' go to the expression parser alone (with a small scope), the rest to the loader. A
// small model that loads is also generated to memory, and its names and description must
// have reached the emitted code inertly: the banner is comments only, and no control,
// bidirectional or invisible character is written (issue 14).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "pfgen/common/text_safety.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/emit/emit.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/expression_parser.hpp"
#include "pfgen/model/model_loader.hpp"

namespace {

// The first line that is neither empty nor a // comment is what the template puts after
// the banner.
bool banner_is_inert(const std::string& text, const std::string& first_code) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line.rfind("//", 0) == 0) continue;
    return line == first_code;
  }
  return false;
}

void check_emitted(const pfgen::Model& model, const std::string& input) {
  if (model.dof() > 3) return;        // keep the fuzzer fast; the names and text are what matter
  if (model.has_waypoints()) return;  // not derived yet (docs/model-format.md, waypoints)
  // One loaded model in four (by its bytes, so a run is reproducible): emission costs more
  // than loading, and the fixed CI run must stay short.
  std::size_t hash = 0;
  for (unsigned char c : input) hash = hash * 31 + c;
  if (hash % 4 != 0) return;
  // The self-test starts where check reaches the path: on a set that is a check over a grid
  // of samples^c points (1024 for the sphere). A coarse grid finds a start as well, and the
  // emitted text is the same but for that start.
  pfgen::Model coarse = model;
  coarse.samples = std::min(coarse.samples, 8);
  const pfgen::Mechanics mechanics = pfgen::derive_mechanics(coarse);
  const pfgen::ControlQuantities control = pfgen::derive_control(coarse);
  pfgen::EmitOptions options;
  options.tests = pfgen::SelfTest::plain;
  const pfgen::GeneratedFiles files = pfgen::emit_controller(coarse, mechanics, control, options);
  for (const std::string* text : {&files.header, &files.source, &files.test}) {
    if (pfgen::find_unsafe_character(*text, true)) std::abort();
  }
  if (!banner_is_inert(files.header, "#pragma once") ||
      !banner_is_inert(files.source, "#include \"" + model.name + ".hpp\"")) {
    std::abort();
  }
}

}  // namespace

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
    pfgen::parse_expression({text.substr(1), {1, 1}, true, {}}, scope,
                            {"[fuzz].e", ~0u, "anything"}, diagnostics);
    return 0;
  }
  std::optional<pfgen::Model> model;
  try {
    // As if in models/, so that a [robot] table finds the URDFs there (robots/...) and the
    // hostile ones of the corpus (../tests/hostile_urdfs/urdf/...): scripts/fuzz.sh runs from
    // the source tree.
    model = pfgen::load_valid_model_from_string(text, "models/fuzz.toml");
  } catch (const pfgen::InputError&) {
    return 0;
  }
  try {
    check_emitted(*model, text);
  } catch (const std::logic_error&) {
    throw;  // InternalError: a bug in pfgen
  } catch (const std::exception&) {
    // A range error or GiNaC refusing the model's expressions: what `pfgen generate`
    // reports as an input error.
  }
  return 0;
}
