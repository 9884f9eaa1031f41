// A model with everything derived from it: what analysis, emission and reports work on.
#pragma once

#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

struct Derivation {
  Model model;
  Mechanics mechanics;
  ControlQuantities control;
};

}  // namespace pfgen
