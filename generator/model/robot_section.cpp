#include "robot_section.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "pfgen/common/nearest_name.hpp"
#include "pfgen/common/text_safety.hpp"
#include "toml_position.hpp"

namespace pfgen {

namespace {

class RobotTableReader {
 public:
  RobotTableReader(const toml::table& t, SourcePos table_pos, Diagnostics& diag)
      : t_(t), table_pos_(table_pos), diag_(diag) {}

  bool read(RobotRequest& request, std::string& urdf, Vec3& gravity, bool& damping) {
    for (auto&& [k, v] : t_) {
      (void)v;
      static const char* const kKeys[] = {"urdf",   "base",     "tip",    "gravity",
                                          "locked", "actuated", "damping"};
      bool known = false;
      for (const char* a : kKeys) known = known || k.str() == a;
      if (!known) {
        const std::vector<std::string> keys(std::begin(kKeys), std::end(kKeys));
        error(pos_of(k.source()),
              fmt::format("unknown key \"{}\" in [robot]{}", display_text(std::string(k.str())),
                          did_you_mean(std::string(k.str()), keys)));
      }
    }
    urdf = string_of("urdf", true).value_or("");
    request.base = string_of("base", false).value_or("");
    request.tip = string_of("tip", true).value_or("");
    if (const toml::node* g = t_.get("gravity")) gravity = vector3(*g);
    if (const toml::node* l = t_.get("locked")) read_locked(*l, request);
    if (const toml::node* a = t_.get("actuated")) read_actuated(*a, request);
    if (const toml::node* d = t_.get("damping")) {
      if (d->is_boolean()) {
        damping = d->as_boolean()->get();
      } else {
        error(pos_of(*d), "[robot].damping must be true or false");
      }
    }
    return ok_;
  }

  // Where a problem of `key` is reported: at the key's value, else at the table.
  SourcePos pos_of_key(const std::string& key) const {
    const toml::node* n = t_.get(key);
    return n != nullptr ? pos_of(*n) : table_pos_;
  }

 private:
  void error(SourcePos pos, const std::string& message) {
    diag_.error(pos, message);
    ok_ = false;
  }

  std::optional<std::string> string_of(const char* key, bool required) {
    const toml::node* n = t_.get(key);
    if (n == nullptr) {
      if (required) error(table_pos_, fmt::format("missing required key [robot].{}", key));
      return std::nullopt;
    }
    if (!n->is_string() || n->as_string()->get().empty()) {
      error(pos_of(*n), fmt::format("[robot].{} must be a non-empty string", key));
      return std::nullopt;
    }
    return n->as_string()->get();
  }

  std::optional<double> number_of(const toml::node& n) {
    if (n.is_integer()) return static_cast<double>(n.as_integer()->get());
    if (n.is_floating_point() && std::isfinite(n.as_floating_point()->get())) {
      return n.as_floating_point()->get();
    }
    return std::nullopt;
  }

  Vec3 vector3(const toml::node& n) {
    Vec3 v{0, 0, -9.81};
    const toml::array* a = n.as_array();
    if (a == nullptr || a->size() != 3) {
      error(pos_of(n), "[robot].gravity must be an array of 3 numbers (in the base frame)");
      return v;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const auto x = number_of((*a)[i]);
      if (!x) {
        error(pos_of((*a)[i]), fmt::format("[robot].gravity[{}] must be a finite number", i));
        continue;
      }
      v[i] = *x;
    }
    return v;
  }

  void read_locked(const toml::node& n, RobotRequest& request) {
    const toml::table* t = n.as_table();
    if (t == nullptr) {
      error(pos_of(n), "[robot].locked must be a table of joint = value");
      return;
    }
    for (auto&& [k, v] : *t) {
      const auto x = number_of(v);
      if (!x) {
        error(pos_of(v), fmt::format("[robot].locked.{} must be a finite number",
                                     display_text(std::string(k.str()))));
        continue;
      }
      request.locked.emplace_back(std::string(k.str()), *x);
    }
  }

  void read_actuated(const toml::node& n, RobotRequest& request) {
    const toml::array* a = n.as_array();
    if (a == nullptr || a->empty()) {
      error(pos_of(n), "[robot].actuated must be a non-empty array of joint names");
      return;
    }
    std::vector<std::string> names;
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!(*a)[i].is_string()) {
        error(pos_of((*a)[i]), fmt::format("[robot].actuated[{}] must be a joint name", i));
        continue;
      }
      names.push_back((*a)[i].as_string()->get());
    }
    request.actuated = names;
  }

  const toml::table& t_;
  const SourcePos table_pos_;
  Diagnostics& diag_;
  bool ok_ = true;
};

}  // namespace

std::optional<RobotSection> load_robot_section(const toml::node& node,
                                               const std::string& model_path, Diagnostics& diag) {
  const toml::table* t = node.as_table();
  if (t == nullptr) {
    diag.error(pos_of(node), "\"robot\" must be a table");
    return std::nullopt;
  }
  RobotTableReader reader(*t, pos_of(node), diag);
  RobotRequest request;
  RobotSection section;
  if (!reader.read(request, section.urdf, section.gravity, section.damping)) return std::nullopt;
  section.urdf_pos = reader.pos_of_key("urdf");
  const std::filesystem::path folder = std::filesystem::path(model_path).parent_path();
  const std::string file = (folder / section.urdf).string();
  try {
    section.chain = read_robot_chain(file, request);
  } catch (const RobotError& e) {
    const std::string where =
        e.urdf_line > 0
            ? fmt::format(" (at {}:{}:{})", display_text(section.urdf), e.urdf_line, e.urdf_column)
            : "";
    diag.error(reader.pos_of_key(e.key()),
               fmt::format("[robot] (URDF \"{}\"): {}{}", display_text(section.urdf),
                           display_text(e.what()), where));
    return std::nullopt;
  }
  for (const ChainJoint& j : section.chain.joints) {
    const std::string id = identifier_of(j.name);
    section.q.emplace_back(id);
    section.dq.emplace_back("d" + id);
  }
  section.lagrangian =
      chain_lagrangian(section.chain, section.q, section.dq, section.gravity, section.damping);
  return section;
}

}  // namespace pfgen
