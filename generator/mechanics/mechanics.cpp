#include "pfgen/mechanics/mechanics.hpp"

#include "pfgen/symbolic/derivative.hpp"

namespace pfgen {

using GiNaC::ex;
using GiNaC::matrix;

matrix mass_from_kinetic(const ex& kinetic, const SymbolList& dq) {
  const unsigned n = static_cast<unsigned>(dq.size());
  matrix m(n, n);
  for (unsigned i = 0; i < n; ++i) {
    const ex dk = derivative(kinetic, dq[i]);
    for (unsigned j = i; j < n; ++j) {
      m(i, j) = derivative(dk, dq[j]);
      m(j, i) = m(i, j);
    }
  }
  return m;
}

ex kinetic_energy(const matrix& mass, const SymbolList& dq) {
  ex k = 0;
  for (unsigned i = 0; i < dq.size(); ++i) {
    for (unsigned j = 0; j < dq.size(); ++j) k += mass(i, j) * dq[i] * dq[j];
  }
  return k / 2;
}

matrix christoffel_coriolis(const matrix& mass, const SymbolList& q, const SymbolList& dq) {
  const unsigned n = static_cast<unsigned>(q.size());
  // dm[i](a, b) = dM_ab / dq_i, computed once.
  std::vector<matrix> dm;
  dm.reserve(n);
  for (unsigned i = 0; i < n; ++i) {
    matrix d(n, n);
    for (unsigned a = 0; a < n; ++a) {
      for (unsigned b = a; b < n; ++b) {
        d(a, b) = derivative(mass(a, b), q[i]);
        d(b, a) = d(a, b);
      }
    }
    dm.push_back(d);
  }
  matrix c(n, n);
  for (unsigned k = 0; k < n; ++k) {
    for (unsigned j = 0; j < n; ++j) {
      ex sum = 0;
      for (unsigned i = 0; i < n; ++i) {
        const ex gamma = (dm[i](k, j) + dm[j](k, i) - dm[k](i, j)) / 2;
        if (!gamma.is_zero()) sum += gamma * dq[i];
      }
      c(k, j) = sum;
    }
  }
  return c;
}

matrix gradient(const ex& f, const SymbolList& vars) {
  matrix g(static_cast<unsigned>(vars.size()), 1);
  for (unsigned i = 0; i < vars.size(); ++i) g(i, 0) = derivative(f, vars[i]);
  return g;
}

matrix input_matrix(const std::vector<LocatedExpr>& forces, const SymbolList& u) {
  matrix b(static_cast<unsigned>(forces.size()), static_cast<unsigned>(u.size()));
  for (unsigned i = 0; i < forces.size(); ++i) {
    for (unsigned j = 0; j < u.size(); ++j) b(i, j) = derivative(forces[i].value, u[j]);
  }
  return b;
}

bool is_diagonal(const matrix& m) {
  for (unsigned i = 0; i < m.rows(); ++i) {
    for (unsigned j = 0; j < m.cols(); ++j) {
      if (i != j && !m(i, j).is_zero()) return false;
    }
  }
  return true;
}

Mechanics derive_mechanics(const Model& model, const GiNaC::matrix* kinetic_mass) {
  const unsigned n = static_cast<unsigned>(model.dof());
  Mechanics mech;
  mech.rigid_body = model.robot.has_value();
  if (mech.rigid_body && model.dof() > kSymbolicRobotDof) {
    mech.mass = mech.coriolis = matrix(0, 0);
    mech.gravity = mech.dissipation = matrix(0, 0);
  } else if (model.form == ModelForm::kLagrangian) {
    mech.mass = kinetic_mass != nullptr && kinetic_mass->rows() > 0
                    ? *kinetic_mass
                    : mass_from_kinetic(model.kinetic.value, model.dq);
    mech.coriolis = christoffel_coriolis(mech.mass, model.q, model.dq);
    mech.gravity = gradient(model.potential.value, model.q);
    mech.dissipation = gradient(model.dissipation.value, model.dq);
  } else {
    mech.mass = matrix(n, n);
    for (unsigned i = 0; i < n; ++i) {
      for (unsigned j = 0; j < n; ++j) mech.mass(i, j) = model.mass[i][j].value;
    }
    if (model.coriolis.empty()) {
      mech.coriolis = christoffel_coriolis(mech.mass, model.q, model.dq);
    } else {
      mech.coriolis = matrix(n, n);
      for (unsigned i = 0; i < n; ++i) {
        for (unsigned j = 0; j < n; ++j) mech.coriolis(i, j) = model.coriolis[i][j].value;
      }
    }
    mech.gravity = matrix(n, 1);
    mech.dissipation = matrix(n, 1);
    for (unsigned i = 0; i < n; ++i) {
      mech.gravity(i, 0) = model.gravity[i].value;
      mech.dissipation(i, 0) = model.damping[i].value;
    }
  }
  mech.input = input_matrix(model.forces, model.u);
  return mech;
}

}  // namespace pfgen
