// Closed loop of the puck on the unit circle: the emitted feedback with v = -k xi (and a
// speed loop on eta), integrated by the runtime's RK4. Exits 0 when the puck has converged
// to the circle and moves along it at the commanded speed.
#include <array>
#include <cmath>
#include <cstdio>

#include "pfgen/runtime/integrators.hpp"
#include "puck_circle.hpp"

int main() {
  namespace m = puck_circle;
  const m::Params params{};
  std::array<double, m::kStates> x = {1.3, 0.2, 0.0, 0.0};
  const double speed = 0.5;  // d pi / dt wanted
  auto closed_loop = [&](double, const double* state, double* xdot) {
    double xi[m::kTransversal], eta[m::kTangential];
    m::transversal_coordinates(params, state, xi);
    m::tangential_coordinates(params, state, eta);
    const double v[m::kInputs] = {-4.0 * xi[0] - 4.0 * xi[1], -2.0 * (eta[1] - speed)};
    double u[m::kInputs];
    if (m::feedback(params, state, v, u) != m::Status::ok) u[0] = u[1] = 0.0;
    m::dynamics(params, state, u, xdot);
  };
  for (int k = 0; k < 10000; ++k)
    pfgen::runtime::rk4_step<m::kStates>(closed_loop, k * 1e-3, 1e-3, x);
  double xi[m::kTransversal], eta[m::kTangential];
  m::transversal_coordinates(params, x.data(), xi);
  m::tangential_coordinates(params, x.data(), eta);
  std::printf("after 10 s: lambda %.3g, d pi/dt %.6f\n", xi[0], eta[1]);
  return std::fabs(xi[0]) < 1e-6 && std::fabs(eta[1] - speed) < 1e-6 ? 0 : 1;
}
