// SPDX-License-Identifier: MIT
#include "measure.hpp"

#include "winnow/engine/simulation.hpp"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>

namespace winnow::bench {

namespace {

void copy_text(char* out, std::size_t size, const std::string& text) {
  const std::size_t n = std::min(size - 1, text.size());
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

bool write_all(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// Reads exactly `size` bytes; false at end of file or on error.
bool read_all(int fd, void* data, std::size_t size) {
  auto* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

CaseResult failure(char workload, const std::string& label, int threads, const std::string& why) {
  CaseResult r;
  r.workload = workload;
  r.threads = threads;
  r.set_label(label);
  r.set_error(why);
  return r;
}

}  // namespace

void CaseResult::set_label(const std::string& text) { copy_text(label, sizeof label, text); }
void CaseResult::set_error(const std::string& text) { copy_text(error, sizeof error, text); }

double wall_clock_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double current_rss_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0.0;
  long pages_total = 0, pages_resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  if (n != 2) return 0.0;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) * 1024.0;  // Linux reports KiB
}

std::uint64_t list_pairs(const engine::Simulation& sim) {
  const auto pairs = sim.neighbour_pairs(false);
  return pairs.sphere_sphere.size() + pairs.sphere_segment.size() + pairs.segment_segment.size();
}

std::vector<CaseResult> run_case(const std::function<std::vector<CaseResult>()>& work, bool isolated,
                                 char workload, const std::string& label, int threads) {
  if (!isolated) {
    try {
      return work();
    } catch (const std::exception& e) {
      return {failure(workload, label, threads, e.what())};
    }
  }
  // A child per case: its peak RSS is its own, and an OpenMP runtime never crosses a fork (the
  // parent runs no parallel region).
  int fds[2];
  if (::pipe(fds) != 0) return {failure(workload, label, threads, "pipe() failed")};
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = ::fork();
  if (pid < 0) return {failure(workload, label, threads, "fork() failed")};
  if (pid == 0) {
    ::close(fds[0]);
    std::vector<CaseResult> results;
    try {
      results = work();
    } catch (const std::exception& e) {
      results = {failure(workload, label, threads, e.what())};
    }
    for (const auto& r : results) write_all(fds[1], &r, sizeof r);
    ::close(fds[1]);
    std::fflush(stdout);
    std::fflush(stderr);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::vector<CaseResult> results;
  CaseResult r;
  while (read_all(fds[0], &r, sizeof r)) results.push_back(r);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (results.empty()) {
    std::string why = "the case's process ended without a result";
    if (WIFSIGNALED(status)) why += " (signal " + std::to_string(WTERMSIG(status)) + ")";
    if (WIFEXITED(status)) why += " (exit " + std::to_string(WEXITSTATUS(status)) + ")";
    results.push_back(failure(workload, label, threads, why));
  }
  return results;
}

}  // namespace winnow::bench
