// The generator's stages (generator/STAGE/, README "Layout") form a DAG: this reads every
// source and header, builds the graph of which stage includes which, and checks that it is
// acyclic and that each edge goes to a stage its CMake library links (the build enforces
// the latter too: a stage's headers are visible only to the stages that link it).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace pfgen {
namespace {

namespace fs = std::filesystem;

// The stages in dependency order, with the stages each one links directly (from
// generator/CMakeLists.txt, read below) closed transitively.
std::map<std::string, std::set<std::string>> linked_stages() {
  const std::string cmake = testing::read_file(testing::source_path("generator/CMakeLists.txt"));
  std::map<std::string, std::set<std::string>> direct;
  // pfgen_stage(NAME ... DEPENDS a b [PRIVATE_LIBS ...]) -- possibly over several lines.
  const std::regex stage(R"(pfgen_stage\((\w+)([^)]*)\))");
  for (auto it = std::sregex_iterator(cmake.begin(), cmake.end(), stage);
       it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1];
    std::istringstream words((*it)[2].str());
    std::set<std::string>& deps = direct[name];
    bool in_depends = false;
    for (std::string w; words >> w;) {
      if (w == "DEPENDS") {
        in_depends = true;
      } else if (w == "SOURCES" || w == "PRIVATE_LIBS") {
        in_depends = false;
      } else if (in_depends) {
        deps.insert(w);
      }
    }
  }
  // common links nothing of ours; close transitively.
  std::map<std::string, std::set<std::string>> closed = direct;
  for (bool grew = true; grew;) {
    grew = false;
    for (auto& [name, deps] : closed) {
      for (const std::string& d : std::set<std::string>(deps)) {
        for (const std::string& dd : closed[d]) grew |= deps.insert(dd).second;
      }
    }
  }
  return closed;
}

TEST(LayeringTest, TheStageIncludeGraphIsAcyclicAndFollowsTheLinks) {
  const auto links = linked_stages();
  ASSERT_GE(links.size(), 10u);
  const fs::path root = testing::source_path("generator");
  const std::regex include(R"(#include "pfgen/(\w+)/\w+\.hpp")");
  std::map<std::string, std::set<std::string>> graph;  // stage -> stages it includes
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".cpp" && ext != ".hpp") continue;
    const std::string stage = fs::relative(entry.path(), root).begin()->string();
    ASSERT_TRUE(links.count(stage)) << entry.path() << " is not in a stage folder";
    ++files;
    std::ifstream in(entry.path());
    for (std::string line; std::getline(in, line);) {
      std::smatch m;
      if (!std::regex_search(line, m, include)) continue;
      const std::string target = m[1];
      if (target == stage) continue;
      graph[stage].insert(target);
      EXPECT_TRUE(links.at(stage).count(target))
          << entry.path() << " (stage " << stage << ") includes a header of " << target
          << ", which its library does not link";
    }
  }
  EXPECT_GT(files, 60);
  // Acyclic: repeatedly remove stages that include nothing left.
  std::map<std::string, std::set<std::string>> rest = graph;
  for (const auto& [stage, deps] : links) rest[stage];
  for (bool removed = true; removed && !rest.empty();) {
    removed = false;
    for (auto it = rest.begin(); it != rest.end();) {
      bool free = true;
      for (const std::string& d : it->second) free = free && rest.count(d) == 0;
      if (free) {
        it = rest.erase(it);
        removed = true;
      } else {
        ++it;
      }
    }
  }
  std::string cycle;
  for (const auto& [stage, deps] : rest) cycle += stage + " ";
  EXPECT_TRUE(rest.empty()) << "stages on a cycle: " << cycle;
  // No stage reaches the one that runs everything.
  for (const auto& [stage, deps] : graph) EXPECT_FALSE(deps.count("app")) << stage;
}

// No function of generator/ or runtime/ is longer than 120 lines (issue 15): a function
// starts where a line ending in ") {" (or "const {", "noexcept {") opens a block outside any
// other function, and ends at its closing brace (the heuristic of scripts/function_lengths.py).
TEST(LayeringTest, NoFunctionIsLongerThan120Lines) {
  const std::regex start(
      R"(^\s*[\w:<>,&*~ ]+\([^;]*\)\s*(const\s*)?(noexcept\s*)?(override\s*)?\{\s*$)");
  const std::regex control(R"(^\s*(if|for|while|switch|else|do|catch|try)\b)");
  std::vector<std::string> long_functions;
  int functions = 0;
  for (const char* folder : {"generator", "runtime"}) {
    for (const auto& entry : fs::recursive_directory_iterator(testing::source_path(folder))) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp") continue;
      std::ifstream in(entry.path());
      int depth = 0, begin = 0, function_depth = 0, number = 0;
      bool inside = false;
      std::string name;
      for (std::string line; std::getline(in, line);) {
        ++number;
        std::string code = std::regex_replace(line, std::regex(R"("(\\.|[^"\\])*")"), "\"\"");
        code = code.substr(0, code.find("//"));
        if (!inside && std::regex_match(code, start) && !std::regex_search(code, control) &&
            code.find("namespace") == std::string::npos) {
          inside = true, begin = number, name = line, function_depth = depth;
        }
        depth += static_cast<int>(std::count(code.begin(), code.end(), '{')) -
                 static_cast<int>(std::count(code.begin(), code.end(), '}'));
        if (inside && depth <= function_depth) {
          inside = false;
          ++functions;
          if (number - begin + 1 > 120) {
            long_functions.push_back(entry.path().string() + ":" + std::to_string(begin) + " (" +
                                     std::to_string(number - begin + 1) + " lines) " + name);
          }
        }
      }
    }
  }
  EXPECT_GT(functions, 300);
  for (const auto& f : long_functions) ADD_FAILURE() << f;
}

}  // namespace
}  // namespace pfgen
