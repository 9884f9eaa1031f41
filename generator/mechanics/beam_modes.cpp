#include "pfgen/mechanics/beam_modes.hpp"

#include <cmath>
#include <stdexcept>

namespace pfgen {

namespace {

// (5.3) without the normalizing constant.
double raw_shape(double k, double l, double a) {
  const double ratio = (std::sin(k * l) + std::sinh(k * l)) / (std::cos(k * l) + std::cosh(k * l));
  return (std::sin(k * a) - std::sinh(k * a)) - ratio * (std::cos(k * a) - std::cosh(k * a));
}

// The root of cos x cosh x + 1 near (j - 1/2) pi (exact to double precision by Newton).
double frequency_root(int j) {
  double x = (j - 0.5) * M_PI;
  if (j == 1) x = 1.875;
  for (int it = 0; it < 100; ++it) {
    const double f = std::cos(x) * std::cosh(x) + 1.0;
    const double df = -std::sin(x) * std::cosh(x) + std::cos(x) * std::sinh(x);
    const double step = f / df;
    x -= step;
    if (std::abs(step) < 1e-15 * x) break;
  }
  return x;
}

// Composite Gauss–Legendre (5 points) on [0, l] with `panels` panels.
template <typename F>
double integrate(F&& f, double l, int panels = 400) {
  static const double nodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                  0.9061798459386640};
  static const double weights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                    0.4786286704993665, 0.2369268850561891};
  const double h = l / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double mid = (p + 0.5) * h;
    for (int i = 0; i < 5; ++i) sum += weights[i] * f(mid + 0.5 * h * nodes[i]);
  }
  return 0.5 * h * sum;
}

}  // namespace

std::vector<BeamMode> clamped_free_modes(double length, int count) {
  if (!(length > 0) || count < 1 || count > 20)
    throw std::invalid_argument("beam: length > 0 and 1..20 modes");
  std::vector<BeamMode> modes;
  for (int j = 1; j <= count; ++j) {
    BeamMode m;
    m.k = frequency_root(j) / length;
    const double norm2 =
        integrate([&](double a) { return std::pow(raw_shape(m.k, length, a), 2); }, length);
    m.c = 1.0 / std::sqrt(norm2);
    m.tip = mode_shape(m, length, length);
    m.integral = integrate([&](double a) { return mode_shape(m, length, a); }, length);
    m.moment = integrate([&](double a) { return a * mode_shape(m, length, a); }, length);
    modes.push_back(m);
  }
  return modes;
}

double mode_shape(const BeamMode& m, double length, double a) {
  return m.c * raw_shape(m.k, length, a);
}

}  // namespace pfgen
