// The derivation budget: how long a derivation may take, how much memory it may use, and
// how large its expressions may grow before pfgen gives up on a model with a clear error
// (`--budget-seconds`, `--budget-memory`, `--budget-size`).
#pragma once

#include <ginac/ginac.h>

#include <cstddef>
#include <string>

#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"

namespace pfgen {

struct DerivationBudget {
  double seconds = 120.0;
  std::size_t memory_mib = 4096;
  // Nodes of all derived expressions together (M, C, G, dR/ddq, B, h, dh/dq, the virtual
  // outputs and their derivatives). The 12-link benchmark chain needs about 0.2 million.
  std::size_t size = 20'000'000;
};

// Nodes of everything derive_mechanics and derive_control produced, up to `limit` + 1.
std::size_t derived_size(const Mechanics& mechanics, const ControlQuantities& control,
                         std::size_t limit);

// Throws InputError ("FILE: error: ...") when the derived expressions exceed budget.size.
void enforce_size_budget(const std::string& file, const Mechanics& mechanics,
                         const ControlQuantities& control, const DerivationBudget& budget);

}  // namespace pfgen
