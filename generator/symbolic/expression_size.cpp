#include "pfgen/symbolic/expression_size.hpp"

#include <algorithm>
#include <unordered_map>
#include <utility>
#include <vector>

namespace pfgen {

// Tree sizes of GiNaC's shared subexpressions, memoized by node: the cost is the number of
// distinct nodes, not the (possibly exponential) printed size. Sizes saturate at limit + 1.
class ExpressionSize::Impl {
 public:
  explicit Impl(std::size_t limit) : cap_(limit + 1) {}

  std::size_t distinct() const { return sizes_.size(); }

  std::size_t size(const GiNaC::ex& e) {
    // Explicit post-order stack: derived expressions can be deeper than the C++ stack.
    // op(i) of a sum or product may build a fresh node on every call, so the children are
    // taken once and kept with their parent.
    struct Item {
      GiNaC::ex node;
      std::vector<GiNaC::ex> children;
      bool expanded;
    };
    std::vector<Item> pending{{e, {}, false}};
    while (!pending.empty()) {
      Item& top = pending.back();
      const GiNaC::basic* key = &GiNaC::ex_to<GiNaC::basic>(top.node);
      if (sizes_.count(key) != 0) {
        pending.pop_back();
        continue;
      }
      if (!top.expanded) {
        top.expanded = true;
        for (std::size_t i = 0; i < top.node.nops(); ++i) top.children.push_back(top.node.op(i));
        const std::vector<GiNaC::ex> children = top.children;  // `top` moves as pending grows
        for (const auto& c : children) pending.push_back({c, {}, false});
        continue;
      }
      std::size_t total = 1;
      for (const auto& c : top.children) {
        total = std::min(cap_, total + sizes_.at(&GiNaC::ex_to<GiNaC::basic>(c)));
      }
      sizes_.emplace(key, total);
      keep_.push_back(top.node);  // keeps the node alive, so no other node reuses its address
      for (auto& c : top.children) keep_.push_back(std::move(c));
      pending.pop_back();
    }
    return sizes_.at(&GiNaC::ex_to<GiNaC::basic>(e));
  }

 private:
  std::size_t cap_;
  std::unordered_map<const GiNaC::basic*, std::size_t> sizes_;
  std::vector<GiNaC::ex> keep_;
};

ExpressionSize::ExpressionSize(std::size_t limit) : impl_(std::make_unique<Impl>(limit)) {}
ExpressionSize::~ExpressionSize() = default;
std::size_t ExpressionSize::of(const GiNaC::ex& e) {
  return impl_->size(e);
}

std::size_t ExpressionSize::distinct() const {
  return impl_->distinct();
}

std::size_t expression_size(const GiNaC::ex& e, std::size_t limit) {
  return ExpressionSize(limit).of(e);
}

}  // namespace pfgen
