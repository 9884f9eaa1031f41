// Fixed-step integrators for the closed loop: classical Runge–Kutta 4 and the 5th-order
// solution of Dormand–Prince 5(4) (the thesis simulates with fixed-step Dormand–Prince at
// 2 ms). Sizes are template parameters: no allocation.
#pragma once

#include <array>

namespace pfgen::runtime {

// One step of x' = f(t, x) from t to t + h; f(t, x, xdot) writes xdot.
template <int N, typename F>
void rk4_step(F&& f, double t, double h, std::array<double, N>& x) {
  std::array<double, N> k1, k2, k3, k4, tmp;
  f(t, x.data(), k1.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + 0.5 * h * k1[i];
  f(t + 0.5 * h, tmp.data(), k2.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + 0.5 * h * k2[i];
  f(t + 0.5 * h, tmp.data(), k3.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + h * k3[i];
  f(t + h, tmp.data(), k4.data());
  for (int i = 0; i < N; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

// One fixed step of Dormand–Prince 5(4), advancing with the 5th-order weights.
template <int N, typename F>
void dopri5_step(F&& f, double t, double h, std::array<double, N>& x) {
  constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  constexpr double a21 = 1.0 / 5;
  constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                   a54 = -212.0 / 729;
  constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                   a65 = -5103.0 / 18656;
  constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                   b6 = 11.0 / 84;
  std::array<double, N> k1, k2, k3, k4, k5, k6, tmp;
  f(t, x.data(), k1.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + h * a21 * k1[i];
  f(t + c2 * h, tmp.data(), k2.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + h * (a31 * k1[i] + a32 * k2[i]);
  f(t + c3 * h, tmp.data(), k3.data());
  for (int i = 0; i < N; ++i) tmp[i] = x[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
  f(t + c4 * h, tmp.data(), k4.data());
  for (int i = 0; i < N; ++i) {
    tmp[i] = x[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
  }
  f(t + c5 * h, tmp.data(), k5.data());
  for (int i = 0; i < N; ++i) {
    tmp[i] = x[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
  }
  f(t + h, tmp.data(), k6.data());
  for (int i = 0; i < N; ++i) {
    x[i] += h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
  }
}

enum class Integrator { kRk4, kDormandPrince };

template <int N, typename F>
void integrator_step(Integrator which, F&& f, double t, double h, std::array<double, N>& x) {
  if (which == Integrator::kRk4) {
    rk4_step<N>(f, t, h, x);
  } else {
    dopri5_step<N>(f, t, h, x);
  }
}

}  // namespace pfgen::runtime
