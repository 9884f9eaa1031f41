// What `pfgen eval` and `pfgen check` print: JSON (one object) and readable text.
#pragma once

#include <string>

#include "pfgen/analysis/check.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

// True when every quantity of the evaluation is finite.
bool all_finite(const Evaluation& e);

// `eval`'s JSON object (non-finite numbers as null).
std::string eval_json(const Evaluation& e);

// `check --json`'s object, and `check`'s text.
std::string check_json(const CheckReport& report);
std::string check_text(const Model& model, const CheckReport& report);

}  // namespace pfgen
