// Rigid-body dynamics of a [robot] chain built directly on the IR graph, by the recursive
// Newton–Euler algorithm: a forward sweep of each link's angular velocity, angular
// acceleration and origin acceleration in its own frame, and a backward sweep of the forces
// and moments the links exert on each other. Its cost grows linearly with the number of
// links, where the symbolic route's M = d^2 K / d dq^2 and its Christoffel symbols (3.8) grow
// much faster than N for chains whose joint axes are turned by the links before them
// (docs/robots.md, docs/performance.md).
//
// Every quantity of (3.8) comes from the one sweep:
//   tau(q, dq, a) = M(q) a + C(q, dq) dq + G(q)   (+ dR/d dq, the joint damping)
// M's column j is tau(q, 0, e_j) without gravity, G = tau(q, 0, 0), C dq = tau(q, dq, 0)
// without gravity, and C itself (the Christoffel convention) is half the Jacobian of C dq
// with respect to dq: C dq = Gamma(dq, dq) with Gamma symmetric in its two arguments.
#pragma once

#include <ginac/ginac.h>

#include <functional>
#include <vector>

#include "pfgen/ir/ir.hpp"
#include "pfgen/model/model.hpp"

namespace pfgen {

class NewtonEuler {
 public:
  // `node_of` lowers a symbol of the model (a parameter, q_i or dq_i) into `graph`; dq_i
  // must lower to an input node (coriolis_matrix differentiates along it), and is lowered
  // only by the functions that use it.
  NewtonEuler(ir::Graph& graph, const Model& model, std::function<int(const GiNaC::ex&)> node_of);

  // M(q) a + C(q, dq) dq, plus G(q) with `gravity`: dq and a as nodes, kDof each.
  std::vector<int> forces(const std::vector<int>& dq, const std::vector<int>& a, bool gravity);

  // tau = M a + C dq + dR/d dq + G for the model's dq and the accelerations a.
  std::vector<int> inverse_dynamics(const std::vector<int>& a);
  // h = C dq + dR/d dq + G.
  std::vector<int> bias_forces();

  std::vector<int> mass_matrix();         // kDof x kDof, row-major (the lower triangle computed)
  std::vector<int> coriolis_matrix();     // kDof x kDof, row-major
  std::vector<int> gravity_vector();      // kDof
  std::vector<int> dissipation_vector();  // kDof: damping_i dq_i

 private:
  struct Frame;
  void body_forces(const ChainFrame& cf, Frame& s);
  int parameter(const std::string& name);
  std::vector<int> zeros() const;
  const std::vector<int>& velocities();

  ir::Graph& g_;
  const Model& model_;
  std::function<int(const GiNaC::ex&)> node_of_;
  std::vector<int> q_, dq_;
};

}  // namespace pfgen
