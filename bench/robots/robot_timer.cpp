// One robot's emitted code against Orocos KDL in one program (bench/robots/run.sh): emitted
// inverse_dynamics against ChainIdSolver_RNE, dynamics (forward) against ChainFdSolver_RNE,
// mass_matrix against ChainDynParam::JntToMass. Rounds alternate between the two sides
// (pfgen, KDL, pfgen, ...) so that both see the same moments of a machine whose speed drifts;
// each side's time is the median of its rounds. Prints one JSON object.
//
// Build: g++ -O2 -DMODEL_HEADER='"NAME.hpp"' -DNS=NAME -DURDF='"..."' -DBASE='"..."'
//        -DTIP='"..."' [-DLOCKED='{{"joint", value}}'] robot_timer.cpp NAME.o -lorocos-kdl ...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <random>
#include <sstream>
#include <vector>

#include "kdl_reference.hpp"
#include MODEL_HEADER

#ifndef LOCKED
#define LOCKED \
  {}
#endif

namespace {

constexpr int kStates = 64;   // distinct random states, cycled through
constexpr int kCalls = 2000;  // calls per round
constexpr int kRounds = 15;

volatile double sink = 0;

template <typename F>
double round_ns(F&& call) {
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < kCalls; ++k) call(k % kStates);
  const auto stop = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(stop - start).count() / kCalls;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Medians of alternating rounds of a (pfgen) and b (KDL).
template <typename A, typename B>
std::pair<double, double> in_turns(A&& a, B&& b) {
  std::vector<double> ta, tb;
  for (int r = 0; r < kRounds; ++r) {
    ta.push_back(round_ns(a));
    tb.push_back(round_ns(b));
  }
  return {median(ta), median(tb)};
}

}  // namespace

int main() {
  std::ifstream file(URDF);
  std::stringstream text;
  text << file.rdbuf();
  const KDL::Chain chain = pfgen::kdl_reference::kdl_chain_of(text.str(), BASE, TIP, LOCKED);
  constexpr int n = NS::kDof;
  if (static_cast<int>(chain.getNrOfJoints()) != n) {
    std::fprintf(stderr, "KDL chain has %u joints, the model %d\n", chain.getNrOfJoints(), n);
    return 1;
  }
  const KDL::Vector gravity(0, 0, -9.81);
  KDL::ChainIdSolver_RNE id(chain, gravity);
  KDL::ChainFdSolver_RNE fd(chain, gravity);
  KDL::ChainDynParam dyn(chain, gravity);
  const NS::Params params;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3, 3), rate(-2, 2);
  std::vector<std::vector<double>> q(kStates, std::vector<double>(n)), dq = q, ddq = q, tau = q;
  std::vector<std::vector<double>> x(kStates, std::vector<double>(2 * n));
  std::vector<KDL::JntArray> kq(kStates, KDL::JntArray(n)), kdq = kq, kddq = kq, ktau = kq;
  for (int s = 0; s < kStates; ++s) {
    for (int i = 0; i < n; ++i) {
      q[s][i] = kq[s](i) = angle(rng);
      dq[s][i] = kdq[s](i) = rate(rng);
      ddq[s][i] = kddq[s](i) = rate(rng);
      tau[s][i] = ktau[s](i) = rate(rng);
      x[s][i] = q[s][i];
      x[s][n + i] = dq[s][i];
    }
  }
  const KDL::Wrenches no_wrenches(chain.getNrOfSegments(), KDL::Wrench::Zero());
  double out[n * n], xdot[2 * n];
  KDL::JntArray kout(n);
  KDL::JntSpaceInertiaMatrix kmass(n);

  const auto [id_ours, id_kdl] = in_turns(
      [&](int s) {
        NS::inverse_dynamics(params, q[s].data(), dq[s].data(), ddq[s].data(), out);
        sink = sink + out[0];
      },
      [&](int s) {
        id.CartToJnt(kq[s], kdq[s], kddq[s], no_wrenches, kout);
        sink = sink + kout(0);
      });
  const auto [fd_ours, fd_kdl] = in_turns(
      [&](int s) {
        NS::dynamics(params, x[s].data(), tau[s].data(), xdot);
        sink = sink + xdot[n];
      },
      [&](int s) {
        fd.CartToJnt(kq[s], kdq[s], ktau[s], no_wrenches, kout);
        sink = sink + kout(0);
      });
  const auto [m_ours, m_kdl] = in_turns(
      [&](int s) {
        NS::mass_matrix(params, q[s].data(), out);
        sink = sink + out[0];
      },
      [&](int s) {
        dyn.JntToMass(kq[s], kmass);
        sink = sink + kmass(0, 0);
      });
  std::printf(
      "{\"inverse_dynamics_ns\": %.1f, \"kdl_rne_ns\": %.1f, \"dynamics_ns\": %.1f, "
      "\"kdl_fd_ns\": %.1f, \"mass_matrix_ns\": %.1f, \"kdl_mass_ns\": %.1f}\n",
      id_ours, id_kdl, fd_ours, fd_kdl, m_ours, m_kdl);
  return 0;
}
