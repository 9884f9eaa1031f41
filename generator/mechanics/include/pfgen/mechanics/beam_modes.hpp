// Assumed-modes constants of a clamped-free Euler–Bernoulli beam (thesis (5.3), (5.8)):
// the mode shapes phi_j(a), normalized so that the integral of phi_j^2 over [0, l] is 1,
// their tip values phi_j(l) and the integrals Phi_j = int phi_j da, Phi_ja = int a phi_j da.
// Use `pfgen beam --length L --modes K` to print them as model parameters.
#pragma once

#include <vector>

namespace pfgen {

struct BeamMode {
  double k;         // wavenumber: cos(k l) cosh(k l) + 1 = 0
  double c;         // normalizing constant of (5.3), positive
  double tip;       // phi_j(l)
  double integral;  // Phi_j
  double moment;    // Phi_ja
};

// The first `count` modes of a clamped-free beam of length `length`.
std::vector<BeamMode> clamped_free_modes(double length, int count);

// phi(a) of (5.3) for mode `m` of a beam of length `length`.
double mode_shape(const BeamMode& m, double length, double a);

}  // namespace pfgen
