// Euler–Lagrange mechanics: M, C, G, dissipation and B of (3.8), from a Lagrangian or
// from explicit equations of motion.
#pragma once

#include <ginac/ginac.h>

#include "pfgen/model/model.hpp"

namespace pfgen {

// M(q) ddq + C(q, dq) dq + dissipation(q, dq) + G(q) = B(q) u.
struct Mechanics {
  GiNaC::matrix mass;         // N x N
  GiNaC::matrix coriolis;     // N x N
  GiNaC::matrix gravity;      // N x 1
  GiNaC::matrix dissipation;  // N x 1
  GiNaC::matrix input;        // N x m
  // A [robot] model: wherever numbers or code are needed, M, C, G and the dissipation come
  // from Newton–Euler sweeps over the chain (newton_euler.hpp). The symbolic matrices above
  // are formed only for chains of at most kSymbolicRobotDof joints (for the symbolic
  // conditions and the report) and are empty (0 x 0) otherwise.
  bool rigid_body = false;
  bool has_symbolic_dynamics() const { return mass.rows() > 0; }
};

// The largest [robot] chain whose M, C and G are also formed symbolically. Above it the
// symbolic M^-1 B of the conditions is out of reach anyway (symbolic_conditions.cpp), and the
// symbolic matrices of a spatial chain grow much faster than N.
inline constexpr std::size_t kSymbolicRobotDof = 2;

// M = d^2 K / d dq^2 (K = 1/2 dq' M dq, (3.7)).
GiNaC::matrix mass_from_kinetic(const GiNaC::ex& kinetic, const SymbolList& dq);

// K = 1/2 dq' M dq, the kinetic energy of a model given by its mass matrix.
GiNaC::ex kinetic_energy(const GiNaC::matrix& mass, const SymbolList& dq);

// C from the Christoffel symbols of the first kind:
//   C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i,
// the convention for which dM/dt - 2C is skew-symmetric.
GiNaC::matrix christoffel_coriolis(const GiNaC::matrix& mass, const SymbolList& q,
                                   const SymbolList& dq);

// Gradient of a scalar as an N x 1 column.
GiNaC::matrix gradient(const GiNaC::ex& f, const SymbolList& vars);

// B = d forces / d u (N x m).
GiNaC::matrix input_matrix(const std::vector<LocatedExpr>& forces, const SymbolList& u);

// `kinetic_mass`, when given, is M = d^2 K / d dq^2 as validate_model derived it (it is not
// derived twice).
Mechanics derive_mechanics(const Model& model, const GiNaC::matrix* kinetic_mass = nullptr);

// True when M has no non-zero off-diagonal entry (so M^-1 is taken entrywise).
bool is_diagonal(const GiNaC::matrix& m);

}  // namespace pfgen
