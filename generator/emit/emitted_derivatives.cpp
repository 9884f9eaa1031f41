#include "pfgen/emit/emitted_derivatives.hpp"

#include "pfgen/ir/ir_derivative.hpp"

namespace pfgen {

std::vector<int> coriolis_forces(ir::Graph& graph, int kinetic, const StateInputs& in) {
  const std::vector<int> q = ir::input_range(in.q, in.dof), dq = ir::input_range(in.dq, in.dof);
  const int w = ir::tangent(graph, {kinetic}, ir::velocity_seeds(graph, in))[0];
  const std::vector<int> dw_ddq = ir::gradient(graph, w, dq);
  const std::vector<int> dk_dq = ir::gradient(graph, kinetic, q);
  std::vector<int> out;
  for (std::size_t i = 0; i < q.size(); ++i)
    out.push_back(graph.linear(0.0, {{-1.0, dw_ddq[i]}, {2.0, dk_dq[i]}}));
  return out;
}

std::vector<int> inertial_forces(ir::Graph& graph, int kinetic, const StateInputs& in,
                                 int a_first) {
  std::vector<int> seeds(static_cast<std::size_t>(in.dq + in.dof), -1);
  for (int i = 0; i < in.dof; ++i)
    seeds[static_cast<std::size_t>(in.dq + i)] = graph.input(a_first + i);
  const int w = ir::tangent(graph, {kinetic}, seeds)[0];  // dq' M a
  return ir::gradient(graph, w, ir::input_range(in.dq, in.dof));
}

std::vector<int> lagrangian_rhs(ir::Graph& graph, ir::Lowering& lowering, const Model& model,
                                const StateInputs& in) {
  const std::vector<int> coriolis = coriolis_forces(graph, lowering.lower(model.kinetic.value), in);
  const std::vector<int> dv_dq =
      ir::gradient(graph, lowering.lower(model.potential.value), ir::input_range(in.q, in.dof));
  const std::vector<int> dr_ddq =
      ir::gradient(graph, lowering.lower(model.dissipation.value), ir::input_range(in.dq, in.dof));
  std::vector<int> rhs;
  for (std::size_t i = 0; i < coriolis.size(); ++i)
    rhs.push_back(graph.linear(0.0, {{1.0, coriolis[i]}, {-1.0, dv_dq[i]}, {-1.0, dr_ddq[i]}}));
  return rhs;
}

std::vector<int> equations_rhs(ir::Graph& graph, ir::Lowering& lowering, const Model& model,
                               const Mechanics& mechanics, const StateInputs& in) {
  std::vector<int> rhs =
      coriolis_forces(graph, lowering.lower(kinetic_energy(mechanics.mass, model.dq)), in);
  for (unsigned i = 0; i < rhs.size(); ++i) {
    const int rest = lowering.lower(-mechanics.dissipation(i, 0) - mechanics.gravity(i, 0));
    rhs[i] = graph.linear(0.0, {{1.0, rhs[i]}, {1.0, rest}});
  }
  return rhs;
}

}  // namespace pfgen
