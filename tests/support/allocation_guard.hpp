// Counts heap allocations: malloc, calloc and realloc (and so operator new) are
// interposed. Include in exactly one source file of a test executable; it cannot be
// combined with AddressSanitizer, which owns malloc.
#pragma once

#include <cstddef>

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

namespace pfgen::testing::allocation_detail {
inline bool counting = false;
inline int allocations = 0;
}  // namespace pfgen::testing::allocation_detail

extern "C" void* malloc(std::size_t n) {
  if (pfgen::testing::allocation_detail::counting) ++pfgen::testing::allocation_detail::allocations;
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t s) {
  if (pfgen::testing::allocation_detail::counting) ++pfgen::testing::allocation_detail::allocations;
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, std::size_t n) {
  if (pfgen::testing::allocation_detail::counting) ++pfgen::testing::allocation_detail::allocations;
  return __libc_realloc(p, n);
}

namespace pfgen::testing {

// Counts the allocations made while it is alive.
class AllocationGuard {
 public:
  AllocationGuard() {
    allocation_detail::allocations = 0;
    allocation_detail::counting = true;
  }
  ~AllocationGuard() { allocation_detail::counting = false; }
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  int count() const { return allocation_detail::allocations; }
};

}  // namespace pfgen::testing
