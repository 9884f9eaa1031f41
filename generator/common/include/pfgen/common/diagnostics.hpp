// Compiler-style diagnostics for user input: FILE:LINE:COL: error: MESSAGE.
#pragma once

#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

namespace pfgen {

// 1-based position in a file; line == 0 means "no position applies".
struct SourcePos {
  int line = 0;
  int column = 0;
};

struct Diagnostic {
  SourcePos pos;
  std::string message;
};

// "FILE:LINE:COL: KIND: MESSAGE" (no position when pos.line == 0), one line; the file name
// and the message pass through display_text.
std::string format_diagnostic(const std::string& file, const Diagnostic& d, const char* kind);

// Collects every error of one input file so that they can be reported together. The file
// name and the messages pass through display_text (text_safety.hpp): the user's text they
// quote (keys, names, paths) cannot add lines or control the terminal.
class Diagnostics {
 public:
  explicit Diagnostics(std::string file) : file_(std::move(file)) {}

  void error(SourcePos pos, std::string message);
  void error(std::string message) { error(SourcePos{}, std::move(message)); }

  bool has_errors() const { return !errors_.empty(); }
  std::size_t count() const { return errors_.size(); }
  const std::string& file() const { return file_; }

  // All errors, ordered by position (file-level errors last), one per line.
  std::string format() const;

 private:
  std::string file_;
  std::vector<Diagnostic> errors_;
  std::set<std::tuple<int, int, std::string>> seen_;  // so that a repeat costs O(log n)
};

// Thrown when an input cannot be used; carries the formatted diagnostics.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const Diagnostics& diagnostics) : std::runtime_error(diagnostics.format()) {}
  explicit InputError(const std::string& formatted) : std::runtime_error(formatted) {}
};

// Violated internal invariant: a bug in pfgen, not in the user's input.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& what)
      : std::logic_error("internal error, please report: " + what) {}
};

}  // namespace pfgen
