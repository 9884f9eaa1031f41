// pfgen's own intermediate representation for emitted code.
//
// GiNaC orders terms by address-seeded hashes and normalizes signs the same way, so its
// trees differ from run to run. Expressions are lowered into a content-addressed graph
// instead: sums and products are flattened, their operands sorted by a structural key
// computed from symbol indices and literal values only, sums are sign- and scale-normalized
// (leading coefficient 1, the factor moved outward), odd functions take the sign out of
// their argument, and every node is hash-consed, which is common-subexpression
// elimination across all outputs of a function. Integer powers become multiplications.
#pragma once

#include <ginac/ginac.h>

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

namespace pfgen::ir {

enum class Op : std::uint8_t {
  kConst,
  kInput,
  kAdd,
  kMul,
  kPowInt,
  kSqrt,
  kPow,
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

struct Node {
  Op op = Op::kConst;
  double value = 0.0;          // kConst: value; kAdd: constant term; kMul: coefficient;
                               // kPowInt: exponent
  int input = -1;              // kInput: index into the function's inputs
  std::vector<int> args;       // operands (kAdd, kMul: sorted by key)
  std::vector<double> coeffs;  // kAdd: coefficient of each arg; kMul: exponent (+1 or -1)
  std::uint64_t key = 0;       // structural key: content only, never addresses
};

class Graph {
 public:
  Graph();
  int constant(double v);
  int input(int index);
  int one() const { return one_; }
  // c0 + sum c_i * node_i, flattened and canonical (no normalization of scale).
  int add(double c0, std::vector<std::pair<double, int>> terms);
  // coefficient * prod node_i^e_i (e_i integers), flattened; powers become kPowInt.
  int mul(double coefficient, const std::vector<std::pair<int, int>>& factors);
  int pow_int(int base, int exponent);  // exponent >= 2
  // The same two without flattening operands that are sums (products) into the result:
  // for derivative code, where one operand feeds many parents (ir_derivative.hpp).
  int linear(double c0, std::vector<std::pair<double, int>> terms);
  int product(double coefficient, const std::vector<std::pair<int, int>>& factors);
  int call(Op op, std::vector<int> args);

  const Node& node(int id) const { return nodes_[static_cast<std::size_t>(id)]; }
  std::size_t size() const { return nodes_.size(); }

 private:
  int intern(Node n);
  int make_sum(double c0, std::vector<std::pair<double, int>> terms, bool flatten);
  int make_product(double coefficient, const std::vector<std::pair<int, int>>& factors,
                   bool flatten);
  using Key = std::tuple<int, std::uint64_t, int, std::vector<int>, std::vector<std::uint64_t>>;
  std::vector<Node> nodes_;
  std::map<Key, int> table_;
  int one_ = -1;
};

// value = scale * node.
// scale * 2^exponent * node. The exponent is 0 unless the scale is beyond double's range
// (an exact coefficient too large or too small for a double that a product or a sum brings
// back into range); only a scale in range may become part of the graph.
struct Scaled {
  double scale = 1.0;
  int node = -1;
  long exponent = 0;
};

// Lowers GiNaC expressions into a graph; symbols map to input indices.
class Lowering {
 public:
  // `substitutions` replace symbols by expressions in the inputs (a parameter defined by
  // others is lowered as its definition).
  Lowering(Graph& graph, const std::vector<std::pair<GiNaC::ex, int>>& inputs,
           GiNaC::exmap substitutions = {});
  int lower(const GiNaC::ex& e);  // a node whose value is e
  Scaled lower_scaled(const GiNaC::ex& e);
  int materialize(const Scaled& s);

 private:
  Scaled scaled_of(const GiNaC::ex& e);  // e without substitutions left to make
  Scaled lower_add(const GiNaC::ex& e);
  Scaled lower_mul(const std::vector<GiNaC::ex>& operands);
  Scaled lower_power(const GiNaC::ex& base, const GiNaC::ex& exponent);
  Scaled lower_function(const GiNaC::ex& e);
  Scaled normalize_sum(double c0, std::vector<std::pair<double, int>> terms);

  Graph& g_;
  GiNaC::exmap substitutions_;
  std::map<GiNaC::ex, int, GiNaC::ex_is_less> inputs_;
  std::map<GiNaC::ex, Scaled, GiNaC::ex_is_less> memo_;
};

// Operation counts of emitted code.
struct OpCounts {
  long adds = 0, muls = 0, divs = 0, calls = 0;
  long total() const { return adds + muls + divs + calls; }
};

// The nodes needed by `roots`, in the order they must be computed: depth-first from the
// roots in their order, operands in their canonical order.
std::vector<int> schedule(const Graph& graph, const std::vector<int>& roots);

OpCounts count_ops(const Graph& graph, const std::vector<int>& scheduled);

// Evaluates the nodes of `order` (a schedule) into values[node id].
void evaluate_nodes(const Graph& graph, const std::vector<int>& order, const double* inputs,
                    double* values);

// Values of every node given the inputs.
std::vector<double> evaluate(const Graph& graph, const std::vector<double>& inputs);

const char* function_name(Op op);

}  // namespace pfgen::ir
