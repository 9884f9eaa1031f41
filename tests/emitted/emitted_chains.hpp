// The benchmark's chains (bench/models/chainN.toml), generated at build time: their emitted
// code is checked like that of models/ (tests/generated_code_test.cpp).
#pragma once

#include "chain3.hpp"
#include "chain6.hpp"
#include "emitted_models.hpp"

namespace pfgen::testing {

template <typename S>
std::vector<Emitted<S>> emitted_chains() {
  return {PFGEN_EMITTED_FROM(chain3, S, "bench/models/chain3.toml"),
          PFGEN_EMITTED_FROM(chain6, S, "bench/models/chain6.toml")};
}

}  // namespace pfgen::testing
