// generate's check of the lowered IR against the Evaluator (app/emission_check.hpp, issue 30):
// the right nodes pass, a wrong slot or a wrong term is an InternalError naming the function.
#include "pfgen/app/emission_check.hpp"

#include <gtest/gtest.h>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/emit/code_block.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

struct Lowered {
  ir::Graph graph;
  std::vector<int> nodes;
};

// M of the rod model lowered from `mass` (the model's own, or a wrong one).
Lowered lowered_mass(const FunctionInputs& inputs, const GiNaC::matrix& mass) {
  Lowered l;
  ir::Lowering lowering(l.graph, inputs.symbols, inputs.derived);
  for (unsigned i = 0; i < mass.rows(); ++i) {
    for (unsigned j = 0; j < mass.cols(); ++j) l.nodes.push_back(lowering.lower(mass(i, j)));
  }
  return l;
}

TEST(EmissionCheckTest, TheModelsOwnQuantitiesPass) {
  const testing::Derived d = testing::derive("tests/models/derived_rod.toml");
  const QuantityCheck check = emission_check(d.model, *d.evaluator);
  const FunctionInputs inputs = function_inputs(d.model);
  Lowered l = lowered_mass(inputs, d.mechanics.mass);
  EXPECT_NO_THROW(
      check(LoweredQuantity{"mass_matrix", Quantity::mass, &l.graph, &inputs, l.nodes}));
  std::vector<int> gravity;
  ir::Lowering lowering(l.graph, inputs.symbols, inputs.derived);
  for (unsigned i = 0; i < d.mechanics.gravity.rows(); ++i) {
    gravity.push_back(lowering.lower(d.mechanics.gravity(i, 0)));
  }
  EXPECT_NO_THROW(
      check(LoweredQuantity{"gravity_vector", Quantity::gravity, &l.graph, &inputs, gravity}));
}

TEST(EmissionCheckTest, AWrongEntryIsAnInternalErrorNamingTheFunction) {
  const testing::Derived d = testing::derive("tests/models/derived_rod.toml");
  const QuantityCheck check = emission_check(d.model, *d.evaluator);
  const FunctionInputs inputs = function_inputs(d.model);
  GiNaC::matrix wrong = d.mechanics.mass;
  wrong(0, 0) = wrong(0, 0) * GiNaC::ex(1.00001);  // off by 1e-5, far beyond the rounding
  Lowered l = lowered_mass(inputs, wrong);
  try {
    check(LoweredQuantity{"decoupling_matrix", Quantity::mass, &l.graph, &inputs, l.nodes});
    FAIL() << "no error";
  } catch (const InternalError& e) {
    EXPECT_NE(std::string(e.what()).find("the emitted decoupling_matrix would compute M wrong: "
                                         "entry 0 is "),
              std::string::npos)
        << e.what();
  }
}

TEST(EmissionCheckTest, InputsReadOneSlotOffAreCaught) {
  // The defect of issue 30: q read where the independent parameters end, counting a derived
  // parameter as an input. Lowered with q and dq shifted by one slot, G (which reads q1) is
  // wrong at the checker's states.
  const testing::Derived d = testing::derive("tests/models/derived_rod.toml");
  const QuantityCheck check = emission_check(d.model, *d.evaluator);
  FunctionInputs inputs = function_inputs(d.model);
  FunctionInputs shifted = inputs;
  for (auto& [symbol, slot] : shifted.symbols) {
    if (slot >= inputs.state.q && slot + 1 < static_cast<int>(inputs.names.size())) ++slot;
  }
  ir::Graph graph;
  ir::Lowering lowering(graph, shifted.symbols, shifted.derived);
  std::vector<int> gravity;
  for (unsigned i = 0; i < d.mechanics.gravity.rows(); ++i) {
    gravity.push_back(lowering.lower(d.mechanics.gravity(i, 0)));
  }
  EXPECT_THROW(check(LoweredQuantity{"bias_forces", Quantity::gravity, &graph, &inputs, gravity}),
               InternalError);
}

}  // namespace
}  // namespace pfgen
