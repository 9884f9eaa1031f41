#include "pfgen/common/diagnostics.hpp"

#include <algorithm>
#include <sstream>

#include "pfgen/common/text_safety.hpp"

namespace pfgen {

void Diagnostics::error(SourcePos pos, std::string message) {
  // The same message at the same place says nothing new (e.g. one bad name used twice
  // in one expression is reported once per expression anyway).
  message = display_text(message);
  if (!seen_.emplace(pos.line, pos.column, message).second) return;
  errors_.push_back(Diagnostic{pos, std::move(message)});
}

std::string Diagnostics::format() const {
  std::vector<Diagnostic> sorted = errors_;
  std::stable_sort(sorted.begin(), sorted.end(), [](const Diagnostic& a, const Diagnostic& b) {
    const int la = a.pos.line == 0 ? 1 << 30 : a.pos.line;
    const int lb = b.pos.line == 0 ? 1 << 30 : b.pos.line;
    if (la != lb) return la < lb;
    return a.pos.column < b.pos.column;
  });
  std::string out;
  for (const auto& d : sorted) out += format_diagnostic(file_, d, "error");
  return out;
}

std::string format_diagnostic(const std::string& file, const Diagnostic& d, const char* kind) {
  std::ostringstream out;
  out << display_text(file);
  if (d.pos.line > 0) out << ':' << d.pos.line << ':' << d.pos.column;
  out << ": " << kind << ": " << display_text(d.message) << '\n';
  return out.str();
}

}  // namespace pfgen
