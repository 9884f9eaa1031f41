// Fast numeric evaluation of GiNaC expressions: lowered once into a linear tape of
// double operations with shared subexpressions evaluated once.
#pragma once

#include <ginac/ginac.h>

#include <cstdint>
#include <vector>

namespace pfgen {

class NumericFunction {
 public:
  NumericFunction() = default;
  // `inputs` are the symbols the expressions may use, in the order of `evaluate`'s input.
  NumericFunction(const std::vector<GiNaC::ex>& outputs, const std::vector<GiNaC::ex>& inputs);

  std::size_t input_count() const { return input_count_; }
  std::size_t output_count() const { return outputs_.size(); }
  std::size_t operation_count() const { return tape_.size(); }

  // out[i] = outputs[i](in). Not thread-safe (uses a scratch buffer).
  void evaluate(const double* in, double* out) const;
  std::vector<double> operator()(const std::vector<double>& in) const;

 private:
  enum class Op : std::uint8_t {
    kConst,
    kInput,
    kAdd,
    kMul,
    kPowInt,
    kPow,
    kSqrt,
    kSin,
    kCos,
    kTan,
    kAsin,
    kAcos,
    kAtan,
    kAtan2,
    kSinh,
    kCosh,
    kTanh,
    kExp,
    kLog,
    kAbs
  };
  struct Instr {
    Op op;
    double value = 0.0;       // constant, or integer exponent
    std::uint32_t first = 0;  // first operand index into operands_
    std::uint32_t count = 0;  // number of operands
  };
  std::uint32_t lower(const GiNaC::ex& e);
  std::uint32_t emit(Instr instr, const std::vector<std::uint32_t>& args);

  std::size_t input_count_ = 0;
  std::vector<Instr> tape_;
  std::vector<std::uint32_t> operands_;
  std::vector<std::uint32_t> outputs_;
  std::vector<std::uint64_t> keys_;  // structural key of each tape entry
  std::map<GiNaC::ex, std::uint32_t, GiNaC::ex_is_less> memo_;
  std::map<GiNaC::ex, std::uint32_t, GiNaC::ex_is_less> input_index_;
  mutable std::vector<double> scratch_;
};

}  // namespace pfgen
