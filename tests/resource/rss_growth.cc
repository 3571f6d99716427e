// Memory stays bounded over long runs: runs `hcc` twice on one model, a short run and a
// run N times longer, and compares the peak resident set size of the two child processes
// (getrusage(RUSAGE_CHILDREN) via wait4). The test fails when the long run's peak exceeds
// ratio * short peak + slack: memory that grows with the length of the run (rows held,
// modes or instants accumulated) shows up as a peak that grows with the run. Time is never
// asserted.
//
//   rss_growth [--skip REASON] --ratio R --slack-mb S HCC MODEL -- SHORT_ARGS... -- LONG_ARGS...
//
// The model's output goes to /dev/null (the args should say `--out /dev/null`). With
// --skip the test prints the reason and exits 77 (ctest's SKIP_RETURN_CODE): the sanitizer
// build uses it, because ASan's shadow memory and quarantine make RSS meaningless there.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

constexpr int kSkipCode = 77;

// Runs `argv` with stdout and stdin on /dev/null; returns the peak RSS in KiB, or -1 when
// the child did not exit 0.
long peak_rss_kib(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::fflush(nullptr);
  pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return -1;
  }
  if (pid == 0) {
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "r", stdin))
      _exit(127);
    execv(argv[0], argv.data());
    std::perror("execv");
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  if (wait4(pid, &status, 0, &ru) != pid) {
    std::perror("wait4");
    return -1;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "rss_growth: the run failed (status %d)\n", status);
    return -1;
  }
  return ru.ru_maxrss;  // KiB on Linux
}

int usage() {
  std::fprintf(
      stderr,
      "usage: rss_growth [--skip REASON] --ratio R --slack-mb S HCC MODEL -- SHORT_ARGS... "
      "-- LONG_ARGS...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  double ratio = 0.0, slack_mb = -1.0;
  size_t i = 0;
  for (; i < a.size() && a[i].rfind("--", 0) == 0 && a[i] != "--"; i += 2) {
    if (i + 1 >= a.size()) return usage();
    if (a[i] == "--skip") {
      std::printf("rss_growth: skipped: %s\n", a[i + 1].c_str());
      return kSkipCode;
    }
    if (a[i] == "--ratio") {
      ratio = std::atof(a[i + 1].c_str());
    } else if (a[i] == "--slack-mb") {
      slack_mb = std::atof(a[i + 1].c_str());
    } else {
      return usage();
    }
  }
  if (!(ratio >= 1.0) || !(slack_mb >= 0.0) || i + 3 > a.size() || a[i + 2] != "--") return usage();
  const std::string hcc = a[i], model = a[i + 1];
  std::vector<std::string> runs[2];
  int k = -1;
  for (size_t j = i + 2; j < a.size(); ++j) {
    if (a[j] == "--") {
      if (++k > 1) return usage();
      runs[k] = {hcc};
    } else {
      runs[k].push_back(a[j]);
    }
  }
  if (k != 1) return usage();
  long peak[2];
  for (int r = 0; r < 2; ++r) {
    runs[r].insert(runs[r].begin() + 2, model);  // hcc run MODEL --until ...
    std::string line;
    for (const auto& s : runs[r]) line += " " + s;
    std::printf("rss_growth: %s run:%s\n", r == 0 ? "short" : "long", line.c_str());
    peak[r] = peak_rss_kib(runs[r]);
    if (peak[r] < 0) return 1;
    std::printf("rss_growth: peak RSS %.1f MiB\n", static_cast<double>(peak[r]) / 1024.0);
  }
  const double bound_kib = ratio * static_cast<double>(peak[0]) + slack_mb * 1024.0;
  std::printf("rss_growth: bound %.2f x short + %.1f MiB = %.1f MiB\n", ratio, slack_mb,
              bound_kib / 1024.0);
  if (static_cast<double>(peak[1]) > bound_kib) {
    std::printf("rss_growth: FAIL: the long run's memory grew beyond the bound\n");
    return 1;
  }
  std::printf("rss_growth: ok\n");
  return 0;
}
