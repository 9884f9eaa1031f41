// Issue 14, "no input may inject code, produce wrong code, or destroy a file": each test
// replays one reproduction of the issue with the real pfgen binary (or in-process) and
// checks the outcome exactly. The hostile models that are refused, with their exact
// messages, are the corpus tests/hostile_models (model_loader_test).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "five_bar.hpp"
#include "pfgen/analysis/check.hpp"
#include "pfgen/model/cpp_names.hpp"
#include "pfgen/model/model_loader.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::run_pfgen;
using testing::source_path;

const std::string kPfgen = PFGEN_BINARY;
const std::string kStrict = "-std=gnu++17 -Wall -Wextra -Wpedantic -Werror";

fs::path scratch(const std::string& name) {
  return testing::scratch_folder("hardening/" + name);
}
std::string sh_quote(const std::string& s) {
  return testing::shell_quote(s);
}
int run(const std::string& command, std::string* output = nullptr) {
  return testing::run_command(command, output);
}

std::string puck_with(const std::string& from, const std::string& to) {
  std::string text = read_file(source_path("models/puck_circle.toml"));
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

void write(const fs::path& file, const std::string& text) {
  testing::write_file(file.string(), text);
}

const std::string kDescription =
    "description = \"Puck with two forces on the unit circle (Examples 3.3.1, 3.3.4)\"";

// Every line of `text` that mentions `marker` is a // comment.
::testing::AssertionResult only_in_comments(const std::string& text, const std::string& marker) {
  std::istringstream lines(text);
  int line_number = 0;
  for (std::string line; std::getline(lines, line);) {
    ++line_number;
    if (line.find(marker) != std::string::npos && line.rfind("//", 0) != 0) {
      return ::testing::AssertionFailure() << "line " << line_number << " is live: " << line;
    }
  }
  return ::testing::AssertionSuccess();
}

// ---- 1-3: code injection, broken builds, reports ----------------------------------------

TEST(HardeningTest, DescriptionAndPathCannotInjectCodeOrBreakAStrictBuild) {
  const fs::path dir = scratch("injection");
  // 14.1 and 14.2 in one description: newlines with code, an include, a trigraph that would
  // continue the comment, a trailing backslash, and a placeholder of the templates.
  const std::string model = puck_with(kDescription,
                                      "description = \"ok\\nint injected = 42;\\n#include "
                                      "</etc/passwd>\\n// @NAME@ ?\?/ end \\\\\"");
  // 14.1: the model file's own name carries code.
  const fs::path file = dir / "x\nint injected_by_path = 1;\n#error x.toml";
  write(file, model);
  const fs::path out = dir / "out";
  std::string output;
  ASSERT_EQ(run(kPfgen + " generate " + sh_quote(file.string()) + " -o " + sh_quote(out.string()) +
                    " --tests=plain -q",
                &output),
            0)
      << output;
  for (const char* name : {"puck_circle.hpp", "puck_circle.cpp", "puck_circle_test.cpp"}) {
    SCOPED_TRACE(name);
    const std::string text = read_file((out / name).string());
    EXPECT_TRUE(only_in_comments(text, "injected"));
    EXPECT_TRUE(only_in_comments(text, "passwd"));
    EXPECT_EQ(text.find('\0'), std::string::npos);
    EXPECT_EQ(text.find('\r'), std::string::npos);
  }
  const std::string banner = read_file((out / "puck_circle.hpp").string());
  EXPECT_NE(banner.find("// Model: puck_circle -- ok int injected = 42; #include </etc/passwd> // "
                        "@NAME@ ?<0x3F>/ end <0x5C>\n"),
            std::string::npos)
      << banner.substr(0, 400);
  EXPECT_NE(banner.find("/x<0x0A>int injected_by_path = 1;<0x0A>#error x.toml (content hash"),
            std::string::npos);
  // The strictest build of all three files, and the self-test passes.
  EXPECT_EQ(run("cd " + sh_quote(out.string()) + " && c++ " + kStrict +
                    " puck_circle.cpp puck_circle_test.cpp -o self_test && ./self_test",
                &output),
            0)
      << output;
}

// A sample of random descriptions (printable ASCII with the characters that matter to C++
// and Markdown, and non-ASCII letters) reaches emitted code that builds strictly; the fuzz
// target checks many more for inertness without compiling.
TEST(HardeningTest, RandomDescriptionsGiveCodeThatBuildsStrictly) {
  const fs::path dir = scratch("random_descriptions");
  std::mt19937 rng(14);
  const std::vector<std::string> pieces = {
      "\\\\", "?", "??", "/", "*", "*/", "/*", "\\\"", "'",   "@",   "@NAME@", "#", "`", "$",
      "<",    ">", "{",  "}", "%", "a",  "Z",  " ",    "\\n", "\\t", "θ",      "ü", "≠", "中"};
  std::uniform_int_distribution<std::size_t> pick(0, pieces.size() - 1), length(1, 60);
  for (int sample = 0; sample < 3; ++sample) {
    std::string description;
    for (std::size_t i = 0, n = length(rng); i < n; ++i) description += pieces[pick(rng)];
    SCOPED_TRACE(description);
    const fs::path model = dir / ("m" + std::to_string(sample) + ".toml");
    write(model, puck_with(kDescription, "description = \"" + description + "\""));
    const fs::path out = dir / ("out" + std::to_string(sample));
    std::string output;
    ASSERT_EQ(
        run(kPfgen + " generate " + model.string() + " -o " + out.string() + " --tests=plain -q",
            &output),
        0)
        << output;
    EXPECT_EQ(run("cd " + out.string() + " && c++ " + kStrict +
                      " -c puck_circle.cpp puck_circle_test.cpp",
                  &output),
              0)
        << output;
  }
}

TEST(HardeningTest, BidiControlsAndNulBytesNeverReachEmittedCode) {
  // 14.2: refused with a position (the corpus has the exact messages); here: nothing is
  // written.
  const fs::path dir = scratch("bidi");
  write(dir / "m.toml", puck_with(kDescription, "description = \"ok \u202e evil\""));
  std::string output;
  EXPECT_EQ(run(kPfgen + " generate " + sh_quote((dir / "m.toml").string()) + " -o " +
                    sh_quote((dir / "out").string()),
                &output),
            2);
  EXPECT_NE(output.find("m.toml:5:15: error: description contains U+202E"), std::string::npos)
      << output;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(HardeningTest, ReportEscapesTheDescriptionAndThePath) {
  // 14.3: script tags, a fake heading, an open code fence, math that includes a file.
  const fs::path dir = scratch("report");
  const std::string payload =
      "<script>alert(1)</script>\\n# Fake heading\\n```\\n$$\\\\input{/etc/passwd}$$";
  write(dir / "m`x.toml", puck_with(kDescription, "description = \"" + payload + "\""));
  std::string out, err;
  ASSERT_EQ(run_pfgen({"report", (dir / "m`x.toml").string(), "-o", (dir / "r").string(), "-q"},
                      out, err),
            0)
      << err;
  const std::string md = read_file((dir / "r" / "puck_circle.md").string());
  EXPECT_EQ(md.find("<script>"), std::string::npos);
  EXPECT_EQ(md.find("\\input{"), std::string::npos);
  EXPECT_EQ(md.find("\n# Fake heading"), std::string::npos);  // \# is an escaped #
  EXPECT_NE(md.find("Description: &lt;script&gt;alert(1)&lt;/script&gt; \\# Fake heading "
                    "\\`\\`\\` \\$\\$\\\\input\\{/etc/passwd\\}\\$\\$."),
            std::string::npos);
  EXPECT_NE(md.find("/m\\`x\\.toml"), std::string::npos);
  // The report's structure is its own: fences come in pairs, headings are pfgen's.
  std::size_t fences = 0;
  for (std::size_t at = md.find("```"); at != std::string::npos; at = md.find("```", at + 3)) {
    ++fences;
  }
  EXPECT_EQ(fences % 2, 0u);
}

// ---- 4: messages show bytes, not raw control characters ----------------------------------

TEST(HardeningTest, OptionErrorsShowControlBytes) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"eval", "models/puck_circle.toml", "--q", "1,0", "--param",
                       "x\nmodels/puck_circle.toml:1:1: error: forged=1"},
                      out, err),
            2);
  EXPECT_EQ(err,
            "pfgen: error: --param: the model has no parameter "
            "\"x<0x0A>models/puck_circle.toml:1:1: error: forged\"\n");
  EXPECT_EQ(run_pfgen({"check", "no\x1b[31mfile.toml"}, out, err), 2);
  EXPECT_EQ(err, "no<0x1B>[31mfile.toml: error: cannot open file\n");
}

// ---- 5: names ---------------------------------------------------------------------------

// Every object-like macro the compilers here define for the headers of the emitted code and
// its self-test is refused as a parameter (Params field) name: the committed list is
// complete for this machine's g++, clang++ and arm-none-eabi-g++.
TEST(HardeningTest, EveryMacroOfTheEmittedCodesHeadersIsRefusedAsAName) {
  const fs::path dir = scratch("macros");
  write(dir / "headers.cpp",
        "#include <cmath>\n#include <cstddef>\n#include <cstdint>\n#include <cstdio>\n"
        "#include <cstdlib>\n#include <cstring>\n#include <limits>\n#include <random>\n"
        "#include <string>\n#include <utility>\n#include <vector>\n#include <gtest/gtest.h>\n");
  int compilers = 0;
  for (const std::string compiler : {"g++", "clang++"}) {
    std::string macros;
    ASSERT_EQ(run(compiler + " -std=gnu++17 -dM -E " + (dir / "headers.cpp").string() +
                      " | awk '$2 !~ /\\(/ {print $2}'",
                  &macros),
              0)
        << compiler << ": " << macros;
    ++compilers;
    std::istringstream lines(macros);
    int checked = 0;
    for (std::string name; std::getline(lines, name);) {
      if (is_reserved_cpp_name(name)) continue;  // _X... and __ are refused by pattern
      EXPECT_TRUE(unusable_name_reason(name, NameUse::kField)) << compiler << " defines " << name;
      ++checked;
    }
    EXPECT_GT(checked, 300) << compiler;
  }
  EXPECT_EQ(compilers, 2);
}

TEST(HardeningTest, TheIssuesNamesAreRefusedWithAReason) {
  for (const char* name : {"NAN", "INFINITY", "HUGE_VAL", "M_PI", "FP_NAN", "math_errhandling",
                           "NULL", "linux", "unix"}) {
    EXPECT_TRUE(unusable_name_reason(name, NameUse::kField)) << name;
  }
  for (const char* name : {"sin", "nan", "isnan", "tm", "main", "pfgen_self_test", "printf",
                           "signal", "_tolower", "_reent", "_impure_ptr"}) {
    EXPECT_TRUE(unusable_name_reason(name, NameUse::kNamespace)) << name;
  }
  // Names that appear only inside expressions are free to be anything an identifier can.
  EXPECT_FALSE(unusable_name_reason("linux", NameUse::kUnemitted));
  EXPECT_FALSE(unusable_name_reason("tm", NameUse::kField));
  EXPECT_FALSE(unusable_name_reason("five_bar", NameUse::kNamespace));
  EXPECT_EQ(*unusable_name_reason(std::string(65, 'a'), NameUse::kUnemitted),
            "65 characters long; names may have at most 64");
}

// A model whose names are all legal but close to the edge compiles with the strictest flags
// (gnu++17 predefines `linux` and `unix`), for the host and a Cortex-M4, and its self-test
// passes.
TEST(HardeningTest, AModelWithEdgeNamesCompilesStrictlyAndPassesItsSelfTest) {
  const fs::path dir = scratch("edge_names");
  std::string model = read_file(source_path("models/puck_circle.toml"));
  auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = model.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    model.replace(at, from.size(), to);
  };
  // The self-test's own helpers live in a namespace of their own: a model named like one of
  // them builds.
  replace("name = \"puck_circle\"", "name = \"mass_matrix_test\"");
  // q, dq and x are also the emitted code's own locals: p.q must not count as a use of q.
  replace("M = 1.0",
          "M = 1.0\ntm = 2\nprintf = 3\nsin_x = 4\ninf = 5\nmodel = 6\nq = 7\ndq = 8\nx = 9");
  replace("q = [\"x1\", \"x2\"]", "q = [\"linux\", \"unix\"]");
  replace("dq = [\"v1\", \"v2\"]", "dq = [\"errno\", \"stdout\"]");
  replace("kinetic = \"1/2*M*(v1^2 + v2^2)\"",
          "kinetic = \"1/2*M*(errno^2 + stdout^2)*tm*printf*sin_x*inf*model*q*dq*x/362880\"");
  replace("u = [\"tau1\", \"tau2\"]", "u = [\"NULL\", \"EOF\"]");
  replace("y = [\"x1\", \"x2\"]", "y = [\"linux\", \"unix\"]");
  write(dir / "mass_matrix_test.toml", model);
  std::string output;
  ASSERT_EQ(run(kPfgen + " generate " + (dir / "mass_matrix_test.toml").string() + " -o " +
                    (dir / "out").string() + " --tests=plain -q",
                &output),
            0)
      << output;
  EXPECT_EQ(run("cd " + (dir / "out").string() + " && c++ " + kStrict +
                    " mass_matrix_test.cpp mass_matrix_test_test.cpp -o self_test && ./self_test",
                &output),
            0)
      << output;
  EXPECT_EQ(run("arm-none-eabi-g++ -std=gnu++17 -Wall -Wextra -Wpedantic -Werror -mcpu=cortex-m4 "
                "-mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -fno-exceptions -fno-rtti -O2 -c " +
                    (dir / "out" / "mass_matrix_test.cpp").string() + " -o " +
                    (dir / "edge_names.o").string(),
                &output),
            0)
      << output;
}

// 14.6: a chain of 10000 parameter definitions accumulates no rounding (in double it gave
// 1429.5714285712588); the value is the double nearest to 1 + 10000/7.
TEST(HardeningTest, ParameterChainsAreEvaluatedExactly) {
  std::string parameters = "[parameters]\nM = 1.0\np0 = 1\n";
  for (int k = 1; k <= 10000; ++k) {
    parameters += "p" + std::to_string(k) + " = \"p" + std::to_string(k - 1) + " + 1/7\"\n";
  }
  const Model m =
      load_model_from_string(puck_with("[parameters]\nM = 1.0\n", parameters), "chain.toml");
  EXPECT_EQ(m.parameters.back().value, 1429.5714285714287);
  EXPECT_EQ(m.parameter_values().back(), 1429.5714285714287);
  EXPECT_TRUE(m.parameters.back().exact == GiNaC::numeric(10007, 7));
}

// ---- 7-8: never NaN with ok -------------------------------------------------------------

TEST(HardeningTest, PathFunctionsReturnFalseAndZerosInsteadOfNaN) {
  const double kNaN = std::nan("");
  const double kInf = HUGE_VAL;
  five_bar::Params p;
  double y[2], dy[2], interval[2];
  for (double theta : {kNaN, kInf, -kInf, 1e308}) {
    y[0] = y[1] = dy[0] = dy[1] = 7.0;
    EXPECT_FALSE(five_bar::path_point(p, theta, y)) << theta;
    EXPECT_FALSE(five_bar::path_tangent(p, theta, dy)) << theta;
    EXPECT_EQ(y[0], 0.0);
    EXPECT_EQ(y[1], 0.0);
    EXPECT_EQ(dy[0], 0.0);
    EXPECT_EQ(dy[1], 0.0);
  }
  for (double r : {0.0, kNaN}) {  // theta / r is infinite or NaN
    five_bar::Params bad;
    bad.r = r;
    EXPECT_FALSE(five_bar::path_point(bad, 0.1, y)) << r;
    EXPECT_FALSE(five_bar::path_tangent(bad, 0.1, dy)) << r;
    EXPECT_TRUE(y[0] == 0.0 && y[1] == 0.0 && dy[0] == 0.0 && dy[1] == 0.0);
  }
  five_bar::Params huge;  // sigma = (r cos, r sin) overflows; its tangent stays finite
  huge.r = kInf;
  EXPECT_FALSE(five_bar::path_point(huge, 0.1, y));
  EXPECT_TRUE(five_bar::path_tangent(huge, 0.1, dy));
  EXPECT_EQ(dy[1], 1.0);
  for (double r : {kNaN, kInf, 1e308}) {
    five_bar::Params bad;
    bad.r = r;
    EXPECT_FALSE(five_bar::path_interval(bad, interval)) << r;
    EXPECT_EQ(interval[0], 0.0);
    EXPECT_EQ(interval[1], 0.0);
  }
  EXPECT_TRUE(five_bar::path_point(p, 0.1, y));
  EXPECT_NEAR(y[0], p.r * std::cos(0.1 / p.r), 1e-15);
  EXPECT_TRUE(five_bar::path_interval(p, interval));
  EXPECT_DOUBLE_EQ(interval[1], 2 * M_PI * p.r);
}

TEST(HardeningTest, FastMathIsRefusedAtCompileTime) {
  const fs::path dir = scratch("fast_math");
  const std::string source = source_path("generated/five_bar/five_bar.cpp");
  for (const char* flag : {"-ffast-math", "-Ofast", "-ffinite-math-only"}) {
    std::string output;
    EXPECT_NE(run("c++ -std=c++17 " + std::string(flag) + " -c " + source + " -o " +
                      (dir / "x.o").string(),
                  &output),
              0)
        << flag;
    EXPECT_NE(output.find("must not be compiled with -ffast-math/-ffinite-math-only"),
              std::string::npos)
        << output;
  }
  EXPECT_EQ(run("c++ -std=c++17 -ffast-math -fno-finite-math-only -c " + source + " -o " +
                (dir / "x.o").string()),
            0);
}

// ---- 9-13: files ------------------------------------------------------------------------

struct Generated {
  int status;
  std::string output;
};
Generated generate_into(const std::string& target, const std::string& options = "",
                        const std::string& in_folder = "") {
  Generated g;
  const std::string cd = in_folder.empty() ? "" : "cd " + sh_quote(in_folder) + " && ";
  g.status = run(cd + kPfgen + " generate " + source_path("models/puck_circle.toml") + " -o " +
                     sh_quote(target) + " -q " + options,
                 &g.output);
  return g;
}

TEST(HardeningTest, ForceReplacesFoldersOnly) {
  const fs::path dir = scratch("force");
  write(dir / "plain", "user data\n");
  Generated g = generate_into((dir / "plain").string(), "--force");
  EXPECT_EQ(g.status, 2);
  EXPECT_NE(g.output.find("it exists and is not a folder (--force replaces only folders)"),
            std::string::npos)
      << g.output;
  EXPECT_EQ(read_file((dir / "plain").string()), "user data\n");
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0600), 0);
  g = generate_into((dir / "fifo").string(), "--force");
  EXPECT_EQ(g.status, 2);
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  // A device: refused before anything is touched (as root, /dev/null used to be replaced).
  g = generate_into("/dev/null", "--force");
  EXPECT_EQ(g.status, 2);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST(HardeningTest, TrailingSlashAndDotAreTheFolderItself) {
  const fs::path dir = scratch("slash");
  for (const std::string suffix : {"/", "/.", "//", "/./"}) {
    const Generated g = generate_into((dir / "out").string() + suffix);
    EXPECT_EQ(g.status, 0) << suffix << ": " << g.output;
    EXPECT_TRUE(fs::exists(dir / "out" / "puck_circle.hpp")) << suffix;
  }
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() == "out" ? 0 : 1;
  EXPECT_EQ(entries, 0u);  // no temporary sibling left
}

TEST(HardeningTest, ASymlinkIsFollowedAndADanglingOneRefused) {
  const fs::path dir = scratch("symlink");
  fs::create_directories(dir / "real");
  write(dir / "real" / "puck_circle.hpp", "// Generated by pfgen old\n");
  fs::create_directory_symlink("real", dir / "link");
  Generated g = generate_into((dir / "link").string());
  EXPECT_EQ(g.status, 0) << g.output;
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_NE(read_file((dir / "real" / "puck_circle.hpp").string()).find("content hash"),
            std::string::npos);
  fs::create_directory_symlink("nowhere", dir / "dangling");
  g = generate_into((dir / "dangling").string());
  EXPECT_EQ(g.status, 2);
  EXPECT_NE(g.output.find("it is a symbolic link to nowhere, which does not exist"),
            std::string::npos)
      << g.output;
  EXPECT_FALSE(fs::exists(dir / "nowhere"));
}

TEST(HardeningTest, TheCurrentFolderIsNeverReplaced) {
  const fs::path dir = scratch("cwd");
  fs::create_directories(dir / "inner");
  for (const std::string& target :
       {std::string("."), std::string(".."), (dir / "inner").string()}) {
    const Generated g = generate_into(target, "--force", (dir / "inner").string());
    EXPECT_EQ(g.status, 2) << target;
    EXPECT_NE(g.output.find("it is the current folder or contains it"), std::string::npos)
        << g.output;
  }
  EXPECT_TRUE(fs::is_directory(dir / "inner"));
}

// What SIGKILL leaves behind: a temporary sibling whose lock nobody holds. The next run
// removes it, and keeps a live run's and a folder without a lock file, which may be a
// user's (`.out.pfgen-backup`).
TEST(HardeningTest, StaleTemporariesOfKilledRunsAreRemoved) {
  const fs::path dir = scratch("stale");
  const auto old_time = fs::file_time_type::clock::now() - std::chrono::hours(1);
  auto leftover = [&](const std::string& name, bool with_lock) {
    fs::create_directories(dir / name);
    write(dir / name / "puck_circle.cpp", "// truncated");
    fs::last_write_time(dir / name, old_time);
    if (with_lock) {
      write(dir / (name + ".lock"), "");
      fs::last_write_time(dir / (name + ".lock"), old_time);
    }
  };
  leftover(".out.pfgen-Ab12Cd", true);
  leftover(".out.pfgen-Xy98Zw", false);
  leftover(".out.pfgen-backup", false);
  leftover(".out.pfgen-old", false);
  leftover(".out.pfgen-Live00", true);
  const int held = open((dir / ".out.pfgen-Live00.lock").c_str(), O_RDWR);
  ASSERT_GE(held, 0);
  ASSERT_EQ(flock(held, LOCK_EX), 0);     // a run that is still going
  leftover(".other.pfgen-Ab12Cd", true);  // another target's: not ours to judge
  const Generated g = generate_into((dir / "out").string());
  EXPECT_EQ(g.status, 0) << g.output;
  close(held);
  EXPECT_FALSE(fs::exists(dir / ".out.pfgen-Ab12Cd"));
  EXPECT_FALSE(fs::exists(dir / ".out.pfgen-Ab12Cd.lock"));
  EXPECT_TRUE(fs::exists(dir / ".out.pfgen-Xy98Zw"));
  EXPECT_TRUE(fs::exists(dir / ".out.pfgen-Live00"));
  EXPECT_TRUE(fs::exists(dir / ".out.pfgen-backup" / "puck_circle.cpp"));
  EXPECT_TRUE(fs::exists(dir / ".out.pfgen-old" / "puck_circle.cpp"));
  EXPECT_TRUE(fs::exists(dir / ".other.pfgen-Ab12Cd"));
  EXPECT_TRUE(fs::exists(dir / "out" / "puck_circle.hpp"));
}

TEST(HardeningTest, FolderNamesUpToTheFileNameLimitWork) {
  const fs::path dir = scratch("long");
  for (std::size_t length : {200u, 243u, 250u, 255u}) {
    const std::string name(length, 'd');
    const Generated first = generate_into((dir / name).string());
    EXPECT_EQ(first.status, 0) << length << ": " << first.output;
    const Generated again = generate_into((dir / name).string());  // the swap path
    EXPECT_EQ(again.status, 0) << length << ": " << again.output;
    EXPECT_TRUE(fs::exists(dir / name / "puck_circle.hpp")) << length;
  }
  std::size_t others = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    others += e.path().filename().string().find(".pfgen-") != std::string::npos;
  }
  EXPECT_EQ(others, 0u);
}

// The earlier output cannot be deleted (as root: an immutable file in it; otherwise: a
// read-only folder). The new output is in place, so the run succeeds with a warning.
TEST(HardeningTest, AnUndeletableEarlierOutputIsAWarningNotAFailure) {
  const fs::path dir = scratch("undeletable");
  ASSERT_EQ(generate_into((dir / "out").string()).status, 0);
  write(dir / "out" / "keep", "");
  std::string lock_command, unlock_command;
  if (geteuid() == 0) {
    lock_command = "chattr +i " + (dir / "out" / "keep").string();
    unlock_command = "chattr -i ";
  } else {
    lock_command = "chmod 555 " + (dir / "out").string();
    unlock_command = "chmod 755 ";
  }
  std::string output;
  ASSERT_EQ(run(lock_command, &output), 0) << output;
  const Generated g = generate_into((dir / "out").string(), "--force");
  // Undo the lock wherever the earlier output went, so the scratch folder can be removed.
  for (const auto& e : fs::directory_iterator(dir)) {
    const fs::path target = geteuid() == 0 ? e.path() / "keep" : e.path();
    if (fs::exists(target)) run(unlock_command + target.string());
  }
  EXPECT_EQ(g.status, 0) << g.output;
  EXPECT_NE(g.output.find("pfgen: warning: the earlier output could not be removed"),
            std::string::npos)
      << g.output;
  EXPECT_NE(read_file((dir / "out" / "puck_circle.hpp").string()).find("Generated by pfgen"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out" / "keep"));
}

// ---- 14: beam options -------------------------------------------------------------------

TEST(HardeningTest, BeamRefusesLengthsAndIndicesItCannotPrint) {
  std::string out, err;
  EXPECT_EQ(run_pfgen({"beam", "--length", "nan"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --length: unknown name \"nan\" in --length\n");
  EXPECT_EQ(run_pfgen({"beam", "--length", "1e308"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --length 1e308 gives mode constants beyond the range of double\n");
  EXPECT_EQ(out, "");
  EXPECT_EQ(run_pfgen({"beam", "--length", "-1"}, out, err), 2);
  EXPECT_EQ(err, "pfgen: error: --length must be positive\n");
  EXPECT_EQ(run_pfgen({"beam", "--length", "0.5", "--first-index", "2147483647"}, out, err), 2);
  EXPECT_NE(err.find("--first-index: Value 2147483647 not in range 0 to 1000000"),
            std::string::npos)
      << err;
  EXPECT_EQ(run_pfgen({"beam", "--length", "1/2"}, out, err), 0) << err;
  EXPECT_NE(out.find("phi4l = 2.82842712474619"), std::string::npos) << out;
}

// ---- 15: messages -----------------------------------------------------------------------

TEST(HardeningTest, ManyErrorsAreCollectedInLinearTime) {
  const fs::path dir = scratch("many_keys");
  std::string keys;
  for (int i = 0; i < 200000; ++i) keys += "k" + std::to_string(i) + " = 1\n";
  write(dir / "m.toml", puck_with("[parameters]", keys + "[parameters]"));
  const auto start = std::chrono::steady_clock::now();
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", (dir / "m.toml").string()}, out, err), 2);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 200000);
  // 27 s in Release when every error was compared with all before it; AddressSanitizer
  // slows the linear run itself to about 11 s on 2 busy cores.
#if PFGEN_SANITIZE
  EXPECT_LT(seconds, 25.0);
#else
  EXPECT_LT(seconds, 10.0);
#endif
}

TEST(HardeningTest, DevZeroAndFoldersAreNamedForWhatTheyAre) {
  std::string out, err;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(run_pfgen({"check", "/dev/zero"}, out, err), 2);
  EXPECT_EQ(err, "/dev/zero: error: file is larger than 16777216 bytes\n");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_EQ(run_pfgen({"check", "models"}, out, err), 2);
  EXPECT_EQ(err, "models: error: is a directory, not a model file\n");
}

TEST(HardeningTest, ASymbolicStopSaysWhatRanOut) {
  EXPECT_EQ(symbolic_stop_note(ChildOutcome::timed_out, 60, 4096),
            "symbolic form not found within 60 s (--symbolic-timeout); checked numerically only");
  EXPECT_EQ(symbolic_stop_note(ChildOutcome::out_of_memory, 60, 4096),
            "symbolic form not found within the memory budget of 4096 MiB (--budget-memory); "
            "checked numerically only");
  EXPECT_EQ(symbolic_stop_note(ChildOutcome::died, 60, 4096),
            "symbolic form could not be computed; checked numerically only");
}

// ---- found by attacking the first round of fixes ------------------------------------------

std::string emitted_header(const fs::path& dir, const std::string& model,
                           const std::string& options = "") {
  write(dir / "m.toml", model);
  std::string output;
  EXPECT_EQ(run(kPfgen + " generate " + (dir / "m.toml").string() + " -o " +
                    (dir / "out").string() + " -q --force " + options,
                &output),
            0)
      << output;
  return read_file((dir / "out" / "puck_circle.hpp").string()) +
         read_file((dir / "out" / "puck_circle.cpp").string());
}

// Transcendental constants are evaluated with the precision they need (the first round
// used 40 digits: sin(1e100) became 0.0, cos(1e64) lost 14 digits, exp(1e-300) - 1 was 0).
// Expected values: mpmath at 200 digits, rounded to double.
TEST(HardeningTest, TranscendentalConstantsAreEvaluatedPrecisely) {
  const fs::path dir = scratch("precise");
  const std::string text =
      emitted_header(dir, puck_with("M = 1.0",
                                    "M = 1.0\na = \"exp(1e-300) - 1\"\nb = \"sin(1e100)\"\n"
                                    "c = \"cos(1e64)\"\nd = \"sqrt(1 + 1e-80) - 1\""));
  EXPECT_NE(text.find("double a = 1.0e-300;"), std::string::npos);
  EXPECT_NE(text.find("double b = -0.3723761236612767;"), std::string::npos);
  EXPECT_NE(text.find("double c = -0.8477846633857893;"), std::string::npos);
  EXPECT_NE(text.find("double d = 5.0e-81;"), std::string::npos);
  // The same constant inside an expression (cos(10^100) = -0.92808190507465534...).
  const std::string inline_constant =
      emitted_header(dir, puck_with("y = [\"x1\", \"x2\"]", "y = [\"x1*cos(1e100)\", \"x2\"]"));
  EXPECT_NE(inline_constant.find("-0.9280819050746554 * q[0]"), std::string::npos)
      << inline_constant.substr(inline_constant.find("Status output("), 400);
  std::string out, err;
  write(dir / "bad.toml", puck_with("M = 1.0", "M = 1.0\na = \"sqrt(cos(1e100) - 1)\""));
  EXPECT_EQ(run_pfgen({"check", (dir / "bad.toml").string()}, out, err), 2);
  EXPECT_NE(err.find("bad.toml:9:5: error: parameter a is not a real number"), std::string::npos)
      << err;
  write(dir / "tiny.toml", puck_with("M = 1.0", "M = 1.0\na = \"exp(-800)\""));
  EXPECT_EQ(run_pfgen({"check", (dir / "tiny.toml").string()}, out, err), 2);
  EXPECT_NE(err.find("parameter a is 3.67e-348, outside the range of double"), std::string::npos)
      << err;
  write(dir / "sqrt.toml", puck_with("M = 1.0", "M = \"sqrt(-1)\""));
  EXPECT_EQ(run_pfgen({"check", (dir / "sqrt.toml").string()}, out, err), 2);
  EXPECT_NE(err.find("function sqrt in [parameters].M gives a number that is not real"),
            std::string::npos)
      << err;
}

// A float literal is rounded once, from the model's value: 1.0000000596046448 lies above the
// midpoint between 1 and the next float, so it is 1.00000012f, not 1.0f.
TEST(HardeningTest, FloatLiteralsAreRoundedOnce) {
  const fs::path dir = scratch("float_literal");
  const std::string text =
      emitted_header(dir, puck_with("M = 1.0", "M = 1.0000000596046448"), "--scalar float");
  EXPECT_NE(text.find("float M = 1.0000000596046448f;"), std::string::npos);
  // What the compiler reads from that literal; rounding through the double (exactly the
  // midpoint 1 + 2^-24) would give 1.0f.
  EXPECT_EQ(1.0000000596046448f, 1.00000012f);
  EXPECT_EQ(static_cast<float>(1.0000000596046448), 1.0f);
}

TEST(HardeningTest, BeamAndBudgetNumbersThatCannotBeUsedAreRefused) {
  std::string out, err;
  for (const char* length : {"1e308", "1.5e308", "1e154*1e154", "1e-206", "1e-250"}) {
    EXPECT_EQ(run_pfgen({"beam", "--length", length}, out, err), 2) << length << ": " << out;
  }
  for (const char* seconds : {"nan", "1e10", "0", "-1", "inf"}) {
    EXPECT_EQ(
        run_pfgen({"check", "models/puck_circle.toml", "--budget-seconds", seconds}, out, err), 2)
        << seconds;
    EXPECT_NE(err.find("--budget-seconds"), std::string::npos) << err;
    EXPECT_EQ(
        run_pfgen({"check", "models/puck_circle.toml", "--symbolic-timeout", seconds}, out, err), 2)
        << seconds;
  }
  EXPECT_EQ(run_pfgen({"check", "models/puck_circle.toml", "--budget-seconds", "604800"}, out, err),
            0)
      << err;
}

TEST(HardeningTest, OutputFolderPermissionsAreKeptAndFailedRunsLeaveNoParents) {
  const fs::path dir = scratch("permissions");
  fs::create_directories(dir / "private");
  fs::permissions(dir / "private", fs::perms::owner_all);
  ASSERT_EQ(generate_into((dir / "private").string(), "--force").status, 0);
  EXPECT_EQ(fs::status(dir / "private").permissions() & fs::perms::all, fs::perms::owner_all);
  // A new folder under umask 077 is private too.
  std::string output;
  EXPECT_EQ(run("umask 077 && " + kPfgen + " generate " + source_path("models/puck_circle.toml") +
                    " -o " + (dir / "fresh").string() + " -q",
                &output),
            0)
      << output;
  EXPECT_EQ(fs::status(dir / "fresh").permissions() & fs::perms::all, fs::perms::owner_all);
  // The folder name is too long: nothing is left, not even the parents pfgen created.
  const Generated g = generate_into((dir / "new1" / "new2" / std::string(256, 'x')).string());
  EXPECT_EQ(g.status, 2) << g.output;
  EXPECT_FALSE(fs::exists(dir / "new1"));
}

TEST(HardeningTest, TheRegenerateLineQuotesThePathForTheShell) {
  const fs::path dir = scratch("regenerate_line");
  fs::create_directories(dir / "inj;touch PWN;");
  const fs::path model = dir / "inj;touch PWN;" / "m $(id).toml";
  write(model, read_file(source_path("models/puck_circle.toml")));
  std::string output;
  ASSERT_EQ(run(kPfgen + " generate " + sh_quote(model.string()) + " -o " + (dir / "out").string() +
                    " -q",
                &output),
            0)
      << output;
  const std::string header = read_file((dir / "out" / "puck_circle.hpp").string());
  EXPECT_NE(header.find("Regenerate with: pfgen generate '" + model.string() + "' -o DIR"),
            std::string::npos)
      << header.substr(0, 600);
}

TEST(HardeningTest, ASubnormalSeedIsRefusedWhereItIsWritten) {
  const fs::path dir = scratch("seed");
  write(dir / "m.toml", puck_with("seed = [1.0, 0.0]", "seed = [1.0, 1e-310]"));
  std::string out, err;
  EXPECT_EQ(run_pfgen({"check", (dir / "m.toml").string()}, out, err), 2);
  EXPECT_NE(err.find("m.toml:31:14: error: [check].seed[1] is outside the range of double "
                     "(magnitude 2.2e-308 to 1.8e308)"),
            std::string::npos)
      << err;
}

}  // namespace
}  // namespace pfgen
