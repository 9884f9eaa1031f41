// Runs work that may not finish in a forked child process with a time and a memory limit.
// GiNaC cannot be interrupted, and a derivation of a hostile model can grow without
// bound: a child that is killed on time, or whose allocations fail past its address-space
// limit, turns both into an outcome the caller reports instead of a hang or an OOM kill.
#pragma once

#include <cstddef>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace pfgen {

struct ChildLimits {
  double seconds = 60.0;
  // Address space of the child; 0 = unlimited. Not applied under AddressSanitizer, which
  // reserves terabytes of address space for its shadow memory.
  std::size_t memory_mib = 4096;
};

enum class ChildOutcome {
  finished,       // work returned; `output` is its result
  failed,         // work threw; `output` is the exception's message
  timed_out,      // killed after `seconds`
  out_of_memory,  // an allocation failed at the memory limit
  died,           // the child ended otherwise (`signal` says how)
};

struct ChildResult {
  ChildOutcome outcome = ChildOutcome::died;
  std::string output;
  int signal = 0;
  std::string stage;  // the last announce_stage of the work, "" if none
};

// `work` runs in the child. What it writes to the stream it is given reaches `live` as it
// is written (progress messages); what it returns comes back as the result. The parent
// must not have started threads (fork).
ChildResult run_in_child(const ChildLimits& limits,
                         const std::function<std::string(std::ostream& live)>& work,
                         std::ostream& live);

// Several texts in one child result (run_in_child's work returns one string): each record
// is its length in decimal, a newline, and its bytes (any bytes, NUL included).
void append_record(std::string& out, const std::string& text);
// The record of `data` at `at`, which moves past it; false at the end or when malformed.
bool read_record(const std::string& data, std::size_t& at, std::string& text);

// Runs `argv` (argv[0] looked up in PATH) in `folder` with no shell, so that no path or
// name can inject a command; its standard output and error are discarded. True when it
// exited with status 0.
bool run_program(const std::vector<std::string>& argv, const std::string& folder);
// The same with its standard output and error written to the file `log`: the exit status,
// 127 when argv[0] could not be run, -1 when it was killed by a signal.
int run_program_logged(const std::vector<std::string>& argv, const std::string& folder,
                       const std::string& log);

// Tells the parent of the run_in_child child this process is (if it is one) which stage its
// work has reached ("deriving the mechanics"), so that a stop on the budget can say where
// the time or the memory went. Does nothing in other processes.
void announce_stage(const std::string& stage);

// True when this build cannot enforce ChildLimits::memory_mib.
bool memory_limit_unsupported();

}  // namespace pfgen
