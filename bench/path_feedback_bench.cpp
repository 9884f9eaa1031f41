// feedback() of the five-bar on its circle of radius 0.05 m: the analytic model against the
// spline through 64 points of the circle, warm-started from a PathState along a trajectory
// that moves 1 mm per call (a control period at about 0.24 m/s and 4 kHz). The issue's
// budget is at most twice the analytic cost.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <vector>

#include "five_bar.hpp"
#include "five_bar_circle64.hpp"

namespace {

// States whose outputs are on the circle, 1 mm apart along it (Newton on h(q) = y).
std::vector<std::array<double, 4>> trajectory() {
  std::vector<std::array<double, 4>> states;
  double q[2] = {1.4033, 3.1487};
  const five_bar::Params p;
  for (int k = 0; k < 314; ++k) {
    const double angle = 0.02 * k;
    const double target[2] = {0.05 * std::cos(angle) + 0.001, 0.05 * std::sin(angle)};
    for (int it = 0; it < 30; ++it) {
      double y[2], j[4];
      five_bar::output(p, q, y);
      five_bar::output_jacobian(p, q, j);
      const double det = j[0] * j[3] - j[1] * j[2];
      const double e0 = y[0] - target[0], e1 = y[1] - target[1];
      q[0] -= (j[3] * e0 - j[1] * e1) / det;
      q[1] -= (-j[2] * e0 + j[0] * e1) / det;
    }
    states.push_back({q[0], q[1], 0.3, -0.2});
  }
  return states;
}

void analytic_circle(benchmark::State& state) {
  const auto states = trajectory();
  const five_bar::Params p;
  const double v[2] = {0.1, -0.2};
  double u[2];
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(five_bar::feedback(p, states[k].data(), v, u));
    benchmark::DoNotOptimize(u);
    k = (k + 1) % states.size();
  }
}

void spline_64_waypoints(benchmark::State& state) {
  const auto states = trajectory();
  const five_bar_circle64::Params p;
  const double v[2] = {0.1, -0.2};
  double u[2], y[2];
  five_bar_circle64::output(p, states[0].data(), y);
  five_bar_circle64::PathState s{};
  five_bar_circle64::init_path_state(p, y, s);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(five_bar_circle64::feedback(p, s, states[k].data(), v, u));
    benchmark::DoNotOptimize(u);
    k = (k + 1) % states.size();
  }
}

}  // namespace

BENCHMARK(analytic_circle);
BENCHMARK(spline_64_waypoints);
BENCHMARK_MAIN();
