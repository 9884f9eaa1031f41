#include "pfgen/mechanics/newton_euler.hpp"

#include <array>
#include <cmath>
#include <map>
#include <utility>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/ir/ir_derivative.hpp"

namespace pfgen {
namespace {

using V3 = std::array<int, 3>;  // nodes
using M3 = std::array<int, 9>;  // nodes, row-major

// Coefficients of a joint's rotation below this are the rounding of exact zeros (the URDF's
// rotation times a unit axis); they are dropped so that the emitted code does not carry them.
constexpr double kRoundingZero = 1e-15;

double snapped(double v) {
  return std::abs(v) < kRoundingZero ? 0.0 : v;
}

// Vector algebra on nodes. Operands that are constants fold as the nodes are built, so the
// zeros of axis-aligned joints never reach the emitted code.
class Algebra {
 public:
  explicit Algebra(ir::Graph& g) : g_(g) {}

  int zero() { return g_.constant(0.0); }
  int sum(std::vector<std::pair<double, int>> terms) { return g_.linear(0.0, std::move(terms)); }
  int times(int a, int b) { return g_.product(1.0, {{a, 1}, {b, 1}}); }
  int times(double c, int a) { return g_.product(c, {{a, 1}}); }

  V3 zeros() { return {zero(), zero(), zero()}; }
  V3 constants(const Vec3& v) { return {g_.constant(v[0]), g_.constant(v[1]), g_.constant(v[2])}; }
  V3 add(const V3& a, const V3& b) {
    return {sum({{1.0, a[0]}, {1.0, b[0]}}), sum({{1.0, a[1]}, {1.0, b[1]}}),
            sum({{1.0, a[2]}, {1.0, b[2]}})};
  }
  V3 scaled(const Vec3& c, int s) { return {times(c[0], s), times(c[1], s), times(c[2], s)}; }
  V3 scaled(const V3& a, int s) { return {times(a[0], s), times(a[1], s), times(a[2], s)}; }
  V3 scaled(double c, const V3& a) { return {times(c, a[0]), times(c, a[1]), times(c, a[2])}; }
  V3 cross(const V3& a, const V3& b) {
    return {sum({{1.0, times(a[1], b[2])}, {-1.0, times(a[2], b[1])}}),
            sum({{1.0, times(a[2], b[0])}, {-1.0, times(a[0], b[2])}}),
            sum({{1.0, times(a[0], b[1])}, {-1.0, times(a[1], b[0])}})};
  }
  int dot(const Vec3& a, const V3& b) { return sum({{a[0], b[0]}, {a[1], b[1]}, {a[2], b[2]}}); }
  // r v and r' v.
  V3 rotate(const M3& r, const V3& v) {
    V3 out;
    for (int i = 0; i < 3; ++i) {
      out[i] = sum({{1.0, times(r[3 * i], v[0])},
                    {1.0, times(r[3 * i + 1], v[1])},
                    {1.0, times(r[3 * i + 2], v[2])}});
    }
    return out;
  }
  V3 rotate_back(const M3& r, const V3& v) {
    V3 out;
    for (int i = 0; i < 3; ++i) {
      out[i] = sum(
          {{1.0, times(r[i], v[0])}, {1.0, times(r[3 + i], v[1])}, {1.0, times(r[6 + i], v[2])}});
    }
    return out;
  }

  ir::Graph& graph() { return g_; }

 private:
  ir::Graph& g_;
};

// The rotation parent <- frame of a revolute joint, R0 Rot(axis, q), with
// Rot = cos q I + sin q [axis]x + (1 - cos q) axis axis' (Rodrigues): every entry is
// k0 + kc cos q + ks sin q with numeric k's, computed here once.
M3 revolute_rotation(ir::Graph& g, const Mat3& r0, const Vec3& a, int cos_q, int sin_q) {
  const double skew[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
  M3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double k0 = 0, kc = 0, ks = 0;
      for (int k = 0; k < 3; ++k) {
        const double rik = r0[static_cast<std::size_t>(3 * i + k)];
        const double outer = a[static_cast<std::size_t>(k)] * a[static_cast<std::size_t>(j)];
        k0 += rik * outer;
        kc += rik * ((k == j ? 1.0 : 0.0) - outer);
        ks += rik * skew[3 * k + j];
      }
      r[static_cast<std::size_t>(3 * i + j)] =
          g.linear(snapped(k0), {{snapped(kc), cos_q}, {snapped(ks), sin_q}});
    }
  }
  return r;
}

}  // namespace

// The state of one frame in the sweeps: its transform from the parent, and (in its own
// coordinates) angular velocity, angular acceleration, the acceleration of its origin, and
// the force and moment (about its origin) that its subtree needs.
struct NewtonEuler::Frame {
  M3 rotation{};  // parent <- frame
  V3 offset{};    // the frame's origin in the parent's coordinates
  V3 omega{}, alpha{}, accel{};
  V3 force{}, moment{};
};

NewtonEuler::NewtonEuler(ir::Graph& graph, const Model& model,
                         std::function<int(const GiNaC::ex&)> node_of)
    : g_(graph), model_(model), node_of_(std::move(node_of)) {
  if (!model.robot) throw InternalError("Newton–Euler sweeps need a [robot] model");
  for (const auto& s : model.q) q_.push_back(node_of_(s));
}

int NewtonEuler::parameter(const std::string& name) {
  for (const Parameter& p : model_.parameters) {
    if (p.name == name) return node_of_(p.symbol);
  }
  throw InternalError("no [robot] parameter " + name);
}

// Lowered on first use: M and G do not need dq (and a function without dq has no input
// for it).
const std::vector<int>& NewtonEuler::velocities() {
  if (dq_.empty()) {
    for (const auto& s : model_.dq) dq_.push_back(node_of_(s));
  }
  return dq_;
}

std::vector<int> NewtonEuler::zeros() const {
  return std::vector<int>(model_.dof(), g_.constant(0.0));
}

std::vector<int> NewtonEuler::forces(const std::vector<int>& dq, const std::vector<int>& a,
                                     bool gravity) {
  const RobotChain& chain = model_.robot->chain;
  Algebra alg(g_);
  std::vector<Frame> f(chain.frames.size());
  f[0].omega = f[0].alpha = f[0].force = f[0].moment = alg.zeros();
  // Gravity as an upward acceleration of the base (its reaction is the weight).
  const Vec3& gv = model_.robot->gravity;
  f[0].accel = gravity ? alg.constants({-gv[0], -gv[1], -gv[2]}) : alg.zeros();
  for (std::size_t k = 1; k < chain.frames.size(); ++k) {
    const ChainFrame& cf = chain.frames[k];
    const Frame& p = f[static_cast<std::size_t>(cf.parent)];
    Frame& s = f[k];
    const bool jointed = cf.coordinate >= 0;
    const auto c = static_cast<std::size_t>(cf.coordinate);
    const bool prismatic = jointed && chain.joints[c].prismatic;
    for (std::size_t e = 0; e < 9; ++e) s.rotation[e] = g_.constant(cf.rotation[e]);
    s.offset = alg.constants(cf.xyz);
    if (jointed && !prismatic) {
      s.rotation = revolute_rotation(g_, cf.rotation, cf.axis, g_.call(ir::Op::kCos, {q_[c]}),
                                     g_.call(ir::Op::kSin, {q_[c]}));
    }
    if (prismatic) {
      Vec3 along{};  // the axis in the parent's coordinates
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = 0; j < 3; ++j) along[i] += cf.rotation[3 * i + j] * cf.axis[j];
      }
      s.offset = alg.add(s.offset, alg.scaled(along, q_[c]));
    }
    // Forward sweep: the parent's motion carried to this frame's origin and coordinates.
    const V3 carried = alg.add(alg.add(p.accel, alg.cross(p.alpha, s.offset)),
                               alg.cross(p.omega, alg.cross(p.omega, s.offset)));
    s.omega = alg.rotate_back(s.rotation, p.omega);
    s.alpha = alg.rotate_back(s.rotation, p.alpha);
    s.accel = alg.rotate_back(s.rotation, carried);
    if (jointed) {
      const V3 rate = alg.scaled(cf.axis, dq[c]);  // axis dq_c
      const V3 acceleration = alg.scaled(cf.axis, a[c]);
      if (prismatic) {
        s.accel =
            alg.add(s.accel, alg.add(acceleration, alg.scaled(2.0, alg.cross(s.omega, rate))));
      } else {
        s.alpha = alg.add(s.alpha, alg.add(acceleration, alg.cross(s.omega, rate)));
        s.omega = alg.add(s.omega, rate);
      }
    }
    s.force = s.moment = alg.zeros();
    if (cf.inertial && cf.moving) body_forces(cf, s);
  }
  // Backward sweep: each frame's subtree force and moment, the joint's share of them, and
  // their push on the parent.
  std::vector<int> tau(model_.dof(), g_.constant(0.0));
  for (std::size_t k = chain.frames.size() - 1; k >= 1; --k) {
    const ChainFrame& cf = chain.frames[k];
    const Frame& s = f[k];
    if (cf.coordinate >= 0) {
      const auto c = static_cast<std::size_t>(cf.coordinate);
      tau[c] = alg.dot(cf.axis, chain.joints[c].prismatic ? s.force : s.moment);
    }
    Frame& p = f[static_cast<std::size_t>(cf.parent)];
    const V3 pushed = alg.rotate(s.rotation, s.force);
    p.force = alg.add(p.force, pushed);
    p.moment =
        alg.add(p.moment, alg.add(alg.rotate(s.rotation, s.moment), alg.cross(s.offset, pushed)));
  }
  return tau;
}

// The body's own inertial force and moment about the frame's origin (Newton and Euler),
// F = m a_c and n = I_c alpha + omega x I_c omega + c x F, with the centre of mass c and its
// acceleration a_c = a + alpha x c + omega x (omega x c), and I_c, the URDF's inertia tensor
// about the centre of mass, turned from the inertial frame into the link frame. m, c and the
// tensor's components are the model's parameters (LINK_m, LINK_cx, .., LINK_ixx, ..).
void NewtonEuler::body_forces(const ChainFrame& cf, Frame& s) {
  Algebra alg(g_);
  const std::string id = identifier_of(cf.link);
  const int m = parameter(id + "_m");
  const V3 c = {parameter(id + "_cx"), parameter(id + "_cy"), parameter(id + "_cz")};
  const char* names[6] = {"_ixx", "_ixy", "_ixz", "_iyy", "_iyz", "_izz"};
  int i6[6];
  for (std::size_t k = 0; k < 6; ++k) i6[k] = parameter(id + names[k]);
  // I = Rin I6 Rin', each entry a numeric combination of the six components.
  static constexpr int kComponent[9] = {0, 1, 2, 1, 3, 4, 2, 4, 5};
  const Mat3& r = cf.inertial->rotation;
  M3 inertia;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      std::map<int, double> weights;
      for (int k = 0; k < 3; ++k) {
        for (int l = 0; l < 3; ++l) {
          weights[kComponent[3 * k + l]] +=
              r[static_cast<std::size_t>(3 * i + k)] * r[static_cast<std::size_t>(3 * j + l)];
        }
      }
      std::vector<std::pair<double, int>> terms;
      for (const auto& [component, w] : weights) terms.emplace_back(snapped(w), i6[component]);
      inertia[static_cast<std::size_t>(3 * i + j)] = alg.sum(terms);
    }
  }
  const V3 centre_accel =
      alg.add(alg.add(s.accel, alg.cross(s.alpha, c)), alg.cross(s.omega, alg.cross(s.omega, c)));
  s.force = alg.scaled(centre_accel, m);
  const V3 euler =
      alg.add(alg.rotate(inertia, s.alpha), alg.cross(s.omega, alg.rotate(inertia, s.omega)));
  s.moment = alg.add(euler, alg.cross(c, s.force));
}

std::vector<int> NewtonEuler::dissipation_vector() {
  std::vector<int> d = zeros();
  if (!model_.robot->damping) return d;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const int damping = parameter(identifier_of(model_.robot->chain.joints[i].name) + "_damping");
    d[i] = g_.product(1.0, {{damping, 1}, {velocities()[i], 1}});
  }
  return d;
}

std::vector<int> NewtonEuler::inverse_dynamics(const std::vector<int>& a) {
  std::vector<int> tau = forces(velocities(), a, true);
  const std::vector<int> d = dissipation_vector();
  for (std::size_t i = 0; i < tau.size(); ++i)
    tau[i] = g_.linear(0.0, {{1.0, tau[i]}, {1.0, d[i]}});
  return tau;
}

std::vector<int> NewtonEuler::bias_forces() {
  return inverse_dynamics(zeros());
}

std::vector<int> NewtonEuler::gravity_vector() {
  return forces(zeros(), zeros(), true);
}

// Column j is tau(q, 0, e_j) without gravity; only the entries on and below the diagonal are
// taken from it (the sweep for column j then never reaches the joints before j) and mirrored.
std::vector<int> NewtonEuler::mass_matrix() {
  const std::size_t n = model_.dof();
  std::vector<int> m(n * n, g_.constant(0.0));
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<int> unit = zeros();
    unit[j] = g_.constant(1.0);
    const std::vector<int> column = forces(zeros(), unit, false);
    for (std::size_t i = j; i < n; ++i) m[i * n + j] = m[j * n + i] = column[i];
  }
  return m;
}

// C dq = Gamma(dq, dq) with Gamma_k(u, v) = sum_ij Gamma_kij u_i v_j symmetric, so
// d(C dq)_k / d dq_j = 2 sum_i Gamma_kij dq_i = 2 C_kj: C is half the Jacobian, one
// forward sweep of algorithmic differentiation (ir_derivative.hpp) per column.
std::vector<int> NewtonEuler::coriolis_matrix() {
  const std::size_t n = model_.dof();
  const std::vector<int> velocity_forces = forces(velocities(), zeros(), false);
  std::vector<int> cm(n * n, g_.constant(0.0));
  for (std::size_t j = 0; j < n; ++j) {
    const int input = g_.node(dq_[j]).input;
    if (g_.node(dq_[j]).op != ir::Op::kInput || input < 0)
      throw InternalError("dq must lower to an input for the Coriolis matrix");
    std::vector<int> seeds(static_cast<std::size_t>(input) + 1, -1);
    seeds[static_cast<std::size_t>(input)] = g_.constant(1.0);
    const std::vector<int> column = ir::tangent(g_, velocity_forces, seeds);
    for (std::size_t i = 0; i < n; ++i) cm[i * n + j] = g_.linear(0.0, {{0.5, column[i]}});
  }
  return cm;
}

}  // namespace pfgen
