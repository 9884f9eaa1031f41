#include "pfgen/common/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <new>
#include <streambuf>

#if defined(__SANITIZE_ADDRESS__)
#define PFGEN_NO_ADDRESS_LIMIT 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PFGEN_NO_ADDRESS_LIMIT 1
#endif
#endif

namespace pfgen {
namespace {

// Result framing on the result pipe: one tag byte, then the text.
constexpr char kFinished = 'R';
constexpr char kFailed = 'E';
constexpr char kOutOfMemory = 'M';
constexpr char kStage = 'S';  // precedes the result, any number of times: 'S' stage '\0'

int stage_fd = -1;  // the result pipe, in a run_in_child child

void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t w = write(fd, data, size);
    if (w <= 0) return;
    data += w;
    size -= static_cast<std::size_t>(w);
  }
}

// Unbuffered: every write reaches the pipe at once, so progress is seen live.
class FdStreambuf : public std::streambuf {
 public:
  explicit FdStreambuf(int fd) : fd_(fd) {}

 protected:
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) {
      const char ch = static_cast<char>(c);
      write_all(fd_, &ch, 1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    write_all(fd_, s, static_cast<std::size_t>(n));
    return n;
  }

 private:
  int fd_;
};

[[noreturn]] void run_child(const ChildLimits& limits,
                            const std::function<std::string(std::ostream&)>& work, int result_fd,
                            int live_fd, pid_t parent) {
  // A child whose parent is gone (killed, interrupted) has no one to report to.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(1);
#ifndef PFGEN_NO_ADDRESS_LIMIT
  if (limits.memory_mib > 0) {
    const rlim_t bytes = static_cast<rlim_t>(limits.memory_mib) << 20;
    const rlimit memory{bytes, bytes};
    setrlimit(RLIMIT_AS, &memory);
  }
#else
  (void)limits;
#endif
  stage_fd = result_fd;
  std::string result;
  {
    FdStreambuf buffer(live_fd);
    std::ostream live(&buffer);
    try {
      result = kFinished + work(live);
    } catch (const std::bad_alloc&) {
      result = std::string(1, kOutOfMemory);
    } catch (const std::exception& e) {
      result = kFailed + std::string(e.what());
    }
  }
  write_all(result_fd, result.data(), result.size());
  close(result_fd);
  close(live_fd);
  // No destructors of the parent's objects, no atexit handlers: this is a copy.
  _exit(0);
}

}  // namespace

bool run_program(const std::vector<std::string>& argv, const std::string& folder) {
  return run_program_logged(argv, folder, "/dev/null") == 0;
}

int run_program_logged(const std::vector<std::string>& argv, const std::string& folder,
                       const std::string& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int null = open("/dev/null", O_RDONLY);
    const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null >= 0) dup2(null, STDIN_FILENO);
    if (out >= 0) {
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
    }
    if (chdir(folder.c_str()) == 0) execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void append_record(std::string& out, const std::string& text) {
  out += std::to_string(text.size()) + "\n" + text;
}

bool read_record(const std::string& data, std::size_t& at, std::string& text) {
  const std::size_t newline = data.find('\n', at);
  if (newline == std::string::npos || newline == at || newline - at > 20) return false;
  std::size_t size = 0;
  for (std::size_t i = at; i < newline; ++i) {
    if (data[i] < '0' || data[i] > '9') return false;
    size = size * 10 + static_cast<std::size_t>(data[i] - '0');
  }
  if (size > data.size() - newline - 1) return false;
  text = data.substr(newline + 1, size);
  at = newline + 1 + size;
  return true;
}

void announce_stage(const std::string& stage) {
  if (stage_fd < 0) return;
  const std::string record = kStage + stage + '\0';
  write_all(stage_fd, record.data(), record.size());
}

bool memory_limit_unsupported() {
#ifdef PFGEN_NO_ADDRESS_LIMIT
  return true;
#else
  return false;
#endif
}

ChildResult run_in_child(const ChildLimits& limits,
                         const std::function<std::string(std::ostream& live)>& work,
                         std::ostream& live) {
  ChildResult r;
  int result_pipe[2], live_pipe[2];
  if (pipe(result_pipe) != 0) return r;
  if (pipe(live_pipe) != 0) {
    close(result_pipe[0]);
    close(result_pipe[1]);
    return r;
  }
  live.flush();
  std::fflush(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    for (int fd : {result_pipe[0], result_pipe[1], live_pipe[0], live_pipe[1]}) close(fd);
    return r;
  }
  if (pid == 0) {
    close(result_pipe[0]);
    close(live_pipe[0]);
    run_child(limits, work, result_pipe[1], live_pipe[1], parent);
  }
  close(result_pipe[1]);
  close(live_pipe[1]);

  std::string result;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(limits.seconds * 1000));
  bool result_open = true, live_open = true, timed_out = false;
  char buffer[65536];
  while (result_open || live_open) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd fds[2] = {{result_open ? result_pipe[0] : -1, POLLIN, 0},
                     {live_open ? live_pipe[0] : -1, POLLIN, 0}};
    const int ready = poll(fds, 2, static_cast<int>(left));
    if (ready <= 0) continue;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = read(fds[i].fd, buffer, sizeof buffer);
      if (n <= 0) {
        (i == 0 ? result_open : live_open) = false;
      } else if (i == 0) {
        result.append(buffer, static_cast<std::size_t>(n));
      } else {
        live.write(buffer, n);
        live.flush();
      }
    }
  }
  close(result_pipe[0]);
  close(live_pipe[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::size_t at = 0;
  while (at < result.size() && result[at] == kStage) {
    const std::size_t end = result.find('\0', at);
    if (end == std::string::npos) break;
    r.stage = result.substr(at + 1, end - at - 1);
    at = end + 1;
  }
  result.erase(0, at);
  if (timed_out) {
    r.outcome = ChildOutcome::timed_out;
  } else if (WIFSIGNALED(status)) {
    r.outcome = ChildOutcome::died;
    r.signal = WTERMSIG(status);
  } else if (result.empty()) {
    r.outcome = ChildOutcome::died;
  } else {
    r.outcome = result[0] == kFinished      ? ChildOutcome::finished
                : result[0] == kFailed      ? ChildOutcome::failed
                : result[0] == kOutOfMemory ? ChildOutcome::out_of_memory
                                            : ChildOutcome::died;
    r.output = result.substr(1);
  }
  return r;
}

}  // namespace pfgen
