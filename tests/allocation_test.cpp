// The emitted functions never allocate: malloc, calloc, realloc and (through them)
// operator new are interposed and counted while the emitted code runs.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>

#include "allocation_guard.hpp"
#include "emitted_models.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

using testing::AllocationGuard;

TEST(AllocationTest, TheGuardSeesAllocations) {
  AllocationGuard guard;
  void* volatile p = std::malloc(16);
  std::free(p);
  int* volatile q = new int(3);
  delete q;
  EXPECT_GE(guard.count(), 2);
}

TEST(AllocationTest, EmittedFunctionsDoNotAllocate) {
  for (const auto& e : testing::emitted_models<double>()) {
    SCOPED_TRACE(e.file);
    std::vector<double> params = e.parameter_defaults, x(e.states, 0.1), u(e.inputs, 0.5),
                        v(e.inputs, 0.25), out(1024);
    // std::function wrappers are built before the guard; calling them does not allocate.
    AllocationGuard guard;
    for (int repeat = 0; repeat < 3; ++repeat) {
      e.mass_matrix(params.data(), x.data(), out.data());
      e.coriolis_matrix(params.data(), x.data(), x.data() + e.dof, out.data());
      e.gravity_vector(params.data(), x.data(), out.data());
      e.dissipation_vector(params.data(), x.data(), x.data() + e.dof, out.data());
      e.input_matrix(params.data(), x.data(), out.data());
      e.output(params.data(), x.data(), out.data());
      e.output_jacobian(params.data(), x.data(), out.data());
      e.dynamics(params.data(), x.data(), u.data(), out.data());
      e.transversal_coordinates(params.data(), x.data(), out.data());
      e.tangential_coordinates(params.data(), x.data(), out.data());
      e.decoupling_matrix(params.data(), x.data(), out.data());
      e.drift_terms(params.data(), x.data(), out.data());
      e.feedback(params.data(), x.data(), v.data(), out.data());
      e.transversal_feedback(params.data(), x.data(), v.data(), out.data());
    }
    EXPECT_EQ(guard.count(), 0);
  }
}

}  // namespace
}  // namespace pfgen
