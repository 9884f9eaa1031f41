#include "pfgen/numeric_function.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "pfgen/diagnostics.hpp"

namespace pfgen {

using GiNaC::ex;

namespace {

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  return h;
}

std::uint64_t string_key(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace

NumericFunction::NumericFunction(const std::vector<ex>& outputs, const std::vector<ex>& inputs)
    : input_count_(inputs.size()) {
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    Instr in{Op::kInput, static_cast<double>(i), 0, 0};
    const std::uint32_t slot = emit(in, {});
    input_index_[inputs[i]] = slot;
    memo_[inputs[i]] = slot;
  }
  for (const auto& e : outputs) outputs_.push_back(lower(e));
  memo_.clear();
  input_index_.clear();
  scratch_.resize(tape_.size());
}

std::uint32_t NumericFunction::emit(Instr instr, const std::vector<std::uint32_t>& args) {
  std::vector<std::uint32_t> sorted = args;
  const bool commutative = instr.op == Op::kAdd || instr.op == Op::kMul;
  // Commutative operands in an order given by content, not by GiNaC's address-seeded
  // hashes, so results are bit-identical from run to run.
  if (commutative) {
    std::sort(sorted.begin(), sorted.end(),
              [&](std::uint32_t a, std::uint32_t b) { return keys_[a] < keys_[b]; });
  }
  std::uint64_t key =
      mix(static_cast<std::uint64_t>(instr.op) + 1, string_key(std::to_string(instr.value)));
  for (auto a : sorted) key = mix(key, keys_[a]);
  instr.first = static_cast<std::uint32_t>(operands_.size());
  instr.count = static_cast<std::uint32_t>(sorted.size());
  operands_.insert(operands_.end(), sorted.begin(), sorted.end());
  tape_.push_back(instr);
  keys_.push_back(key);
  return static_cast<std::uint32_t>(tape_.size() - 1);
}

std::uint32_t NumericFunction::lower(const ex& e) {
  auto found = memo_.find(e);
  if (found != memo_.end()) return found->second;
  std::uint32_t slot = 0;
  if (GiNaC::is_a<GiNaC::numeric>(e)) {
    const GiNaC::numeric n = GiNaC::ex_to<GiNaC::numeric>(e);
    if (!n.is_real()) throw InternalError("complex constant in a numeric function");
    slot = emit(Instr{Op::kConst, n.to_double()}, {});
  } else if (GiNaC::is_a<GiNaC::symbol>(e)) {
    throw InternalError("unbound symbol " + GiNaC::ex_to<GiNaC::symbol>(e).get_name());
  } else if (GiNaC::is_a<GiNaC::constant>(e)) {
    slot = emit(Instr{Op::kConst, GiNaC::ex_to<GiNaC::numeric>(GiNaC::evalf(e)).to_double()}, {});
  } else if (GiNaC::is_a<GiNaC::add>(e) || GiNaC::is_a<GiNaC::mul>(e)) {
    std::vector<std::uint32_t> args;
    for (std::size_t i = 0; i < e.nops(); ++i) args.push_back(lower(e.op(i)));
    slot = emit(Instr{GiNaC::is_a<GiNaC::add>(e) ? Op::kAdd : Op::kMul}, args);
  } else if (GiNaC::is_a<GiNaC::power>(e)) {
    const ex base = e.op(0), exponent = e.op(1);
    const std::uint32_t b = lower(base);
    if (GiNaC::is_a<GiNaC::numeric>(exponent) &&
        GiNaC::ex_to<GiNaC::numeric>(exponent).is_integer()) {
      slot = emit(Instr{Op::kPowInt, GiNaC::ex_to<GiNaC::numeric>(exponent).to_double()}, {b});
    } else if (exponent.is_equal(GiNaC::numeric(1, 2))) {
      slot = emit(Instr{Op::kSqrt}, {b});
    } else {
      slot = emit(Instr{Op::kPow}, {b, lower(exponent)});
    }
  } else if (GiNaC::is_a<GiNaC::function>(e)) {
    static const std::unordered_map<std::string, Op> kFunctions = {
        {"sin", Op::kSin},   {"cos", Op::kCos},   {"tan", Op::kTan},     {"asin", Op::kAsin},
        {"acos", Op::kAcos}, {"atan", Op::kAtan}, {"atan2", Op::kAtan2}, {"sinh", Op::kSinh},
        {"cosh", Op::kCosh}, {"tanh", Op::kTanh}, {"exp", Op::kExp},     {"log", Op::kLog},
        {"abs", Op::kAbs}};
    const std::string name = GiNaC::ex_to<GiNaC::function>(e).get_name();
    auto it = kFunctions.find(name);
    if (it == kFunctions.end()) throw InternalError("unsupported function " + name);
    std::vector<std::uint32_t> args;
    for (std::size_t i = 0; i < e.nops(); ++i) args.push_back(lower(e.op(i)));
    slot = emit(Instr{it->second}, args);
  } else {
    throw InternalError("unsupported expression in a numeric function");
  }
  memo_[e] = slot;
  return slot;
}

void NumericFunction::evaluate(const double* in, double* out) const {
  double* r = scratch_.data();
  for (std::size_t k = 0; k < tape_.size(); ++k) {
    const Instr& t = tape_[k];
    const std::uint32_t* a = operands_.data() + t.first;
    switch (t.op) {
      case Op::kConst:
        r[k] = t.value;
        break;
      case Op::kInput:
        r[k] = in[static_cast<std::size_t>(t.value)];
        break;
      case Op::kAdd: {
        double s = 0.0;
        for (std::uint32_t i = 0; i < t.count; ++i) s += r[a[i]];
        r[k] = s;
        break;
      }
      case Op::kMul: {
        double p = 1.0;
        for (std::uint32_t i = 0; i < t.count; ++i) p *= r[a[i]];
        r[k] = p;
        break;
      }
      case Op::kPowInt: {
        const double x = r[a[0]];
        long n = static_cast<long>(t.value);
        const bool invert = n < 0;
        unsigned long m = static_cast<unsigned long>(invert ? -n : n);
        double result = 1.0, base = x;
        while (m) {
          if (m & 1u) result *= base;
          base *= base;
          m >>= 1u;
        }
        r[k] = invert ? 1.0 / result : result;
        break;
      }
      case Op::kPow:
        r[k] = std::pow(r[a[0]], r[a[1]]);
        break;
      case Op::kSqrt:
        r[k] = std::sqrt(r[a[0]]);
        break;
      case Op::kSin:
        r[k] = std::sin(r[a[0]]);
        break;
      case Op::kCos:
        r[k] = std::cos(r[a[0]]);
        break;
      case Op::kTan:
        r[k] = std::tan(r[a[0]]);
        break;
      case Op::kAsin:
        r[k] = std::asin(r[a[0]]);
        break;
      case Op::kAcos:
        r[k] = std::acos(r[a[0]]);
        break;
      case Op::kAtan:
        r[k] = std::atan(r[a[0]]);
        break;
      case Op::kAtan2:
        r[k] = std::atan2(r[a[0]], r[a[1]]);
        break;
      case Op::kSinh:
        r[k] = std::sinh(r[a[0]]);
        break;
      case Op::kCosh:
        r[k] = std::cosh(r[a[0]]);
        break;
      case Op::kTanh:
        r[k] = std::tanh(r[a[0]]);
        break;
      case Op::kExp:
        r[k] = std::exp(r[a[0]]);
        break;
      case Op::kLog:
        r[k] = std::log(r[a[0]]);
        break;
      case Op::kAbs:
        r[k] = std::abs(r[a[0]]);
        break;
    }
  }
  for (std::size_t i = 0; i < outputs_.size(); ++i) out[i] = r[outputs_[i]];
}

std::vector<double> NumericFunction::operator()(const std::vector<double>& in) const {
  if (in.size() != input_count_) throw InternalError("numeric function called with wrong arity");
  std::vector<double> out(outputs_.size());
  evaluate(in.data(), out.data());
  return out;
}

}  // namespace pfgen
