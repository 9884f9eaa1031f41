// The size of GiNaC expressions as printed, counted over their shared nodes: the cost of
// measuring is the number of distinct nodes, not the (possibly exponential) printed size.
#pragma once

#include <ginac/ginac.h>

#include <cstddef>
#include <memory>

namespace pfgen {

// Sizes of several expressions with one memo (a node shared between them is measured
// once). Sizes saturate at limit + 1.
class ExpressionSize {
 public:
  explicit ExpressionSize(std::size_t limit);
  ~ExpressionSize();
  ExpressionSize(const ExpressionSize&) = delete;
  ExpressionSize& operator=(const ExpressionSize&) = delete;
  std::size_t of(const GiNaC::ex& e);
  // The distinct nodes of everything measured so far: the size of the graph the expressions
  // lower into (ir::Lowering memoizes by node), where `of` counts them as printed.
  std::size_t distinct() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Nodes of e as printed (a subexpression counts each time it occurs); stops counting once
// the count passes `limit`, so that measuring a huge expression stays cheap.
std::size_t expression_size(const GiNaC::ex& e, std::size_t limit);

}  // namespace pfgen
