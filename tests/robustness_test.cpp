// Resource limits and interruption: the derivation budget (time, memory, expression size),
// the child process that enforces it, and an interrupted `pfgen generate` (SIGINT), which
// must leave the earlier output intact and nothing half-written.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <regex>
#include <thread>

#include "pfgen/app/derivation_budget.hpp"
#include "pfgen/common/child_process.hpp"
#include "pfgen/symbolic/expression_size.hpp"
#include "test_support.hpp"

namespace pfgen {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::run_pfgen;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST(ChildProcessTest, ReturnsTheResultAndForwardsMessagesLive) {
  std::ostringstream live;
  const ChildResult r = run_in_child(
      {5.0, 512},
      [](std::ostream& messages) {
        messages << "stage one\n";
        return std::string("result\0with a zero byte", 23);
      },
      live);
  EXPECT_EQ(r.outcome, ChildOutcome::finished);
  EXPECT_EQ(r.output, std::string("result\0with a zero byte", 23));
  EXPECT_EQ(live.str(), "stage one\n");
}

TEST(ChildProcessTest, ReportsExceptionsTimeoutsAndSignals) {
  std::ostringstream live;
  const ChildResult thrown = run_in_child(
      {5.0, 512}, [](std::ostream&) -> std::string { throw std::runtime_error("no"); }, live);
  EXPECT_EQ(thrown.outcome, ChildOutcome::failed);
  EXPECT_EQ(thrown.output, "no");

  const auto start = std::chrono::steady_clock::now();
  const ChildResult slow = run_in_child(
      {0.2, 512},
      [](std::ostream&) {
        std::this_thread::sleep_for(std::chrono::seconds(30));
        return std::string("late");
      },
      live);
  EXPECT_EQ(slow.outcome, ChildOutcome::timed_out);
  EXPECT_LT(seconds_since(start), 2.0);

  const ChildResult killed = run_in_child(
      {5.0, 512},
      [](std::ostream&) {
        raise(SIGKILL);
        return std::string();
      },
      live);
  EXPECT_EQ(killed.outcome, ChildOutcome::died);
  EXPECT_EQ(killed.signal, SIGKILL);
}

TEST(ChildProcessTest, MemoryLimit) {
  std::ostringstream live;
  const ChildResult r = run_in_child(
      {20.0, 256},
      [](std::ostream&) {
        std::vector<char> big(std::size_t{1} << 30, 1);  // 1 GiB, touched
        return std::to_string(big[12345]);
      },
      live);
  if (memory_limit_unsupported()) {
    // AddressSanitizer builds: documented as not enforcing the memory budget.
    EXPECT_EQ(r.outcome, ChildOutcome::finished);
    EXPECT_EQ(r.output, "1");
  } else {
    EXPECT_EQ(r.outcome, ChildOutcome::out_of_memory);
  }
}

TEST(DerivationBudgetTest, ExpressionSizeCountsSharedNodesEachTime) {
  GiNaC::realsymbol x("x"), y("y");
  EXPECT_EQ(expression_size(x, 100), 1u);
  EXPECT_EQ(expression_size(sin(x), 100), 2u);
  GiNaC::ex e = x;
  // e_k = (e_{k-1} + x) (e_{k-1} + y): the printed size doubles per level, the nodes are
  // shared, so counting must not take 2^40 steps.
  for (int k = 0; k < 40; ++k) e = (e + x) * (e + y);
  EXPECT_GT(expression_size(e, 1'000'000), 1'000'000u);  // saturated, and quickly
  EXPECT_EQ(expression_size(x + y, 100), 3u);
}

TEST(DerivationBudgetTest, SizeBudgetIsAnErrorWithExitStatus2AndNoOutput) {
  const std::string dir = ::testing::TempDir() + "/pfgen_size_budget";
  fs::remove_all(dir);
  std::string out, err;
  EXPECT_EQ(run_pfgen({"generate", "bench/models/chain3.toml", "-o", dir, "--budget-size", "1000"},
                      out, err),
            2);
  EXPECT_EQ(err,
            "bench/models/chain3.toml: error: the derived expressions have more than 1000 nodes, "
            "the derivation budget (raise it with --budget-size)\n");
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_EQ(run_pfgen({"eval", "bench/models/chain3.toml", "--q", "0,0,0", "--budget-size", "1000"},
                      out, err),
            2);
  EXPECT_EQ(out, "");
  // The same model within a large enough budget.
  EXPECT_EQ(run_pfgen({"generate", "bench/models/chain3.toml", "-o", dir, "-q", "--budget-size",
                       "100000"},
                      out, err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(dir + "/chain3.hpp"));
}

TEST(DerivationBudgetTest, TimeBudgetStopsALongDerivation) {
  const std::string dir = ::testing::TempDir() + "/pfgen_time_budget";
  fs::remove_all(dir);
  std::string out, err;
  const auto start = std::chrono::steady_clock::now();
  // The 12-link chain takes about a second to generate here: a fifth of a second stops it.
  EXPECT_EQ(
      run_pfgen({"generate", "bench/models/chain12.toml", "-o", dir, "--budget-seconds", "0.2"},
                out, err),
      2);
  EXPECT_LT(seconds_since(start), 2.0);
  // Issue 14.15: the message says what ran out and in which stage.
  EXPECT_TRUE(std::regex_match(
      err, std::regex("bench/models/chain12\\.toml: error: pfgen ran out of its time budget of "
                      "0\\.2 s while (reading the model file|checking the model's expressions|"
                      "deriving the mechanics \\(M, C, G, B\\)|deriving the control quantities "
                      "\\(lambda, pi, Lie derivatives\\)|emitting the controller code) \\(raise "
                      "it with --budget-seconds\\)\n")))
      << err;
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_EQ(run_pfgen({"check", "models/puck_circle.toml", "--budget-seconds", "0"}, out, err), 2);
  EXPECT_NE(err.find("--budget-seconds"), std::string::npos) << err;
  EXPECT_EQ(run_pfgen({"check", "models/puck_circle.toml", "--budget-memory", "-1"}, out, err), 2);
}

// Starts the real pfgen in its own process group (as a shell job is), interrupts the group
// after `delay` seconds as Ctrl-C would, and returns the wait status.
int interrupted_generate(const std::string& model, const std::string& dir, double delay) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 2);
    execl(PFGEN_BINARY, "pfgen", "generate", model.c_str(), "-o", dir.c_str(), "-q",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (seconds_since(start) < delay) {
    if (waitpid(pid, &status, WNOHANG) == pid) return status;  // finished before the interrupt
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(-pid, SIGINT);
  waitpid(pid, &status, 0);
  return status;
}

TEST(InterruptTest, SigintLeavesTheEarlierOutputOrTheCompleteNewOne) {
  const fs::path root = fs::path(::testing::TempDir()) / "pfgen_sigint";
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string dir = (root / "out").string(), reference = (root / "reference").string();
  std::string out, err;
  ASSERT_EQ(run_pfgen({"generate", "bench/models/chain10.toml", "-o", reference, "-q"}, out, err),
            0);
  const std::string new_header = read_file(reference + "/chain10.hpp");
  const std::string new_source = read_file(reference + "/chain10.cpp");
  int interrupted = 0, completed = 0;
  // From early in the derivation to past its end (chain10 takes about 0.75 s here), and
  // once not interrupted at all.
  for (double delay : {0.05, 0.3, 0.55, 0.65, 0.7, 0.75, 0.8, 0.9, 60.0}) {
    SCOPED_TRACE(delay);
    fs::remove_all(dir);
    ASSERT_EQ(run_pfgen({"generate", "models/puck_circle.toml", "-o", dir, "-q"}, out, err), 0);
    const std::string old_source = read_file(dir + "/puck_circle.cpp");
    const int status = interrupted_generate("bench/models/chain10.toml", dir, delay);
    if (WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), SIGINT);
      ++interrupted;
    } else {
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
      ++completed;
    }
    // Exactly the earlier output, or exactly the new one: nothing in between.
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    if (names == std::vector<std::string>{"puck_circle.cpp", "puck_circle.hpp"}) {
      EXPECT_EQ(read_file(dir + "/puck_circle.cpp"), old_source);
    } else {
      ASSERT_EQ(names, (std::vector<std::string>{"chain10.cpp", "chain10.hpp"}));
      EXPECT_EQ(read_file(dir + "/chain10.hpp"), new_header);
      EXPECT_EQ(read_file(dir + "/chain10.cpp"), new_source);
    }
    // No temporary folder left next to it.
    for (const auto& entry : fs::directory_iterator(root)) {
      const std::string name = entry.path().filename();
      EXPECT_TRUE(name == "out" || name == "reference") << name;
    }
  }
  EXPECT_GT(interrupted, 0);
  EXPECT_GT(completed, 0);
}

}  // namespace
}  // namespace pfgen
