// ns per call of a function of the state, the same harness for pfgen's emitted code and
// for SymPy's: the median over repeats of a loop over a few states (so branch predictors
// and caches see realistic data). Compiled by bench/run.sh with -DEMITTED (and FUNCTION,
// KIND: 1 = f(p, x, out), 2 = f(p, q, dq, out), 3 = f(p, x, v, out)) or -DSYMPY.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#ifdef EMITTED
#include EMITTED_HEADER
#else
void sympy_terms(const double* p, const double* q, const double* dq, double* out);
int sympy_outputs();
#endif

int main() {
#ifdef EMITTED
  constexpr int n = NS::kDof;
  const NS::Params params{};
#else
  constexpr int n = DOF;
  std::vector<double> params(PARAMETERS, 0.3);
#endif
  std::vector<std::vector<double>> states;
  for (int k = 0; k < 8; ++k) {
    std::vector<double> x(2 * n);
    for (int i = 0; i < n; ++i) {
      x[i] = 0.3 + 0.05 * k + 0.1 * i;
      x[n + i] = 0.2 - 0.03 * k * i;
    }
    states.push_back(x);
  }
  std::vector<double> out(4096), v(64, 0.1);
  volatile double sink = 0.0;
  std::vector<double> ns;
  const int calls = 20000;
  for (int repeat = 0; repeat < 15; ++repeat) {
    const auto start = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) {
      const std::vector<double>& x = states[c % 8];
#if defined(EMITTED) && KIND == 1
      NS::FUNCTION(params, x.data(), out.data());
#elif defined(EMITTED) && KIND == 2
      NS::FUNCTION(params, x.data(), x.data() + n, out.data());
#elif defined(EMITTED)
      NS::FUNCTION(params, x.data(), v.data(), out.data());
#else
      sympy_terms(params.data(), x.data(), x.data() + n, out.data());
#endif
      sink = sink + out[0];
    }
    ns.push_back(
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() /
        calls);
  }
  std::sort(ns.begin(), ns.end());
  std::printf("%.1f\n", ns[ns.size() / 2]);
  return 0;
}
