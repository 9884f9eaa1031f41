// The five-bar's end-point brought onto its circle and driven along it at 0.1 m/s, with
// the emitted controller: v = -k xi for the transversal outputs (a double integrator each
// after feedback linearization (3.5)) and a speed loop on eta, integrated by the runtime's
// RK4 at 1 ms. No allocation, nothing but the emitted code and the header-only runtime.
#include <array>
#include <cmath>
#include <cstdio>

#include "five_bar.hpp"
#include "pfgen/runtime/integrators.hpp"

namespace fb = five_bar;

// Joint angles with output(q) = y, by Newton's method from q (the five-bar is square: p = N).
bool inverse_kinematics(const fb::Params& p, const double* y, double* q) {
  for (int k = 0; k < 30; ++k) {
    double h[2], j[4];
    fb::output(p, q, h);
    fb::output_jacobian(p, q, j);
    const double r0 = y[0] - h[0], r1 = y[1] - h[1], det = j[0] * j[3] - j[1] * j[2];
    if (std::fabs(r0) + std::fabs(r1) < 1e-13) return true;
    q[0] += (j[3] * r0 - j[1] * r1) / det;
    q[1] += (-j[2] * r0 + j[0] * r1) / det;
  }
  return false;
}

int main() {
  const fb::Params p{};
  // Start 5 mm off the circle, at rest.
  double y0[2], q0[2] = {1.2, 2.6};
  fb::path_point(p, 0.0, y0);
  y0[0] += 0.005;
  if (!inverse_kinematics(p, y0, q0)) return 2;
  std::array<double, fb::kStates> x = {q0[0], q0[1], 0.0, 0.0};

  const double speed = 0.1;  // m/s along the circle (pi is arc length)
  int not_ok = 0;
  auto closed_loop = [&](double, const double* state, double* xdot) {
    double xi[fb::kTransversal], eta[fb::kTangential];
    fb::transversal_coordinates(p, state, xi);
    fb::tangential_coordinates(p, state, eta);
    const double v[fb::kInputs] = {-400.0 * xi[0] - 40.0 * xi[1], -20.0 * (eta[1] - speed)};
    double u[fb::kInputs];
    if (fb::feedback(p, state, v, u) != fb::Status::ok) ++not_ok;  // u is zero then
    fb::dynamics(p, state, u, xdot);
  };
  const double step = 1e-3;
  for (int k = 0; k < 3000; ++k) {
    pfgen::runtime::rk4_step<fb::kStates>(closed_loop, k * step, step, x);
    if (k % 500 == 499) {
      double xi[fb::kTransversal], eta[fb::kTangential];
      fb::transversal_coordinates(p, x.data(), xi);
      fb::tangential_coordinates(p, x.data(), eta);
      std::printf("t = %.1f s: lambda = %9.2e m^2, speed along the circle = %.6f m/s\n",
                  (k + 1) * step, xi[0], eta[1]);
    }
  }
  double xi[fb::kTransversal], eta[fb::kTangential];
  fb::transversal_coordinates(p, x.data(), xi);
  fb::tangential_coordinates(p, x.data(), eta);
  const bool on_path = std::fabs(xi[0]) < 1e-8 && std::fabs(eta[1] - speed) < 1e-6;
  std::printf("%s (feedback not ok in %d evaluations)\n",
              on_path ? "on the path" : "NOT on the path", not_ok);
  return on_path && not_ok == 0 ? 0 : 1;
}
