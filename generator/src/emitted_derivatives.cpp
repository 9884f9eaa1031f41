#include "pfgen/emitted_derivatives.hpp"

#include "pfgen/ir_derivative.hpp"

namespace pfgen {
namespace {

std::vector<int> indices(int first, int count) {
  std::vector<int> v;
  for (int i = 0; i < count; ++i) v.push_back(first + i);
  return v;
}

// Seeds moving q along dq (the time derivative at fixed dq).
std::vector<int> along_velocity(ir::Graph& graph, const StateInputs& in) {
  std::vector<int> seeds(static_cast<std::size_t>(in.q + in.dof), -1);
  for (int i = 0; i < in.dof; ++i)
    seeds[static_cast<std::size_t>(in.q + i)] = graph.input(in.dq + i);
  return seeds;
}

}  // namespace

std::vector<int> lagrangian_rhs(ir::Graph& graph, ir::Lowering& lowering, const Model& model,
                                const StateInputs& in) {
  const int kinetic = lowering.lower(model.kinetic.value);
  const int potential = lowering.lower(model.potential.value);
  const int dissipation = lowering.lower(model.dissipation.value);
  const std::vector<int> q = indices(in.q, in.dof), dq = indices(in.dq, in.dof);
  const int w = ir::tangent(graph, {kinetic}, along_velocity(graph, in))[0];
  const std::vector<int> dw_ddq = ir::gradient(graph, w, dq);
  const std::vector<int> dk_dq = ir::gradient(graph, kinetic, q);
  const std::vector<int> dv_dq = ir::gradient(graph, potential, q);
  const std::vector<int> dr_ddq = ir::gradient(graph, dissipation, dq);
  std::vector<int> rhs;
  for (std::size_t i = 0; i < q.size(); ++i) {
    rhs.push_back(graph.linear(
        0.0, {{-1.0, dw_ddq[i]}, {2.0, dk_dq[i]}, {-1.0, dv_dq[i]}, {-1.0, dr_ddq[i]}}));
  }
  return rhs;
}

OutputDerivatives output_derivatives(ir::Graph& graph, int phi, const StateInputs& in) {
  OutputDerivatives d;
  d.gradient = ir::gradient(graph, phi, indices(in.q, in.dof));
  const std::vector<int> seeds = along_velocity(graph, in);
  d.lie_f = ir::tangent(graph, {phi}, seeds)[0];
  d.velocity = ir::tangent(graph, {d.lie_f}, seeds)[0];
  return d;
}

}  // namespace pfgen
