// Models outside models/ whose emitted code is generated at build time and checked like
// that of models/ (tests/generated_code_test.cpp): the benchmark's chains at N = 3 and 6
// (bench/models/chainN.toml), the 4-link chain by its equations of motion without C, and a
// test arm whose input matrix depends on q.
#pragma once

#include "chain3.hpp"
#include "chain4_equations.hpp"
#include "chain6.hpp"
#include "emitted_models.hpp"
#include "tip_force_arm.hpp"

namespace pfgen::testing {

template <typename S>
std::vector<Emitted<S>> emitted_build_time_models() {
  return {
      PFGEN_EMITTED_FROM(chain3, S, "bench/models/chain3.toml"),
      PFGEN_EMITTED_FROM(chain6, S, "bench/models/chain6.toml"),
      PFGEN_EMITTED_FROM(chain4_equations, S, "tests/models/chain4_equations.toml"),
      PFGEN_EMITTED_FROM(tip_force_arm, S, "tests/models/tip_force_arm.toml"),
  };
}

}  // namespace pfgen::testing
