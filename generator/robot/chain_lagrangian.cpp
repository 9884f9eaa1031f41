#include "pfgen/robot/chain_lagrangian.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace pfgen {

using GiNaC::ex;

namespace {

using ExVec = std::array<ex, 3>;
using ExMat = std::array<ex, 9>;  // row-major

ExMat numeric_matrix(const Mat3& m) {
  ExMat r;
  for (std::size_t i = 0; i < 9; ++i) r[i] = decimal_value(m[i]);
  return r;
}

ExVec numeric_vector(const Vec3& v) {
  return {decimal_value(v[0]), decimal_value(v[1]), decimal_value(v[2])};
}

ExMat multiply(const ExMat& a, const ExMat& b) {
  ExMat c;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      ex s = 0;
      for (int k = 0; k < 3; ++k) s += a[3 * i + k] * b[3 * k + j];
      c[3 * i + j] = s;
    }
  }
  return c;
}

ExVec rotate(const ExMat& a, const ExVec& v) {
  ExVec r;
  for (int i = 0; i < 3; ++i) r[i] = a[3 * i] * v[0] + a[3 * i + 1] * v[1] + a[3 * i + 2] * v[2];
  return r;
}

ExVec rotate_back(const ExMat& a, const ExVec& v) {
  ExVec r;
  for (int i = 0; i < 3; ++i) r[i] = a[i] * v[0] + a[3 + i] * v[1] + a[6 + i] * v[2];
  return r;
}

ExVec add(const ExVec& a, const ExVec& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}

ExVec scaled(const ExVec& a, const ex& s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}

ExVec cross(const ExVec& a, const ExVec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

ex dot(const ExVec& a, const ExVec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Rotation by the symbolic angle q about the numeric unit axis a (Rodrigues); with an axis
// along a coordinate direction the zero products vanish as they are built.
ExMat axis_rotation(const ExVec& a, const ex& q) {
  const ex c = GiNaC::cos(q), s = GiNaC::sin(q), t = 1 - c;
  return {t * a[0] * a[0] + c,        t * a[0] * a[1] - s * a[2], t * a[0] * a[2] + s * a[1],
          t * a[0] * a[1] + s * a[2], t * a[1] * a[1] + c,        t * a[1] * a[2] - s * a[0],
          t * a[0] * a[2] - s * a[1], t * a[1] * a[2] + s * a[0], t * a[2] * a[2] + c};
}

bool is_identity(const Mat3& m) {
  return m == Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1};
}

// The pose and twist of one frame: pose in the base frame, twist (omega, v of the frame's
// origin) in the frame itself.
struct FrameState {
  ExMat rotation;
  ExVec position;
  ExVec omega{0, 0, 0}, velocity{0, 0, 0};
};

class LagrangianBuilder {
 public:
  LagrangianBuilder(const RobotChain& chain, const std::vector<GiNaC::realsymbol>& q,
                    const std::vector<GiNaC::realsymbol>& dq, const Vec3& gravity)
      : chain_(chain), q_(q), dq_(dq), gravity_(numeric_vector(gravity)) {}

  ChainLagrangian build(bool damping) {
    states_.reserve(chain_.frames.size());
    states_.push_back(FrameState{numeric_matrix({1, 0, 0, 0, 1, 0, 0, 0, 1}), {0, 0, 0}});
    result_.frames.push_back(FramePosition{chain_.frames[0].link, {0, 0, 0}});
    result_.kinetic = 0;
    result_.potential = 0;
    result_.dissipation = 0;
    for (std::size_t k = 1; k < chain_.frames.size(); ++k) {
      states_.push_back(
          advance(chain_.frames[k], states_[static_cast<std::size_t>(chain_.frames[k].parent)]));
      result_.frames.push_back(FramePosition{chain_.frames[k].link, states_.back().position});
      if (chain_.frames[k].moving && chain_.frames[k].inertial)
        add_body(chain_.frames[k], states_.back());
    }
    if (damping) {
      for (std::size_t j = 0; j < chain_.joints.size(); ++j) {
        const ex d =
            parameter(identifier_of(chain_.joints[j].name) + "_damping", chain_.joints[j].damping);
        result_.dissipation += d * GiNaC::pow(dq_[j], 2) / 2;
      }
    }
    return result_;
  }

 private:
  ex parameter(const std::string& name, double value) {
    result_.parameters.push_back(RobotParameter{name, GiNaC::realsymbol(name), value});
    return result_.parameters.back().symbol;
  }

  // Forward recursion: the child's pose from the parent's, and its twist in its own frame,
  // omega = R' omega_parent + a dq (revolute), v = R' (v_parent + omega_parent x p) + a dq
  // (prismatic), with R, p the joint's transform from parent to child.
  FrameState advance(const ChainFrame& f, const FrameState& parent) {
    ExMat relative = numeric_matrix(f.rotation);
    ExVec offset = numeric_vector(f.xyz);
    const ExVec axis = numeric_vector(f.axis);
    const bool jointed = f.coordinate >= 0;
    const auto c = static_cast<std::size_t>(f.coordinate);
    const bool prismatic = jointed && chain_.joints[c].prismatic;
    if (jointed && !prismatic) {
      relative = is_identity(f.rotation) ? axis_rotation(axis, q_[c])
                                         : multiply(relative, axis_rotation(axis, q_[c]));
    }
    if (prismatic) offset = add(offset, scaled(rotate(relative, axis), q_[c]));
    FrameState s;
    s.rotation = multiply(parent.rotation, relative);
    s.position = add(parent.position, rotate(parent.rotation, offset));
    if (!f.moving) return s;
    s.omega = rotate_back(relative, parent.omega);
    s.velocity = rotate_back(relative, add(parent.velocity, cross(parent.omega, offset)));
    if (jointed && !prismatic) s.omega = add(s.omega, scaled(axis, dq_[c]));
    if (prismatic) s.velocity = add(s.velocity, scaled(axis, dq_[c]));
    return s;
  }

  // K += 1/2 m |v + omega x c|^2 + 1/2 omega' I_c omega, V -= m g . (p + R c), with the
  // inertia tensor I_c about the centre of mass turned from the inertial frame into the
  // link frame.
  void add_body(const ChainFrame& f, const FrameState& s) {
    const std::string id = identifier_of(f.link);
    const ChainInertial& in = *f.inertial;
    const ex m = parameter(id + "_m", in.mass);
    const ExVec c = {parameter(id + "_cx", in.com[0]), parameter(id + "_cy", in.com[1]),
                     parameter(id + "_cz", in.com[2])};
    const char* names[6] = {"_ixx", "_ixy", "_ixz", "_iyy", "_iyz", "_izz"};
    std::array<ex, 6> i6;
    for (std::size_t k = 0; k < 6; ++k) i6[k] = parameter(id + names[k], in.inertia[k]);
    ExMat inertia = {i6[0], i6[1], i6[2], i6[1], i6[3], i6[4], i6[2], i6[4], i6[5]};
    if (!is_identity(in.rotation)) {
      const ExMat r = numeric_matrix(in.rotation);
      ExMat rt;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) rt[3 * i + j] = r[3 * j + i];
      }
      inertia = multiply(multiply(r, inertia), rt);
    }
    const ExVec vc = add(s.velocity, cross(s.omega, c));
    result_.kinetic += m * dot(vc, vc) / 2 + dot(s.omega, rotate(inertia, s.omega)) / 2;
    const ExVec centre = add(s.position, rotate(s.rotation, c));
    result_.potential -= m * dot(gravity_, centre);
    result_.centres.push_back(FramePosition{f.link, centre});
  }

  const RobotChain& chain_;
  const std::vector<GiNaC::realsymbol>& q_;
  const std::vector<GiNaC::realsymbol>& dq_;
  const ExVec gravity_;
  std::vector<FrameState> states_;
  ChainLagrangian result_;
};

}  // namespace

GiNaC::numeric decimal_value(double v) {
  // The chain reader refuses every number that is not finite before it gets here.
  if (!std::isfinite(v)) throw std::domain_error("a URDF number is not finite");
  if (v == 0) return 0;
  char buffer[64];
  const char* end =
      std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::scientific).ptr;
  const std::string text(buffer, static_cast<std::size_t>(end - buffer));  // d.ddde[+-]xx
  const std::size_t e = text.find('e');
  std::string mantissa = text.substr(0, e);
  const long exponent = std::strtol(text.c_str() + e + 1, nullptr, 10);
  const std::size_t point = mantissa.find('.');
  long digits_after = 0;
  if (point != std::string::npos) {
    digits_after = static_cast<long>(mantissa.size() - point - 1);
    mantissa.erase(point, 1);
  }
  const GiNaC::numeric integer(mantissa.c_str());
  const long shift = exponent - digits_after;
  const GiNaC::numeric ten(10);
  return integer * ten.power(GiNaC::numeric(shift));
}

ChainLagrangian chain_lagrangian(const RobotChain& chain, const std::vector<GiNaC::realsymbol>& q,
                                 const std::vector<GiNaC::realsymbol>& dq, const Vec3& gravity,
                                 bool damping) {
  return LagrangianBuilder(chain, q, dq, gravity).build(damping);
}

}  // namespace pfgen
