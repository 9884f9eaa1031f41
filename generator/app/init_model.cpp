#include "pfgen/app/init_model.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "pfgen/analysis/along_path.hpp"
#include "pfgen/analysis/evaluation.hpp"
#include "pfgen/common/diagnostics.hpp"
#include "pfgen/common/text_safety.hpp"
#include "pfgen/control/control.hpp"
#include "pfgen/mechanics/mechanics.hpp"
#include "pfgen/mechanics/model_validation.hpp"
#include "pfgen/model/exact_double.hpp"
#include "pfgen/robot/urdf_chain.hpp"

namespace pfgen {

namespace fs = std::filesystem;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kCandidates = 64;  // configurations scored
constexpr int kTried = 8;        // best-scored ones whose circle is checked

// The circle pfgen init proposes: in the plane of base axes a and b (the horizontal x-y
// plane for a robot that reaches in 3D), around a point r before the tip along a.
struct Proposal {
  std::vector<double> seed;
  int p = 3;                // outputs: 3, or 2 for a tip that moves in one base plane
  int a = 0, b = 1, c = 2;  // the circle's plane (a, b) and its normal c
  double centre[3] = {0, 0, 0};
  double r = 0.1;
  std::string point;  // the output point: TIP (its frame's origin) or TIP_com
};

std::string model_name(const std::string& robot) {
  std::string name;
  for (const char ch : identifier_of(robot)) {
    name += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  if (name.empty() || !std::islower(static_cast<unsigned char>(name[0]))) name = "robot_" + name;
  return name.substr(0, 50) + "_circle";
}

std::string number(double v) {
  return fmt::format("{:.6g}", std::abs(v) < 5e-7 ? 0.0 : v);
}

// A TOML basic string: backslash, quote and control characters escaped (URDF names and paths
// may hold any of them).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7F) {
      out += fmt::format("\\u{:04X}", u);
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

// The model file's text for a proposal.
std::string model_text(const InitRequest& req, const RobotChain& chain,
                       const std::vector<std::pair<std::string, double>>& locked,
                       const std::string& urdf_relative, const Proposal& pr) {
  const char* axes = "xyz";
  const std::string& tip = pr.point;
  std::string s = fmt::format(
      "# A starter model for the robot \"{0}\" from its URDF, written by `pfgen init`. The "
      "point\n# {1} follows a circle of radius r around (centre), starting at the\n"
      "# configuration [check].seed, which pfgen chose inside the joint limits and away from\n"
      "# singular poses. Edit:\n"
      "#  - [parameters] and [path]: the circle's centre and radius, or a path of your own;\n"
      "#  - [output].y: expressions in link-frame positions LINK_x, LINK_y, LINK_z (and\n"
      "#    LINK_com_x, ...) of the links below;\n"
      "#  - [robot].actuated: the joints that have motors (default: all of the chain).\n"
      "# Then `pfgen check` says whether the path can be followed (docs/robots.md).\n",
      display_text(chain.robot_name), display_text(tip));
  s += fmt::format("name = {}\n", quoted(model_name(chain.robot_name)));
  s += fmt::format("description = {}\n\n",
                   quoted(one_line(display_text(chain.robot_name + " from its URDF, " + req.tip +
                                                " on a circle"))));
  s += "[parameters]\n";
  for (const int k : {pr.a, pr.b, pr.c}) {
    if (pr.p == 2 && k == pr.c) continue;
    s += fmt::format("c{} = {}\n", axes[k], number(pr.centre[k]));
  }
  s += fmt::format("r = {}\n\n[robot]\nurdf = {}\n", number(pr.r), quoted(urdf_relative));
  if (!req.base.empty()) s += fmt::format("base = {}\n", quoted(req.base));
  s += fmt::format("tip = {}\n", quoted(req.tip));
  if (!locked.empty()) {
    s += "# Movable joints off the chain, held still:\nlocked = {";
    for (std::size_t i = 0; i < locked.size(); ++i) {
      s += fmt::format("{} {} = {}", i ? "," : "", quoted(locked[i].first),
                       number(locked[i].second));
    }
    s += " }\n";
  }
  const char a = axes[pr.a], b = axes[pr.b], c = axes[pr.c];
  s += "\n[output]\n";
  if (pr.p == 3) {
    s += fmt::format("y = [\"{0}_{1}\", \"{0}_{2}\", \"{0}_{3}\"]\n", tip, a, b, c);
  } else {
    s += fmt::format("y = [\"{0}_{1}\", \"{0}_{2}\"]\n", tip, a, b);
  }
  s += "\n[path]\n";
  s += fmt::format("constraint = [\"(y1 - c{0})^2 + (y2 - c{1})^2 - r^2\"{2}]\n", a, b,
                   pr.p == 3 ? fmt::format(", \"y3 - c{}\"", c) : "");
  s += fmt::format("projection = \"r*atan2(y2 - c{1}, y1 - c{0})\"\n", a, b);
  s += fmt::format("curve = [\"c{0} + r*cos(theta/r)\", \"c{1} + r*sin(theta/r)\"{2}]\n", a, b,
                   pr.p == 3 ? fmt::format(", \"c{}\"", c) : "");
  s += "interval = [0, \"2*Pi*r\"]\nclosed = true\n\n[check]\nseed = [";
  for (std::size_t i = 0; i < pr.seed.size(); ++i) s += (i ? ", " : "") + number(pr.seed[i]);
  s += "]\nsamples = 128\n";
  return s;
}

// Derived once: the proposals differ only in parameter values and the seed.
struct Derivation {
  Model model;
  Mechanics mechanics;
  ControlQuantities control;
  std::unique_ptr<Evaluator> evaluator;
};

Derivation derive(const std::string& text, const std::string& path) {
  Derivation d;
  d.model = load_valid_model_from_string(text, path);
  d.mechanics = derive_mechanics(d.model);
  d.control = derive_control(d.model);
  d.evaluator = std::make_unique<Evaluator>(d.model, d.mechanics, d.control);
  return d;
}

// Deterministic configurations inside the joint limits (10% in from each end, and within
// +-2.5 rad or +-0.1 m where a joint has no limit), the first at the middle.
std::vector<Eigen::VectorXd> candidates(const Model& model) {
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  std::vector<Eigen::VectorXd> out;
  const long n = static_cast<long>(model.dof());
  for (int k = 0; k < kCandidates; ++k) {
    Eigen::VectorXd q(n);
    for (long i = 0; i < n; ++i) {
      const ChainJoint& j = model.robot_joints()[static_cast<std::size_t>(i)];
      const double wide = j.prismatic ? 0.1 : 2.5;
      double lo = j.lower ? *j.lower : -wide, hi = j.upper ? *j.upper : wide;
      lo = std::max(lo, -wide);
      hi = std::min(hi, wide);
      const double margin = 0.1 * (hi - lo);
      q[i] = k == 0 ? 0.5 * (lo + hi) : lo + margin + (hi - lo - 2 * margin) * uniform();
    }
    out.push_back(q);
  }
  return out;
}

// sigma_min / sigma_max of the tip's position Jacobian: 0 at a singular pose.
double dexterity(const Evaluator& ev, const Eigen::VectorXd& q, int rank) {
  Eigen::VectorXd y;
  Eigen::MatrixXd dh;
  ev.kinematics(q, y, dh);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(dh).singularValues();
  if (sv.size() < rank || !(sv[0] > 0)) return 0.0;
  return sv[rank - 1] / sv[0];
}

bool passes(const Model& model, const AlongPathResult& a) {
  return a.transversal_ok && a.joint_limits_ok && a.ik_failures.empty() &&
         (model.inputs() < model.outputs() || a.tangential_ok);
}

// The first proposal, among the best-scored configurations and two radii, whose circle
// passes the along-path check.
std::optional<Proposal> choose(Derivation& d, Proposal pr) {
  const Evaluator& ev = *d.evaluator;
  std::vector<std::pair<double, Eigen::VectorXd>> scored;
  for (const Eigen::VectorXd& q : candidates(d.model)) {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    ev.kinematics(q, y, dh);
    // A reaching robot's circle above its base (z up, as gravity has it), not under its mount.
    if (pr.p == 3 && !(y[2] > 0.05 * y.norm())) continue;
    scored.emplace_back(dexterity(ev, q, pr.p), q);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  for (int k = 0; k < kTried && k < static_cast<int>(scored.size()); ++k) {
    if (!(scored[static_cast<std::size_t>(k)].first > 1e-3)) break;
    const Eigen::VectorXd& q = scored[static_cast<std::size_t>(k)].second;
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    ev.kinematics(q, y, dh);
    const double reach = std::max(y.norm(), 0.05);
    for (const double fraction : {0.1, 0.05}) {
      pr.seed.assign(q.data(), q.data() + q.size());
      pr.r = fraction * reach;
      const int axes[3] = {pr.a, pr.b, pr.c};
      for (int i = 0; i < pr.p; ++i) pr.centre[axes[i]] = y[i];
      pr.centre[pr.a] -= pr.r;
      // The circle's parameters are the model's first ones (cx, cy, cz or two of them, r).
      std::vector<double> params = ev.parameters();
      for (int i = 0; i < pr.p; ++i) params[static_cast<std::size_t>(i)] = pr.centre[axes[i]];
      params[static_cast<std::size_t>(pr.p)] = pr.r;
      d.evaluator->set_parameters(params);
      d.model.seed = pr.seed;
      if (passes(d.model, check_along_path(d.model, *d.evaluator))) return pr;
    }
  }
  return std::nullopt;
}

// Whether the tip moves in one base plane: the base axis along which no configuration moves
// it (the normal of that plane), or nullopt for a tip that reaches in 3D.
std::optional<int> plane_normal(const Derivation& d) {
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  for (const Eigen::VectorXd& q : candidates(d.model)) {
    Eigen::VectorXd y;
    Eigen::MatrixXd dh;
    d.evaluator->kinematics(q, y, dh);
    moved += dh.rowwise().norm();
  }
  const double largest = moved.maxCoeff();
  for (int k = 0; k < 3; ++k) {
    if (moved[k] < 1e-9 * largest) return k;
  }
  return std::nullopt;
}

bool tip_has_mass(const RobotChain& chain, const std::string& tip) {
  for (const ChainFrame& f : chain.frames) {
    if (f.link == tip) return f.inertial.has_value() && f.moving;
  }
  return false;
}

bool write_file(const std::string& path, const std::string& text, bool force, std::ostream& err) {
  std::error_code ec;
  if (fs::exists(path, ec) && !force) {
    err << display_text(path) << ": error: exists; give --force to replace it\n";
    return false;
  }
  const fs::path target(path);
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::string pattern = (folder / ("." + target.filename().string() + ".pfgen-XXXXXX")).string();
  const int fd = mkstemp(pattern.data());
  if (fd < 0) {
    err << display_text(path) << ": error: cannot create a file in its folder\n";
    return false;
  }
  close(fd);
  {
    std::ofstream out(pattern, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) {
      fs::remove(pattern, ec);
      err << display_text(path) << ": error: cannot write\n";
      return false;
    }
  }
  fs::permissions(pattern,
                  fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                      fs::perms::others_read,
                  ec);
  fs::rename(pattern, path, ec);
  if (ec) {
    fs::remove(pattern, ec);
    err << display_text(path) << ": error: cannot replace it\n";
    return false;
  }
  return true;
}

}  // namespace

int run_init(const InitRequest& req, std::ostream& out, std::ostream& err) {
  const std::string shown = display_text(req.urdf);
  RobotChain chain;
  std::vector<std::pair<std::string, double>> locked;
  try {
    locked = joints_to_lock(req.urdf, req.base, req.tip);
    RobotRequest robot{req.base, req.tip, locked, std::nullopt};
    chain = read_robot_chain(req.urdf, robot);
  } catch (const RobotError& e) {
    err << shown;
    if (e.urdf_line > 0) err << ":" << e.urdf_line << ":" << e.urdf_column;
    err << ": error: " << display_text(e.what()) << "\n";
    return kExitBadInput;
  }
  const fs::path output = fs::absolute(req.output);
  std::error_code ec;
  if (!fs::is_directory(output.parent_path(), ec)) {
    err << display_text(req.output) << ": error: its folder does not exist\n";
    return kExitBadInput;
  }
  if (fs::exists(output, ec) && fs::equivalent(output, fs::absolute(req.urdf), ec)) {
    err << display_text(req.output) << ": error: is the URDF itself; the model needs a file of "
        << "its own\n";
    return kExitBadInput;
  }
  const std::string urdf_relative =
      fs::relative(fs::absolute(req.urdf), output.parent_path()).generic_string();
  try {
    Proposal pr;
    pr.seed.assign(chain.joints.size(), 0.0);
    pr.point = identifier_of(req.tip);
    std::optional<Proposal> chosen;
    // The tip link's origin first; where that does not move enough (a pendulum's last
    // frame sits on its joint), the tip link's centre of mass.
    for (const bool centre_of_mass : {false, true}) {
      if (centre_of_mass && !tip_has_mass(chain, req.tip)) break;
      pr.point = identifier_of(req.tip) + (centre_of_mass ? "_com" : "");
      pr.p = 3, pr.a = 0, pr.b = 1, pr.c = 2;
      Derivation d = derive(model_text(req, chain, locked, urdf_relative, pr), output.string());
      if (const auto normal = plane_normal(d)) {
        // A planar robot: the circle in its plane, two outputs.
        pr.p = 2;
        pr.c = *normal;
        pr.a = *normal == 0 ? 1 : 0;
        pr.b = *normal == 2 ? 1 : 2;
        d = derive(model_text(req, chain, locked, urdf_relative, pr), output.string());
      }
      chosen = choose(d, pr);
      if (chosen) break;
    }
    if (!chosen) {
      err << shown << ": error: found no configuration inside the joint limits from which a "
          << "circle around the tip of \"" << display_text(req.tip)
          << "\" passes the along-path check; write the model by hand (docs/robots.md)\n";
      return kExitBadInput;
    }
    const std::string text = model_text(req, chain, locked, urdf_relative, *chosen);
    // The file as written must pass `pfgen check`: derive it again from its own text.
    const Derivation written = derive(text, output.string());
    if (!passes(written.model, check_along_path(written.model, *written.evaluator))) {
      err << shown << ": error: the proposed model does not pass its own check (rounded "
          << "numbers); write the model by hand (docs/robots.md)\n";
      return kExitBadInput;
    }
    if (!write_file(req.output, text, req.force, err)) return kExitBadInput;
    if (!req.quiet) {
      out << "pfgen: wrote " << display_text(req.output) << " (" << chain.joints.size()
          << " joints, tip \"" << display_text(req.tip) << "\" on a circle of radius "
          << number(chosen->r) << "); next: pfgen check " << display_text(req.output) << "\n";
    }
    return kExitOk;
  } catch (const InputError& e) {
    err << e.what();
    return kExitBadInput;
  } catch (const RangeError& e) {
    // The URDF's numbers make a coefficient double cannot hold (no model file is written).
    err << shown << ": error: the code derived from this URDF's chain needs "
        << display_text(e.value()) << ", " << (e.overflow() ? "beyond" : "below")
        << " the range of " << e.type()
        << "; its numbers (masses, lengths, inertias) may need other units\n";
    return kExitBadInput;
  }
}

}  // namespace pfgen
