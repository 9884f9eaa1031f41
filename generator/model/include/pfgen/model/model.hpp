// A validated model: the typed form of a model file (see docs/model-format.md).
#pragma once

#include <ginac/ginac.h>

#include <optional>
#include <string>
#include <vector>

#include "pfgen/common/diagnostics.hpp"
#include "pfgen/model/expression_parser.hpp"
#include "pfgen/robot/urdf_chain.hpp"

namespace pfgen {

using SymbolList = std::vector<GiNaC::realsymbol>;
using ExprList = std::vector<GiNaC::ex>;

// An expression together with the place it came from, for later diagnostics.
struct LocatedExpr {
  GiNaC::ex value;
  SourcePos pos;
  std::string where;  // e.g. "[output].y[0]"
};

struct Parameter {
  std::string name;
  GiNaC::realsymbol symbol;
  GiNaC::ex definition;  // a number, or an expression in earlier parameters
  GiNaC::numeric exact;  // its value, exact where the definition is rational
  double value = 0.0;    // the double nearest to `exact` (the default in emitted Params)
  SourcePos pos = {};    // of its value in the file; none for a [robot] chain's

  // Defined by other parameters (`I1 = "m1*l1^2/12"`): emitted code computes it from them
  // instead of holding a field that could go stale.
  bool is_derived() const;
};

enum class ModelForm { kLagrangian, kEquations };

// A model's [robot] table, read: the URDF as the file names it, the chain base -> tip (one
// joint per coordinate, with its limits), gravity in the base frame, and whether the URDF's
// joint damping is modelled.
struct RobotModel {
  std::string urdf;
  RobotChain chain;
  Vec3 gravity{};
  bool damping = true;
};

// [check].samples per parameter of a set of dimension c > 1 when the file gives none: 32^2
// points for a surface, against 256 along a path.
inline constexpr int kSetSamplesPerParameter = 32;

struct Model {
  std::string file;
  std::string content_hash;  // model_hash of the file (and a robot's URDF), 16 hex digits
  std::string name;
  std::string description;
  // What the loader found suspicious but usable (a negative mass, say): printed by every
  // command as FILE:LINE:COL: warning: ..., not an error.
  std::vector<Diagnostic> warnings;

  std::vector<Parameter> parameters;
  SymbolList q;
  SymbolList dq;
  SymbolList u;

  ModelForm form = ModelForm::kLagrangian;
  // [lagrangian]
  LocatedExpr kinetic;
  LocatedExpr potential;
  LocatedExpr dissipation;
  // [equations]: N x N and N-vectors; coriolis empty when defaulted to Christoffel symbols
  std::vector<std::vector<LocatedExpr>> mass;
  std::vector<std::vector<LocatedExpr>> coriolis;
  std::vector<LocatedExpr> gravity;
  std::vector<LocatedExpr> damping;

  // [robot] (docs/robots.md); empty for a model without it. Its dynamics are computed from
  // the chain by Newton–Euler sweeps (newton_euler.hpp), not from kinetic/potential, which
  // are kept for the energy and for small chains' symbolic conditions.
  std::optional<RobotModel> robot;

  std::vector<LocatedExpr> forces;  // N generalized forces, linear in u
  std::vector<LocatedExpr> output;  // h(q), p entries

  // [path]
  SymbolList y;  // y1 .. yp, the names the path expressions use
  // The set's parameters (docs/sets.md): c of them for a set of dimension
  // c = p - (number of constraints), each with its interval and whether it is closed. A path
  // is c = 1, and theta, theta_name, interval_begin/end and closed repeat its one parameter.
  struct SetParameter {
    GiNaC::realsymbol symbol;
    std::string name;
    std::optional<LocatedExpr> begin, end;
    bool closed = false;
  };
  std::vector<SetParameter> set_parameters;
  GiNaC::realsymbol theta;
  std::string theta_name = "theta";
  std::vector<LocatedExpr> constraint;        // s(y), p - c entries
  std::optional<LocatedExpr> projection;      // varpi(y) of a path (c = 1)
  std::vector<LocatedExpr> projections;       // varpi(y), c entries (or none)
  std::vector<LocatedExpr> curve;             // sigma(theta), p entries or empty
  std::optional<LocatedExpr> interval_begin;  // of curve; [0, length] for waypoints
  std::optional<LocatedExpr> interval_end;
  bool closed = false;
  // [path].waypoints (docs/paths.md): a path given by points, through which a spline is
  // fitted (pfgen/path/waypoint_spline.hpp); constraint, projection and curve stay empty.
  struct Waypoints {
    std::vector<std::vector<double>> points;  // p numbers each, checked by waypoint_problem
    std::string csv;                          // the CSV as the model names it; empty inline
    SourcePos pos;                            // of [path].waypoints
  };
  std::optional<Waypoints> waypoints;

  // [check]
  std::vector<double> seed;  // N values, or empty
  int samples = 256;         // along a path; per parameter on a set (kSetSamplesPerParameter)
  std::vector<int> hold;     // coordinate indices kept at their seed values
  SourcePos check_pos;

  // [units] (optional): labels for plots and the emitted constants kOutputUnit, ...; an
  // empty string is "no unit given". Defaults: outputs and the projection in metres, a
  // robot's coordinates in rad or m and its inputs in N m or N.
  struct Units {
    std::string output = "m";
    std::vector<std::string> coordinates;  // dof entries
    std::vector<std::string> inputs;       // inputs() entries
    std::string projection = "m";
    std::string constraint;  // of s(y), e.g. "m^2"
  } units;

  // [sketch] (optional): the mechanism as points (2 or 3 coordinates each, expressions in q
  // and the parameters) joined by polylines through their indices, for pfsim's animation. A
  // [robot] without it is sketched by its link frames' origins, base to tip.
  std::vector<std::vector<LocatedExpr>> sketch_points;
  std::vector<std::vector<int>> sketch_lines;

  // The smallest and largest numbers the file writes, where range errors are reported.
  NumberExtremes numbers;

  // [report] (optional): the plane of the singularity map, an output-space point and two
  // independent directions (p entries each); empty = the path's plane (see singularity_map).
  std::vector<double> map_origin;
  std::vector<std::vector<double>> map_axes;

  std::size_t dof() const { return q.size(); }
  std::size_t inputs() const { return u.size(); }
  std::size_t outputs() const { return output.size(); }
  // A waypoint path has both: theta* is its projection and the spline its curve.
  bool has_projection() const { return !projections.empty() || waypoints.has_value(); }
  bool has_curve() const { return !curve.empty() || waypoints.has_value(); }
  bool has_waypoints() const { return waypoints.has_value(); }
  // c: 1 for a path, 2 for a surface, ... (docs/sets.md).
  // 1 too while [output] or [robot] failed to give p > the number of constraints (that error
  // is reported; the unsigned difference would wrap to 2^64 - 1).
  std::size_t set_dimension() const {
    if (has_waypoints() || constraint.empty() || outputs() <= constraint.size()) return 1;
    return outputs() - constraint.size();
  }
  // The chain's joints (one per coordinate); empty without [robot].
  const std::vector<ChainJoint>& robot_joints() const;

  // Parameter symbols in declaration order.
  SymbolList parameter_symbols() const;
  // Default parameter values, with `overrides` (name -> value) applied; parameters
  // defined by expressions are re-evaluated from the overridden ones unless overridden
  // themselves.
  std::vector<double> parameter_values(
      const std::vector<std::pair<std::string, double>>& overrides = {}) const;
};

}  // namespace pfgen
