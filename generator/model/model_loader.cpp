#include "pfgen/model/model_loader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <set>
#include <sstream>

#include "pfgen/common/fnv1a.hpp"
#include "pfgen/common/nearest_name.hpp"
#include "pfgen/common/text_safety.hpp"
#include "pfgen/model/cpp_names.hpp"
#include "pfgen/model/exact_double.hpp"
#include "pfgen/model/expression_parser.hpp"
#include "pfgen/model/parameter_plausibility.hpp"
#include "pfgen/model/waypoint_file.hpp"
#include "pfgen/path/waypoint_spline.hpp"
#include "robot_section.hpp"
#include "toml_position.hpp"

namespace pfgen {
namespace {

using GiNaC::ex;

// Table entries in file order (toml++ keeps tables sorted by key).
std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (auto&& [k, v] : t) entries.emplace_back(&k, &v);
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& ra = a.first->source().begin;
    const auto& rb = b.first->source().begin;
    return ra.line != rb.line ? ra.line < rb.line : ra.column < rb.column;
  });
  return entries;
}

// A name as a message quotes it: names over the length limit are cut, so that one bad
// name does not fill the terminal.
std::string quote_name(const std::string& name) {
  if (name.size() <= kMaxNameLength) return "\"" + name + "\"";
  return fmt::format("\"{}...\"", name.substr(0, 16));
}

struct DeclaredName {
  std::string name;
  SourcePos pos;
  std::string where;
  NameUse use = NameUse::kUnemitted;
};

class Loader {
 public:
  Loader(Model& model, Diagnostics& diagnostics, std::string path, const std::string& source)
      : m_(model), diag_(diagnostics), path_(std::move(path)), source_(source) {}

  void load(const toml::table& root) {
    check_keys(root, "the top level",
               {"name", "description", "parameters", "coordinates", "lagrangian", "equations",
                "inputs", "output", "path", "check", "report", "robot", "units", "sketch"});
    load_name(root);
    load_description(root);
    load_parameters(root);
    warn_implausible_parameters(m_);
    const bool robot = root.get("robot") != nullptr;
    if (robot) {
      load_robot(root);
    } else {
      load_coordinates(root);
      load_inputs_names(root);
    }
    check_declared_names();
    build_scope();
    if (!robot) {
      load_dynamics(root);
      load_forces(root);
    }
    load_output(root);
    load_path(root);
    load_check(root);
    load_report(root);
    load_units(root);
    load_sketch(root);
  }

 private:
  // ---- generic helpers -------------------------------------------------------------
  void check_keys(const toml::table& t, const std::string& table_name,
                  std::initializer_list<const char*> allowed) {
    const std::vector<std::string> known(allowed.begin(), allowed.end());
    for (auto&& [k, v] : t) {
      (void)v;
      bool ok = false;
      for (const char* a : allowed) ok = ok || k.str() == a;
      if (!ok) {
        diag_.error(pos_of(k.source()),
                    fmt::format("unknown key {} in {}{}", quote_name(std::string(k.str())),
                                table_name, did_you_mean(std::string(k.str()), known)));
      }
    }
  }

  const toml::table* table_at(const toml::table& root, const char* key, bool required) {
    const toml::node* n = root.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required table [{}]", key));
      return nullptr;
    }
    if (!n->is_table()) {
      diag_.error(pos_of(*n), fmt::format("\"{}\" must be a table", key));
      return nullptr;
    }
    return n->as_table();
  }

  std::optional<std::string> string_at(const toml::table& t, const char* key,
                                       const std::string& where, bool required) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required key {}", where));
      return std::nullopt;
    }
    if (!n->is_string()) {
      diag_.error(pos_of(*n), fmt::format("{} must be a string", where));
      return std::nullopt;
    }
    return n->as_string()->get();
  }

  std::optional<std::vector<DeclaredName>> names_at(const toml::table& t, const char* key,
                                                    const std::string& where, bool required) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required key {}", where));
      return std::nullopt;
    }
    if (!n->is_array()) {
      diag_.error(pos_of(*n), fmt::format("{} must be an array of names", where));
      return std::nullopt;
    }
    // Entries that are strings are kept even when others are not, so that later
    // expressions do not report their names as unknown; counts are then unreliable.
    std::vector<DeclaredName> names;
    const toml::array& a = *n->as_array();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const toml::node& e = a[i];
      if (!e.is_string()) {
        diag_.error(pos_of(e), fmt::format("{}[{}] must be a string", where, i));
        incomplete_ = true;
        continue;
      }
      names.push_back(
          DeclaredName{e.as_string()->get(), pos_of(e), fmt::format("{}[{}]", where, i)});
    }
    return names;
  }

  // The text of an expression node (string or number) and whether columns are exact.
  // The file position of each byte of a string value whose source `r` spans it without
  // escapes (a literal string, or a basic one without backslashes; one line or several):
  // an error in a long kinetic energy points into it. Empty when that cannot be known.
  std::vector<SourcePos> byte_positions(const toml::source_region& r, const std::string& value) {
    std::size_t at = 0;  // the byte of line r.begin.line, column r.begin.column
    for (std::uint32_t line = 1; line < r.begin.line; ++line) {
      at = source_.find('\n', at);
      if (at == std::string::npos) return {};
      ++at;
    }
    for (std::uint32_t column = 1; column < r.begin.column; ++column, ++at) {
      if (at >= source_.size() || static_cast<unsigned char>(source_[at]) >= 0x80) return {};
    }
    std::string delimiter;
    for (const char* d : {"\"\"\"", "'''", "\"", "'"}) {
      if (source_.compare(at, std::strlen(d), d) == 0) {
        delimiter = d;
        break;
      }
    }
    if (delimiter.empty()) return {};
    SourcePos pos{static_cast<int>(r.begin.line),
                  static_cast<int>(r.begin.column + delimiter.size())};
    at += delimiter.size();
    if (delimiter.size() == 3 && source_.compare(at, 1, "\n") == 0) {  // TOML trims it
      ++at;
      ++pos.line;
      pos.column = 1;
    }
    // The value must be the source's bytes as they are: no escapes, no rewritten line ends.
    if (source_.compare(at, value.size(), value) != 0 ||
        source_.compare(at + value.size(), delimiter.size(), delimiter) != 0) {
      return {};
    }
    std::vector<SourcePos> positions;
    positions.reserve(value.size() + 1);
    for (std::size_t i = 0; i <= value.size(); ++i) {
      positions.push_back(pos);
      if (i < value.size() && value[i] == '\n') {
        ++pos.line;
        pos.column = 1;
      } else {
        ++pos.column;
      }
    }
    return positions;
  }

  std::optional<ExpressionText> expression_text(const toml::node& n, const std::string& where) {
    ExpressionText text;
    text.pos = pos_of(n);
    if (n.is_string()) {
      text.text = n.as_string()->get();
      const auto& r = n.source();
      // A one-line string whose source span is its text plus two quotes has no escapes.
      text.exact_columns =
          r.begin.line == r.end.line && r.end.column - r.begin.column == text.text.size() + 2;
      text.positions = byte_positions(r, text.text);
      return text;
    }
    if (n.is_integer()) {
      text.text = std::to_string(n.as_integer()->get());
      return text;
    }
    if (n.is_floating_point()) {
      const double v = n.as_floating_point()->get();
      if (!std::isfinite(v)) {
        diag_.error(text.pos, fmt::format("{} must be a finite number", where));
        return std::nullopt;
      }
      // Shortest text that reads back to the same double, so 0.32 stays exactly 32/100.
      // The parser checks its range (a subnormal 1e-310 is refused there).
      char buffer[64];
      const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
      text.text.assign(buffer, end);
      return text;
    }
    diag_.error(text.pos, fmt::format("{} must be an expression (a string or a number)", where));
    return std::nullopt;
  }

  std::optional<LocatedExpr> expression(const toml::node& n, const std::string& where,
                                        unsigned allowed, const std::string& allowed_text) {
    auto text = expression_text(n, where);
    if (!text) return std::nullopt;
    ExpressionContext context{where, allowed, allowed_text, &m_.numbers};
    auto value = parse_expression(*text, scope_, context, diag_);
    if (!value) return std::nullopt;
    return LocatedExpr{*value, text->pos, where};
  }

  std::optional<LocatedExpr> expression_at(const toml::table& t, const char* key,
                                           const std::string& where, unsigned allowed,
                                           const std::string& allowed_text, bool required) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required key {}", where));
      return std::nullopt;
    }
    return expression(*n, where, allowed, allowed_text);
  }

  // An array of expressions; `expected` < 0 means any length.
  std::optional<std::vector<LocatedExpr>> expression_list(const toml::table& t, const char* key,
                                                          const std::string& where,
                                                          unsigned allowed,
                                                          const std::string& allowed_text,
                                                          bool required, long expected,
                                                          const std::string& expected_text) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required key {}", where));
      return std::nullopt;
    }
    if (!n->is_array()) {
      diag_.error(pos_of(*n), fmt::format("{} must be an array of expressions", where));
      return std::nullopt;
    }
    const toml::array& a = *n->as_array();
    if (expected >= 0 && static_cast<long>(a.size()) != expected) {
      diag_.error(pos_of(*n), fmt::format("{} has {} entr{}, expected {} ({})", where, a.size(),
                                          a.size() == 1 ? "y" : "ies", expected, expected_text));
      return std::nullopt;
    }
    std::vector<LocatedExpr> list;
    bool ok = true;
    for (std::size_t i = 0; i < a.size(); ++i) {
      auto e = expression(a[i], fmt::format("{}[{}]", where, i), allowed, allowed_text);
      if (e) {
        list.push_back(*e);
      } else {
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return list;
  }

  std::optional<std::vector<std::vector<LocatedExpr>>> expression_matrix(
      const toml::table& t, const char* key, const std::string& where, unsigned allowed,
      const std::string& allowed_text, bool required) {
    const toml::node* n = t.get(key);
    if (n == nullptr) {
      if (required) diag_.error(fmt::format("missing required key {}", where));
      return std::nullopt;
    }
    const long dof = static_cast<long>(m_.q.size());
    if (!n->is_array() || n->as_array()->size() != static_cast<std::size_t>(dof)) {
      diag_.error(pos_of(*n),
                  fmt::format("{} must be an array of {} rows (N x N, N = {})", where, dof, dof));
      return std::nullopt;
    }
    std::vector<std::vector<LocatedExpr>> rows;
    bool ok = true;
    const toml::array& a = *n->as_array();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const toml::node& row = a[i];
      if (!row.is_array() || row.as_array()->size() != static_cast<std::size_t>(dof)) {
        diag_.error(pos_of(row),
                    fmt::format("{}[{}] must be an array of {} expressions", where, i, dof));
        ok = false;
        continue;
      }
      std::vector<LocatedExpr> r;
      for (std::size_t j = 0; j < static_cast<std::size_t>(dof); ++j) {
        auto e = expression((*row.as_array())[j], fmt::format("{}[{}][{}]", where, i, j), allowed,
                            allowed_text);
        if (e) {
          r.push_back(*e);
        } else {
          ok = false;
        }
      }
      rows.push_back(std::move(r));
    }
    if (!ok) return std::nullopt;
    return rows;
  }

  // ---- sections --------------------------------------------------------------------
  void load_name(const toml::table& root) {
    auto name = string_at(root, "name", "name", true);
    if (!name) return;
    const SourcePos p = pos_of(*root.get("name"));
    bool lower = !name->empty() &&
                 (std::islower(static_cast<unsigned char>((*name)[0])) || (*name)[0] == '_');
    for (char c : *name) {
      lower = lower && (std::islower(static_cast<unsigned char>(c)) ||
                        std::isdigit(static_cast<unsigned char>(c)) || c == '_');
    }
    if (!lower) {
      diag_.error(p, fmt::format("name {} must be a lower-case C++ identifier "
                                 "([a-z_][a-z0-9_]*)",
                                 quote_name(*name)));
    } else if (auto reason = unusable_name_reason(*name, NameUse::kNamespace)) {
      diag_.error(p, fmt::format("name {} is {}", quote_name(*name), *reason));
    }
    m_.name = *name;
  }

  // Free text, shown in emitted comments and reports: printable, on any number of lines.
  void load_description(const toml::table& root) {
    auto d = string_at(root, "description", "description", false);
    if (!d) return;
    if (auto bad = find_unsafe_character(*d, true)) {
      const toml::node& n = *root.get("description");
      SourcePos p = pos_of(n);
      const auto& r = n.source();
      // Columns are exact for a one-line string without escapes (see expression_text).
      if (r.begin.line == r.end.line && r.end.column - r.begin.column == d->size() + 2) {
        p.column += 1 + static_cast<int>(bad->offset);
      }
      diag_.error(p, fmt::format("description contains {}, which may not appear in emitted "
                                 "code or reports",
                                 bad->what));
      return;
    }
    m_.description = *d;
  }

  void load_parameters(const toml::table& root) {
    const toml::table* t = table_at(root, "parameters", false);
    if (t == nullptr) return;
    Scope earlier;
    std::vector<std::pair<std::string, double>> values;
    for (auto [key, node] : in_file_order(*t)) {
      const std::string name(key->str());
      const std::string where = "[parameters]." + name;
      declared_.push_back({name, pos_of(key->source()), where, NameUse::kField});
      Parameter param{name, GiNaC::realsymbol(name), ex(0), 0.0};
      auto text = expression_text(*node, where);
      std::optional<ex> definition;
      if (text) {
        definition = parse_expression(*text, earlier,
                                      {where, static_cast<unsigned>(NameKind::kParameter),
                                       "numbers and earlier parameters", &m_.numbers},
                                      diag_);
      }
      if (definition) {
        param.definition = *definition;
        param.pos = text->pos;
        evaluate_parameter(param, text->pos);
      }
      earlier.add(name, param.symbol, NameKind::kParameter);
      m_.parameters.push_back(param);
    }
  }

  // The exact value of a parameter from the exact values of the earlier ones (a long chain
  // of definitions accumulates no rounding), then the nearest double.
  void evaluate_parameter(Parameter& param, SourcePos pos) {
    try {
      // Transcendental values (sin(1e100), exp(1e-300) - 1) to the precision they need.
      param.exact = precise_value(param.definition.subs(exact_values_));
      exact_values_[param.symbol] = param.exact;
      param.value = exact_to_double(param.exact);
    } catch (const RangeError& e) {
      diag_.error(pos, fmt::format("parameter {} is {}, outside the range of double (magnitude "
                                   "2.2e-308 to 1.8e308)",
                                   param.name, e.value()));
    } catch (const std::domain_error& e) {
      diag_.error(pos, fmt::format("parameter {} {}", param.name, e.what()));
    } catch (const std::exception&) {
      diag_.error(pos, fmt::format("parameter {} cannot be evaluated", param.name));
    }
  }

  // [robot] in place of [coordinates], [inputs] and [lagrangian]/[equations]: all of them
  // come from the URDF chain (robot_section.hpp).
  void load_robot(const toml::table& root) {
    const toml::node& node = *root.get("robot");
    for (const char* derived : {"coordinates", "inputs", "lagrangian", "equations"}) {
      if (const toml::node* n = root.get(derived)) {
        diag_.error(pos_of(*n), fmt::format("a model with [robot] has no [{}]: the URDF chain "
                                            "gives it",
                                            derived));
      }
    }
    auto section = load_robot_section(node, path_, diag_);
    if (!section) {
      incomplete_ = true;
      robot_failed_ = true;  // its link-frame names are unknown: [output] is not read
      return;
    }
    // The URDF is part of the model: its hash is in the model's content hash.
    std::ifstream urdf(std::filesystem::path(path_).parent_path() / section->urdf,
                       std::ios::binary);
    m_.content_hash =
        model_hash_with(m_.content_hash, std::string(std::istreambuf_iterator<char>(urdf), {}));
    const SourcePos at = pos_of(node);
    for (const std::string& warning : section->chain.warnings) {
      m_.warnings.push_back(Diagnostic{
          section->urdf_pos, fmt::format("[robot] (URDF \"{}\"): {}", display_text(section->urdf),
                                         display_text(warning))});
    }
    const ChainLagrangian& lag = section->lagrangian;
    for (const RobotParameter& rp : lag.parameters) {
      declared_.push_back({rp.name, at, "[robot] (a URDF number)", NameUse::kField});
      Parameter param{rp.name, rp.symbol, decimal_value(rp.value), 0.0};
      evaluate_parameter(param, at);
      m_.parameters.push_back(param);
    }
    for (std::size_t i = 0; i < section->q.size(); ++i) {
      const ChainJoint& j = section->chain.joints[i];
      const std::string where = fmt::format("[robot] (joint \"{}\")", display_text(j.name));
      declared_.push_back({section->q[i].get_name(), at, where});
      declared_.push_back({section->dq[i].get_name(), at, "the velocity of " + where});
      m_.q.push_back(section->q[i]);
      m_.dq.push_back(section->dq[i]);
    }
    for (std::size_t i = 0; i < section->q.size(); ++i) {
      const ChainJoint& j = section->chain.joints[i];
      if (!j.actuated) {
        m_.forces.push_back({ex(0), at, fmt::format("[robot] (joint \"{}\")", j.name)});
        continue;
      }
      const std::string name = "tau_" + identifier_of(j.name);
      declared_.push_back(
          {name, at, fmt::format("the input of [robot] (joint \"{}\")", display_text(j.name))});
      m_.u.emplace_back(name);
      m_.forces.push_back({m_.u.back(), at, "[robot] (input " + name + ")"});
    }
    std::vector<std::pair<std::string, const FramePosition*>> points;
    for (const FramePosition& f : lag.frames) points.emplace_back(identifier_of(f.link), &f);
    for (const FramePosition& f : lag.centres)
      points.emplace_back(identifier_of(f.link) + "_com", &f);
    for (const auto& [id, point] : points) {
      const FramePosition& f = *point;
      for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::string name = id + "_" + "xyz"[axis];
        declared_.push_back({name, at, fmt::format("[robot] (link \"{}\")", display_text(f.link))});
        frames_.emplace_back(name, f.value[axis]);
      }
    }
    m_.form = ModelForm::kLagrangian;
    m_.kinetic = {lag.kinetic, at, "[robot] (kinetic energy)"};
    m_.potential = {lag.potential, at, "[robot] (potential energy)"};
    m_.dissipation = {lag.dissipation, at, "[robot] (joint damping)"};
    m_.robot = RobotModel{section->urdf, section->chain, section->gravity, section->damping};
  }

  void load_coordinates(const toml::table& root) {
    const toml::table* t = table_at(root, "coordinates", true);
    if (t == nullptr) return;
    check_keys(*t, "[coordinates]", {"q", "dq"});
    auto q = names_at(*t, "q", "[coordinates].q", true);
    if (!q) return;
    if (q->empty()) {
      diag_.error(pos_of(*t->get("q")), "[coordinates].q must name at least one coordinate");
      return;
    }
    if (q->size() > kMaxDimension) {
      diag_.error(pos_of(*t->get("q")), fmt::format("[coordinates].q has {} coordinates; pfgen "
                                                    "supports at most {}",
                                                    q->size(), kMaxDimension));
      incomplete_ = true;
      return;
    }
    for (const auto& n : *q) {
      declared_.push_back(n);
      m_.q.emplace_back(n.name);
    }
    auto dq = names_at(*t, "dq", "[coordinates].dq", false);
    if (dq) {
      if (dq->size() != q->size()) {
        diag_.error(pos_of(*t->get("dq")),
                    fmt::format("[coordinates].dq has {} names, expected {} (one per coordinate)",
                                dq->size(), q->size()));
        return;
      }
      for (const auto& n : *dq) {
        declared_.push_back(n);
        m_.dq.emplace_back(n.name);
      }
    } else {
      for (const auto& n : *q) {
        declared_.push_back({"d" + n.name, n.pos, "the velocity of " + n.where});
        m_.dq.emplace_back("d" + n.name);
      }
    }
  }

  void load_inputs_names(const toml::table& root) {
    inputs_ = table_at(root, "inputs", true);
    if (inputs_ == nullptr) return;
    check_keys(*inputs_, "[inputs]", {"u", "forces"});
    auto u = names_at(*inputs_, "u", "[inputs].u", true);
    if (!u) return;
    if (u->empty()) {
      diag_.error(pos_of(*inputs_->get("u")), "[inputs].u must name at least one input");
      return;
    }
    if (u->size() > kMaxDimension) {
      diag_.error(pos_of(*inputs_->get("u")), fmt::format("[inputs].u has {} inputs; pfgen "
                                                          "supports at most {}",
                                                          u->size(), kMaxDimension));
      incomplete_ = true;
      return;
    }
    for (const auto& n : *u) {
      declared_.push_back(n);
      m_.u.emplace_back(n.name);
    }
  }

  void check_declared_names() {
    std::map<std::string, const DeclaredName*> seen;
    for (const auto& d : declared_) {
      if (d.name.size() > kMaxNameLength) {
        diag_.error(d.pos, fmt::format("{} is {} characters long; names may have at most {}",
                                       quote_name(d.name), d.name.size(), kMaxNameLength));
        continue;
      }
      if (!is_identifier(d.name)) {
        diag_.error(d.pos, fmt::format("\"{}\" in {} is not an identifier ([A-Za-z_][A-Za-z0-9_]*)",
                                       d.name, d.where));
        continue;
      }
      if (auto reason = unusable_name_reason(d.name, d.use)) {
        diag_.error(d.pos, fmt::format("\"{}\" in {} is {}", d.name, d.where, *reason));
        continue;
      }
      if (is_reserved_expression_name(d.name)) {
        diag_.error(d.pos, fmt::format("\"{}\" in {} is reserved by the expression language "
                                       "(a constant or function)",
                                       d.name, d.where));
        continue;
      }
      auto [it, inserted] = seen.emplace(d.name, &d);
      if (!inserted) {
        diag_.error(d.pos, fmt::format("\"{}\" in {} is already declared in {}", d.name, d.where,
                                       it->second->where));
      }
    }
  }

  void build_scope() {
    for (const auto& p : m_.parameters) scope_.add(p.name, p.symbol, NameKind::kParameter);
    for (const auto& s : m_.q) scope_.add(s.get_name(), s, NameKind::kCoordinate);
    for (const auto& s : m_.dq) scope_.add(s.get_name(), s, NameKind::kVelocity);
    for (const auto& s : m_.u) scope_.add(s.get_name(), s, NameKind::kInput);
    // A link frame's position is a function of the coordinates.
    for (const auto& [name, value] : frames_) scope_.add(name, value, NameKind::kCoordinate);
  }

  void load_dynamics(const toml::table& root) {
    const toml::table* lag = table_at(root, "lagrangian", false);
    const toml::table* eqs = table_at(root, "equations", false);
    if (lag != nullptr && eqs != nullptr) {
      diag_.error(pos_of(*root.get("equations")),
                  "a model has either [lagrangian] or [equations], not both");
      return;
    }
    if (lag == nullptr && eqs == nullptr) {
      if (root.get("lagrangian") == nullptr && root.get("equations") == nullptr) {
        diag_.error("missing [lagrangian] or [equations]");
      }
      return;
    }
    if (m_.q.empty()) return;
    const unsigned pcv = NameKind::kParameter | NameKind::kCoordinate | NameKind::kVelocity;
    const unsigned pc = NameKind::kParameter | NameKind::kCoordinate;
    const std::string pcv_text = "parameters, coordinates and velocities";
    const std::string pc_text = "parameters and coordinates";
    if (lag != nullptr) {
      m_.form = ModelForm::kLagrangian;
      check_keys(*lag, "[lagrangian]", {"kinetic", "potential", "dissipation"});
      if (auto k = expression_at(*lag, "kinetic", "[lagrangian].kinetic", pcv, pcv_text, true)) {
        m_.kinetic = *k;
      }
      m_.potential = expression_at(*lag, "potential", "[lagrangian].potential", pc, pc_text, false)
                         .value_or(LocatedExpr{ex(0), pos_of(*lag), "[lagrangian].potential"});
      m_.dissipation =
          expression_at(*lag, "dissipation", "[lagrangian].dissipation", pcv, pcv_text, false)
              .value_or(LocatedExpr{ex(0), pos_of(*lag), "[lagrangian].dissipation"});
      return;
    }
    m_.form = ModelForm::kEquations;
    check_keys(*eqs, "[equations]", {"mass", "coriolis", "gravity", "damping"});
    const long dof = static_cast<long>(m_.q.size());
    if (auto mass = expression_matrix(*eqs, "mass", "[equations].mass", pc, pc_text, true)) {
      m_.mass = *mass;
    }
    if (auto c =
            expression_matrix(*eqs, "coriolis", "[equations].coriolis", pcv, pcv_text, false)) {
      m_.coriolis = *c;
    }
    const std::string n_text = "one per coordinate";
    auto zeros = [&](const std::string& where) {
      std::vector<LocatedExpr> z;
      for (long i = 0; i < dof; ++i) z.push_back({ex(0), pos_of(*eqs), where});
      return z;
    };
    m_.gravity =
        expression_list(*eqs, "gravity", "[equations].gravity", pc, pc_text, false, dof, n_text)
            .value_or(zeros("[equations].gravity"));
    m_.damping =
        expression_list(*eqs, "damping", "[equations].damping", pcv, pcv_text, false, dof, n_text)
            .value_or(zeros("[equations].damping"));
  }

  void load_forces(const toml::table&) {
    if (inputs_ == nullptr || m_.q.empty() || m_.u.empty()) return;
    const long dof = static_cast<long>(m_.q.size());
    const unsigned allowed = NameKind::kParameter | NameKind::kCoordinate | NameKind::kInput;
    if (inputs_->get("forces") == nullptr) {
      if (incomplete_) return;  // counts unreliable; the name lists were reported
      if (m_.u.size() != m_.q.size()) {
        diag_.error(pos_of(*inputs_->get("u")),
                    fmt::format("[inputs].forces is required when the number of inputs ({}) "
                                "differs from the number of coordinates ({})",
                                m_.u.size(), m_.q.size()));
        return;
      }
      for (std::size_t i = 0; i < m_.u.size(); ++i) {
        m_.forces.push_back(
            {m_.u[i], pos_of(*inputs_->get("u")), fmt::format("[inputs].u[{}]", i)});
      }
      return;
    }
    auto forces = expression_list(*inputs_, "forces", "[inputs].forces", allowed,
                                  "parameters, coordinates and inputs", true, dof,
                                  "one generalized force per coordinate");
    if (forces) m_.forces = *forces;
  }

  void load_output(const toml::table& root) {
    const toml::table* t = table_at(root, "output", true);
    if (t == nullptr) return;
    check_keys(*t, "[output]", {"y"});
    const toml::node* raw = t->get("y");
    if (raw != nullptr && raw->is_array()) output_count_ = raw->as_array()->size();
    if (robot_failed_) return;
    auto y = expression_list(*t, "y", "[output].y", NameKind::kParameter | NameKind::kCoordinate,
                             "coordinates and parameters", true, -1, "");
    if (output_count_ > kMaxDimension) {
      diag_.error(pos_of(*raw), fmt::format("[output].y has {} entries; pfgen supports at most {}",
                                            output_count_, kMaxDimension));
      output_count_ = 0;
      return;
    }
    if (output_count_ < 2 && raw != nullptr && raw->is_array()) {
      diag_.error(
          pos_of(*raw),
          fmt::format("[output].y has {} entr{}; a path needs an output of dimension p >= 2",
                      output_count_, output_count_ == 1 ? "y" : "ies"));
      return;
    }
    if (y) m_.output = *y;
  }

  void load_path(const toml::table& root) {
    const toml::table* t = table_at(root, "path", true);
    if (t == nullptr) return;
    check_keys(
        *t, "[path]",
        {"constraint", "projection", "curve", "parameter", "interval", "closed", "waypoints"});
    // p from the array itself, so that a bad output entry does not make y_p unknown.
    const std::size_t p = output_count_;
    if (p < 2) return;  // the output was reported; its names are unknown
    Scope path_scope = scope_;
    for (std::size_t i = 0; i < p; ++i) {
      const std::string name = fmt::format("y{}", i + 1);
      m_.y.emplace_back(name);
      if (scope_.find(name) != nullptr) {
        diag_.error(pos_of(*t), fmt::format("the output name {} used by [path] is already declared "
                                            "by the model",
                                            name));
      }
      path_scope.add(name, m_.y.back(), NameKind::kOutput);
    }
    // The path's names (outputs, then the set's parameters) are in scope until the end.
    std::swap(scope_, path_scope);
    const std::string y_text = fmt::format("parameters and the outputs y1..y{}", p);
    const unsigned py = NameKind::kParameter | NameKind::kOutput;
    if (const toml::node* w = t->get("waypoints")) {
      add_set_parameters(nullptr, 1);  // [path].parameter does not go with waypoints
      load_closed(*t, 1);
      load_waypoints(*w, *t, p);
      std::swap(scope_, path_scope);
      return;
    }
    // c = p - (number of constraints): 1 for a path, more for a surface (docs/sets.md).
    std::size_t c = 1;
    if (auto s = expression_list(*t, "constraint", "[path].constraint", py, y_text, true, -1, "")) {
      const std::size_t k = s->size();
      if (k == 0 || k >= p) {
        diag_.error(pos_of(*t->get("constraint")),
                    p == 2 ? fmt::format("[path].constraint has {} entr{}, expected 1 (p - 1 "
                                         "constraints)",
                                         k, k == 1 ? "y" : "ies")
                           : fmt::format("[path].constraint has {} entr{}, expected 1 to {} (p - "
                                         "c constraints for a set of dimension c)",
                                         k, k == 1 ? "y" : "ies", p - 1));
        // c is unknown: the rest of [path] cannot be judged against it.
        add_set_parameters(nullptr, 1);
        std::swap(scope_, path_scope);
        return;
      }
      m_.constraint = *s;
      c = p - k;
      // A path's scalar forms beside too few constraints: a constraint is missing, rather
      // than a set meant (which gives every key one entry per dimension).
      if (c > 1 && written_for_a_path(*t)) {
        diag_.error(pos_of(*t->get("constraint")),
                    fmt::format("[path].constraint has {} entr{}, expected {} (p - 1 constraints); "
                                "for a set of dimension {}, give projection, parameter, interval "
                                "and closed one entry per dimension (docs/sets.md)",
                                k, k == 1 ? "y" : "ies", p - 1, c));
        m_.constraint.clear();
        add_set_parameters(nullptr, 1);
        std::swap(scope_, path_scope);
        return;
      }
    }
    const bool named = add_set_parameters(t, c);
    load_projection(*t, c, py, y_text);
    std::string names;
    for (const auto& sp : m_.set_parameters) names += (names.empty() ? "" : ", ") + sp.name;
    // With refused parameter names the curve's names are unknown: not read (no cascade of
    // "unknown name" errors).
    if (t->get("curve") != nullptr && p >= 2 && named) {
      auto curve = expression_list(
          *t, "curve", "[path].curve", NameKind::kParameter | NameKind::kCurveParameter,
          fmt::format("parameters and the curve parameter{} {}", c == 1 ? "" : "s", names), true,
          static_cast<long>(p), "one per output");
      if (curve) m_.curve = *curve;
    }
    if (const toml::node* iv = t->get("interval")) {
      load_intervals(*iv, c);
    } else if (t->get("curve") != nullptr) {
      diag_.error(pos_of(*t->get("curve")), "[path].interval is required with [path].curve");
    }
    load_closed(*t, c);
    std::swap(scope_, path_scope);
  }

  // Whether [path] is written as for a path: each of projection, parameter, interval and
  // closed that is given has its path form (an expression, a name, [begin, end], a
  // boolean), and at least one is given.
  static bool written_for_a_path(const toml::table& t) {
    int given = 0, scalar = 0;
    for (const char* key : {"projection", "parameter", "interval", "closed"}) {
      const toml::node* n = t.get(key);
      if (n == nullptr) continue;
      ++given;
      const toml::array* a = n->as_array();
      const bool path_form = std::string(key) == "interval"
                                 ? a != nullptr && !a->empty() && !(*a)[0].is_array()
                                 : a == nullptr;
      scalar += path_form;
    }
    return given > 0 && scalar == given;
  }

  // [path].parameter of table t (the defaults without it or without t): one name for a path
  // ("theta"), an array of c names for a set (theta1..thetac), each in scope for the curve.
  // The first is also theta. False when [path].parameter was refused (defaults stand in).
  bool add_set_parameters(const toml::table* t, std::size_t c) {
    std::vector<std::pair<std::string, SourcePos>> names;
    if (const toml::node* n = t ? t->get("parameter") : nullptr) {
      const toml::array* a = n->as_array();
      if (n->is_string() && c == 1) {
        names.emplace_back(n->as_string()->get(), pos_of(*n));
      } else if (a != nullptr && a->size() == c) {
        for (std::size_t i = 0; i < c && names.size() == i; ++i) {
          if ((*a)[i].is_string()) {
            names.emplace_back((*a)[i].as_string()->get(), pos_of((*a)[i]));
          } else {
            diag_.error(pos_of((*a)[i]), fmt::format("[path].parameter[{}] must be a string", i));
          }
        }
      } else {
        diag_.error(pos_of(*n), c == 1 ? "[path].parameter must be a string"
                                       : fmt::format("[path].parameter must be an array of {} "
                                                     "names (one per dimension of the set)",
                                                     c));
      }
    }
    // The defaults also stand in for names that were refused, so that c parameters exist.
    const bool given = t == nullptr || t->get("parameter") == nullptr || names.size() == c;
    if (names.size() != c) {
      names.clear();
      for (std::size_t i = 0; i < c; ++i)
        names.emplace_back(c == 1 ? "theta" : fmt::format("theta{}", i + 1), SourcePos{});
    }
    for (const auto& [name, at] : names) {
      if (!is_identifier(name) || unusable_name_reason(name, NameUse::kUnemitted) ||
          is_reserved_expression_name(name)) {
        diag_.error(at, fmt::format("[path].parameter \"{}\" is not a usable identifier", name));
      } else if (scope_.find(name) != nullptr) {
        diag_.error(at, fmt::format("[path].parameter \"{}\" is already declared", name));
      }
      Model::SetParameter sp;
      sp.name = name;
      sp.symbol = GiNaC::realsymbol(name);
      scope_.add(name, sp.symbol, NameKind::kCurveParameter);
      m_.set_parameters.push_back(sp);
    }
    m_.theta_name = m_.set_parameters.front().name;
    m_.theta = m_.set_parameters.front().symbol;
    return given;
  }

  // [path].projection: one expression for a path (or an array of one), an array of c
  // expressions for a set of dimension c.
  void load_projection(const toml::table& t, std::size_t c, unsigned allowed,
                       const std::string& allowed_text) {
    const toml::node* n = t.get("projection");
    if (n == nullptr) return;
    if (!n->is_array()) {
      if (c == 1) {
        m_.projection =
            expression_at(t, "projection", "[path].projection", allowed, allowed_text, false);
        if (m_.projection) m_.projections = {*m_.projection};
      } else {
        diag_.error(pos_of(*n), fmt::format("[path].projection must be an array of {} "
                                            "expressions (one per dimension of the set)",
                                            c));
      }
      return;
    }
    auto list = expression_list(t, "projection", "[path].projection", allowed, allowed_text, false,
                                static_cast<long>(c), "one per dimension of the set");
    if (!list) return;
    m_.projections = *list;
    if (c == 1) m_.projection = list->front();
  }

  // [path].interval: [begin, end] for a path; one [begin, end] per parameter ([[a, b], ...])
  // for a set (or a path).
  void load_intervals(const toml::node& iv, std::size_t c) {
    const toml::array* a = iv.as_array();
    const bool nested = a != nullptr && !a->empty() && (*a)[0].is_array();
    if (a == nullptr || (nested ? a->size() != c : (c != 1 || a->size() != 2))) {
      diag_.error(pos_of(iv), c == 1 ? "[path].interval must be an array of two expressions "
                                       "[begin, end]"
                                     : fmt::format("[path].interval must be an array of {} "
                                                   "[begin, end] pairs (one per parameter)",
                                                   c));
      return;
    }
    for (std::size_t i = 0; i < c; ++i) {
      const toml::array* pair = nested ? (*a)[i].as_array() : a;
      const std::string where = nested ? fmt::format("[path].interval[{}]", i) : "[path].interval";
      if (pair == nullptr || pair->size() != 2) {
        diag_.error(pos_of(nested ? (*a)[i] : iv),
                    fmt::format("{} must be an array of two expressions [begin, end]", where));
        continue;
      }
      Model::SetParameter& sp = m_.set_parameters[i];
      sp.begin = expression((*pair)[0], where + "[0]", static_cast<unsigned>(NameKind::kParameter),
                            "parameters");
      sp.end = expression((*pair)[1], where + "[1]", static_cast<unsigned>(NameKind::kParameter),
                          "parameters");
    }
    m_.interval_begin = m_.set_parameters.front().begin;
    m_.interval_end = m_.set_parameters.front().end;
  }

  // [path].closed: true or false for a path (or an array of one); an array of c for a set.
  void load_closed(const toml::table& t, std::size_t c) {
    const toml::node* n = t.get("closed");
    if (n == nullptr) return;
    const toml::array* a = n->as_array();
    if (n->is_boolean() && c == 1) {
      m_.set_parameters.front().closed = n->as_boolean()->get();
    } else if (a != nullptr && a->size() == c) {
      for (std::size_t i = 0; i < c; ++i) {
        if (!(*a)[i].is_boolean()) {
          diag_.error(pos_of((*a)[i]), fmt::format("[path].closed[{}] must be true or false", i));
          return;
        }
        m_.set_parameters[i].closed = (*a)[i].as_boolean()->get();
      }
    } else {
      diag_.error(pos_of(*n), c == 1 ? "[path].closed must be true or false"
                                     : fmt::format("[path].closed must be an array of {} "
                                                   "booleans (one per parameter)",
                                                   c));
      return;
    }
    m_.closed = m_.set_parameters.front().closed;
  }

  // [path].waypoints: inline points or a CSV relative to the model file (docs/paths.md).
  // Errors in a CSV are the CSV's (its line and column); they are reported after the
  // model's own (waypoint_errors_).
  void load_waypoints(const toml::node& w, const toml::table& t, std::size_t p) {
    for (const char* other : {"constraint", "projection", "curve", "parameter", "interval"}) {
      if (const toml::node* n = t.get(other)) {
        diag_.error(pos_of(*n), fmt::format("[path].{} does not go with [path].waypoints: the "
                                            "spline through the waypoints is the path",
                                            other));
      }
    }
    Model::Waypoints out;
    out.pos = pos_of(w);
    std::vector<SourcePos> positions;
    Diagnostics* problems = &diag_;
    if (const auto* file = w.as_string()) {
      out.csv = file->get();
      const std::string csv =
          (std::filesystem::path(path_).parent_path() / std::filesystem::path(out.csv)).string();
      if (out.csv.empty()) {
        diag_.error(out.pos, "[path].waypoints: the name of the CSV file is empty");
        return;
      }
      // A file that cannot be read: the model says where, the CSV's own error why.
      waypoint_errors_.emplace(csv);
      std::string text;
      if (!read_waypoint_file(csv, text, *waypoint_errors_)) {
        diag_.error(out.pos, fmt::format("[path].waypoints: cannot read \"{}\" (relative to "
                                         "the model file)",
                                         out.csv));
        return;
      }
      // Part of the model: a changed CSV is a changed model (and its generated code stale).
      m_.content_hash = model_hash_with(m_.content_hash, text);
      WaypointList list = parse_waypoint_csv(text, p, *waypoint_errors_);
      if (waypoint_errors_->has_errors()) return;
      out.points = std::move(list.points);
      positions = std::move(list.positions);
      problems = &*waypoint_errors_;
    } else if (const toml::array* a = w.as_array()) {
      for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::node& e = (*a)[i];
        const toml::array* point = e.as_array();
        if (point == nullptr || point->size() != p) {
          diag_.error(pos_of(e), fmt::format("[path].waypoints[{}] must be an array of {} numbers "
                                             "(one per output)",
                                             i, p));
          return;
        }
        auto v = numbers_at(e, fmt::format("[path].waypoints[{}]", i), p, "one per output");
        if (!v) return;
        out.points.push_back(*v);
        positions.push_back(pos_of(e));
      }
    } else {
      diag_.error(out.pos,
                  "[path].waypoints must be an array of points or the name of a CSV "
                  "file");
      return;
    }
    if (const auto problem = waypoint_problem(out.points, m_.closed)) {
      const SourcePos at =
          positions.empty() ? out.pos : positions[std::min(problem->index, positions.size() - 1)];
      problems->error(at, "[path].waypoints: " + problem->message);
      return;
    }
    const WaypointSpline spline(out.points, m_.closed);
    if (const auto k = spline.frame_problem()) {
      const std::size_t i = static_cast<std::size_t>(*k);
      problems->error(positions.empty() ? out.pos : positions[std::min(i, positions.size() - 1)],
                      fmt::format("[path].waypoints: the path turns too sharply between "
                                  "waypoints {} and {} for its frame (the normal carried from "
                                  "the waypoints comes within 30 degrees of the tangent): add "
                                  "waypoints there",
                                  i + 1, (i + 1) % out.points.size() + 1));
      return;
    }
    // The curve's parameter runs over the chord length, [0, length].
    const double length = spline.length();
    m_.interval_begin = LocatedExpr{ex(0), out.pos, "[path].waypoints"};
    m_.interval_end = LocatedExpr{GiNaC::numeric(length), out.pos, "[path].waypoints"};
    m_.set_parameters.front().begin = m_.interval_begin;
    m_.set_parameters.front().end = m_.interval_end;
    m_.waypoints = std::move(out);
  }

  void load_check(const toml::table& root) {
    // A set's grid has `samples` points per parameter (docs/sets.md): fewer by default.
    const std::size_t c = m_.set_dimension();
    if (c > 1) {
      // ... and no more than keeps samples^c within the limit of 10^6 points.
      m_.samples = kSetSamplesPerParameter;
      while (std::pow(static_cast<double>(m_.samples), static_cast<double>(c)) > 1e6) --m_.samples;
    }
    const toml::table* t = table_at(root, "check", false);
    if (t == nullptr) return;
    m_.check_pos = pos_of(*root.get("check"));
    check_keys(*t, "[check]", {"seed", "samples", "hold"});
    if (const toml::node* s = t->get("seed")) {
      // Without a reliable coordinate count ([coordinates] was reported) the seed is skipped.
      if (!incomplete_) {
        if (auto v = numbers_at(*s, "[check].seed", m_.q.size(), "one per coordinate"))
          m_.seed = *v;
      }
    }
    if (const toml::node* s = t->get("samples")) {
      if (!s->is_integer() || s->as_integer()->get() < 2 || s->as_integer()->get() > 1000000) {
        diag_.error(pos_of(*s), "[check].samples must be an integer from 2 to 1000000");
      } else if (c > 1 && std::pow(static_cast<double>(s->as_integer()->get()),
                                   static_cast<double>(c)) > 1e6) {
        diag_.error(pos_of(*s), fmt::format("[check].samples = {} per parameter makes {:.3g} "
                                            "points on a set of dimension {}: at most 1000000",
                                            s->as_integer()->get(),
                                            std::pow(static_cast<double>(s->as_integer()->get()),
                                                     static_cast<double>(c)),
                                            c));
      } else {
        m_.samples = static_cast<int>(s->as_integer()->get());
      }
    }
    if (auto hold = names_at(*t, "hold", "[check].hold", false)) {
      for (const auto& h : *hold) {
        auto it = std::find_if(m_.q.begin(), m_.q.end(),
                               [&](const GiNaC::realsymbol& s) { return s.get_name() == h.name; });
        if (it == m_.q.end()) {
          diag_.error(h.pos, fmt::format("{} \"{}\" is not a coordinate", h.where, h.name));
        } else {
          m_.hold.push_back(static_cast<int>(it - m_.q.begin()));
        }
      }
      if (!m_.hold.empty() && m_.seed.empty()) {
        diag_.error(pos_of(*t->get("hold")), "[check].hold needs [check].seed");
      }
    }
  }

  // An array of `count` finite numbers (integers allowed), or a diagnostic at the node or
  // at the offending entry.
  std::optional<std::vector<double>> numbers_at(const toml::node& n, const std::string& what,
                                                std::size_t count, const char* meaning) {
    const toml::array* a = n.as_array();
    if (a == nullptr || a->size() != count) {
      diag_.error(pos_of(n),
                  fmt::format("{} must be an array of {} numbers ({})", what, count, meaning));
      return std::nullopt;
    }
    std::vector<double> values;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = (*a)[i];
      std::optional<double> v;
      if (e.is_integer()) v = static_cast<double>(e.as_integer()->get());
      if (e.is_floating_point()) v = e.as_floating_point()->get();
      if (!v || !std::isfinite(*v)) {
        diag_.error(pos_of(e), fmt::format("{}[{}] must be a finite number", what, i));
        return std::nullopt;
      }
      // Normal or 0, like every number of a model (exact_double.hpp): a subnormal seed value
      // would surface later as a range error far from here.
      if (*v != 0.0 && !std::isnormal(*v)) {
        diag_.error(pos_of(e), fmt::format("{}[{}] is outside the range of double (magnitude "
                                           "2.2e-308 to 1.8e308)",
                                           what, i));
        return std::nullopt;
      }
      values.push_back(*v);
    }
    return values;
  }

  // A unit: a short printable string (it labels plots and appears in emitted code).
  std::optional<std::string> unit_text(const toml::node& n, const std::string& where) {
    if (!n.is_string()) {
      diag_.error(pos_of(n),
                  fmt::format("{} must be a string (a unit such as \"m\" or \"N m\")", where));
      return std::nullopt;
    }
    const std::string u = n.as_string()->get();
    if (u.size() > 32 || find_unsafe_character(u, false) ||
        u.find_first_of("\"'\\") != std::string::npos) {
      diag_.error(pos_of(n), fmt::format("{} must be at most 32 printable characters without "
                                         "quotes or backslashes",
                                         where));
      return std::nullopt;
    }
    return u;
  }

  // One unit for all entries, or one per entry.
  void units_list(const toml::table& t, const char* key, std::size_t count,
                  std::vector<std::string>& out) {
    const toml::node* n = t.get(key);
    const std::string where = fmt::format("[units].{}", key);
    if (n == nullptr) return;
    if (const toml::array* a = n->as_array()) {
      if (a->size() != count) {
        diag_.error(pos_of(*n), fmt::format("{} needs {} units (one per entry), has {}", where,
                                            count, a->size()));
        return;
      }
      std::vector<std::string> units;
      for (std::size_t i = 0; i < a->size(); ++i) {
        auto u = unit_text((*a)[i], fmt::format("{}[{}]", where, i));
        if (!u) return;
        units.push_back(*u);
      }
      out = units;
    } else if (auto u = unit_text(*n, where)) {
      out.assign(count, *u);
    }
  }

  void load_sketch(const toml::table& root) {
    const toml::table* t = table_at(root, "sketch", false);
    if (t == nullptr) {
      robot_sketch();
      return;
    }
    check_keys(*t, "[sketch]", {"points", "lines"});
    const toml::node* n = t->get("points");
    const toml::array* points = n != nullptr ? n->as_array() : nullptr;
    if (points == nullptr || points->empty() || points->size() > 256) {
      diag_.error(n != nullptr ? pos_of(*n) : pos_of(*t),
                  "[sketch].points must be an array of 1 to 256 points, each an array of 2 or 3 "
                  "expressions in the coordinates and parameters");
      return;
    }
    const unsigned allowed = NameKind::kParameter | NameKind::kCoordinate;
    std::vector<std::vector<LocatedExpr>> list;
    for (std::size_t i = 0; i < points->size(); ++i) {
      const toml::array* point = (*points)[i].as_array();
      const std::size_t d = point != nullptr ? point->size() : 0;
      if (d != 2 && d != 3) {
        diag_.error(pos_of((*points)[i]),
                    fmt::format("[sketch].points[{}] must be an array of 2 or 3 expressions", i));
        return;
      }
      if (!list.empty() && d != list[0].size()) {
        diag_.error(pos_of((*points)[i]),
                    fmt::format("[sketch].points[{}] has {} coordinates, points[0] has {}", i, d,
                                list[0].size()));
        return;
      }
      std::vector<LocatedExpr> coordinates;
      for (std::size_t k = 0; k < d; ++k) {
        auto e = expression((*point)[k], fmt::format("[sketch].points[{}][{}]", i, k), allowed,
                            "coordinates and parameters");
        if (!e) return;
        coordinates.push_back(*e);
      }
      list.push_back(coordinates);
    }
    std::vector<std::vector<int>> lines;
    if (const toml::node* l = t->get("lines")) {
      const toml::array* a = l->as_array();
      bool ok = a != nullptr && !a->empty();
      for (std::size_t i = 0; ok && i < a->size(); ++i) {
        const toml::array* line = (*a)[i].as_array();
        ok = line != nullptr && line->size() >= 2;
        std::vector<int> indices;
        for (std::size_t k = 0; ok && k < line->size(); ++k) {
          const auto v = (*line)[k].value<std::int64_t>();
          ok = v && *v >= 0 && *v < static_cast<std::int64_t>(list.size()) &&
               (*line)[k].is_integer();
          if (ok) indices.push_back(static_cast<int>(*v));
        }
        if (ok) lines.push_back(indices);
      }
      if (!ok) {
        diag_.error(pos_of(*l), fmt::format("[sketch].lines must be an array of polylines, each "
                                            "an array of at least 2 point indices from 0 to {}",
                                            list.size() - 1));
        return;
      }
    } else {
      lines.emplace_back();
      for (std::size_t i = 0; i < list.size(); ++i) lines.back().push_back(static_cast<int>(i));
    }
    m_.sketch_points = list;
    m_.sketch_lines = lines;
  }

  // A robot's default sketch: the base and its link frames' origins, base to tip.
  void robot_sketch() {
    if (!m_.robot || frames_.empty()) return;
    const SourcePos at{};
    m_.sketch_points.push_back(
        {{ex(0), at, "[robot] base"}, {ex(0), at, "[robot] base"}, {ex(0), at, "[robot] base"}});
    for (std::size_t i = 0; i + 2 < frames_.size(); i += 3) {
      const std::string& name = frames_[i].first;
      if (name.size() > 6 && name.compare(name.size() - 6, 6, "_com_x") == 0) continue;
      m_.sketch_points.push_back({{frames_[i].second, at, "[robot] " + name},
                                  {frames_[i + 1].second, at, "[robot] " + name},
                                  {frames_[i + 2].second, at, "[robot] " + name}});
    }
    m_.sketch_lines.emplace_back();
    for (std::size_t i = 0; i < m_.sketch_points.size(); ++i)
      m_.sketch_lines.back().push_back(static_cast<int>(i));
  }

  void load_units(const toml::table& root) {
    // A robot's defaults come from its joints.
    for (const ChainJoint& j : m_.robot_joints()) {
      m_.units.coordinates.push_back(j.prismatic ? "m" : "rad");
      if (j.actuated) m_.units.inputs.push_back(j.prismatic ? "N" : "N m");
    }
    if (m_.units.coordinates.size() != m_.dof()) m_.units.coordinates.assign(m_.dof(), "");
    if (m_.units.inputs.size() != m_.inputs()) m_.units.inputs.assign(m_.inputs(), "");
    const toml::table* t = table_at(root, "units", false);
    if (t == nullptr) return;
    check_keys(*t, "[units]", {"output", "coordinates", "inputs", "projection", "constraint"});
    for (const auto& [key, field] :
         {std::pair<const char*, std::string*>{"output", &m_.units.output},
          {"projection", &m_.units.projection},
          {"constraint", &m_.units.constraint}}) {
      if (const toml::node* n = t->get(key)) {
        if (auto u = unit_text(*n, fmt::format("[units].{}", key))) *field = *u;
      }
    }
    units_list(*t, "coordinates", m_.dof(), m_.units.coordinates);
    units_list(*t, "inputs", m_.inputs(), m_.units.inputs);
  }

  void load_report(const toml::table& root) {
    const toml::table* t = table_at(root, "report", false);
    if (t == nullptr) return;
    check_keys(*t, "[report]", {"map_origin", "map_axes"});
    const toml::node* origin = t->get("map_origin");
    const toml::node* axes = t->get("map_axes");
    if ((origin == nullptr) != (axes == nullptr)) {
      diag_.error(pos_of(origin != nullptr ? *origin : *axes),
                  "[report].map_origin and [report].map_axes go together");
      return;
    }
    if (origin == nullptr || output_count_ == 0) return;
    const std::size_t p = output_count_;
    auto o = numbers_at(*origin, "[report].map_origin", p, "a point of the output space");
    const toml::array* list = axes->as_array();
    if (list == nullptr || list->size() != 2) {
      diag_.error(pos_of(*axes), fmt::format("[report].map_axes must be an array of two arrays of "
                                             "{} numbers (directions in the output space)",
                                             p));
      return;
    }
    std::vector<std::vector<double>> directions;
    for (std::size_t k = 0; k < 2; ++k) {
      auto d = numbers_at((*list)[k], fmt::format("[report].map_axes[{}]", k), p,
                          "a direction in the output space");
      if (!d) return;
      directions.push_back(*d);
    }
    // Independent: the Gram determinant of the normalized directions is sin^2 of their angle.
    double uu = 0, vv = 0, uv = 0;
    for (std::size_t i = 0; i < p; ++i) {
      uu += directions[0][i] * directions[0][i];
      vv += directions[1][i] * directions[1][i];
      uv += directions[0][i] * directions[1][i];
    }
    if (!(uu > 0 && vv > 0 && 1.0 - uv * uv / (uu * vv) > 1e-12)) {
      diag_.error(pos_of(*axes), "[report].map_axes must be two independent directions");
      return;
    }
    if (o) {
      m_.map_origin = *o;
      m_.map_axes = directions;
    }
  }

  Model& m_;
  Diagnostics& diag_;
  const std::string path_;     // of the model file, as given
  const std::string& source_;  // its bytes
  Scope scope_;
  std::vector<std::pair<std::string, ex>> frames_;  // [robot] link-frame positions
  GiNaC::exmap exact_values_;  // parameter symbol -> exact value, in file order
  std::vector<DeclaredName> declared_;
  const toml::table* inputs_ = nullptr;

 public:
  std::optional<Diagnostics> waypoint_errors_;  // of a waypoint CSV, in its own name
 private:
  bool incomplete_ = false;       // a name list had non-string entries
  bool robot_failed_ = false;     // [robot] was reported
  std::size_t output_count_ = 0;  // entries of [output].y
};

}  // namespace

Model load_model_from_string(const std::string& text, const std::string& path) {
  Diagnostics diagnostics(path);
  Model model;
  model.file = display_text(path);  // as emitted code, reports and messages show it
  model.content_hash = model_hash(text);
  if (text.size() > kMaxModelFileSize) {
    diagnostics.error(fmt::format("file is larger than {} bytes", kMaxModelFileSize));
    throw InputError(diagnostics);
  }
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    diagnostics.error(pos_of(e.source()), std::string(e.description()));
    throw InputError(diagnostics);
  }
  Loader loader(model, diagnostics, path, text);
  loader.load(root);
  const auto& csv = loader.waypoint_errors_;
  if (csv && csv->has_errors()) {
    throw InputError(diagnostics.has_errors() ? diagnostics.format() + csv->format()
                                              : csv->format());
  }
  if (diagnostics.has_errors()) throw InputError(diagnostics);
  return model;
}

Model load_model(const std::string& path) {
  Diagnostics diagnostics(path);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diagnostics.error("is a directory, not a model file");
    throw InputError(diagnostics);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diagnostics.error("cannot open file");
    throw InputError(diagnostics);
  }
  // Read at most one byte past the limit: /dev/zero or a huge file stops here, not after
  // filling memory. In chunks, so that a small model does not pay for the limit.
  std::string text;
  char chunk[1 << 16];
  while (text.size() <= kMaxModelFileSize && in.read(chunk, sizeof chunk).gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) {
    diagnostics.error("cannot read file");
    throw InputError(diagnostics);
  }
  return load_model_from_string(text, path);
}

InputError range_input_error(const Model& model, const RangeError& e) {
  Diagnostics diagnostics(model.file);
  // Large coefficients come from small numbers too (a sum is normalized by dividing by one
  // of its coefficients), so the error sits at the number farthest from 1.
  const auto& small = model.numbers.smallest;
  const auto& large = model.numbers.largest;
  const bool smallest_is_farther =
      small && (!large || GiNaC::numeric(1) / small->magnitude > large->magnitude);
  const auto& site = smallest_is_farther ? small : large;
  const std::string hint =
      std::string(e.type() == "float" ? "generate with --scalar double or " : "") +
      "rescale the model's units";
  const std::string range =
      fmt::format("{} the range of {}", e.overflow() ? "beyond" : "below", e.type());
  if (site) {
    diagnostics.error(site->pos, fmt::format("{}: the code derived from this model needs {}, {}; "
                                             "its number farthest from 1 is {}, here: {}",
                                             site->where, e.value(), range, site->text, hint));
  } else {
    diagnostics.error(
        fmt::format("the code derived from this model needs {}, {}: {}", e.value(), range, hint));
  }
  return InputError(diagnostics);
}

}  // namespace pfgen
