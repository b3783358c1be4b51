#pragma once
// Shared helpers for integration tests: the real-data folder and running the CLI.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "pickplan/core/error.hpp"

namespace pickplan::testing {

/// The message of the InputError `f` throws, "(no error)" when it throws none.
inline std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

/// ../shared/data. When it is missing the calling test is skipped — or fails when CI=true,
/// so a CI run can never pass by skipping the real-data suite.
inline std::filesystem::path shared_data() { return PICKPLAN_SHARED_DATA; }
/// The project's source folder (data/ holds the shipped models).
inline const std::filesystem::path kSrc = PICKPLAN_SOURCE_DIR;
/// A minimal parallel-jaw hand file's text, for tests that vary it: its URDF (the shipped
/// Franka hand's) is copied into `dir`, where the YAML must be written.
inline std::string minimal_hand_yaml(const std::filesystem::path& dir) {
  std::filesystem::copy_file(kSrc / "data/hands/franka_hand/franka_hand.urdf", dir / "franka_hand.urdf",
                             std::filesystem::copy_options::overwrite_existing);
  return "name: h\nurdf: franka_hand.urdf\ntcp: {parent: hand, position: {x: 0, y: 0, z: 0.1}}\n"
         "closing:\n  - {joint: finger_joint1, direction: -1}\n"
         "preshapes:\n  open: {finger_joint1: 0.04}\nmax_aperture: 0.08\n";
}

/// `--robot URDF --srdf SRDF` of the shipped Panda.
inline std::string panda_args() {
  return "--robot '" + (kSrc / "data/robots/panda/panda.urdf").string() + "' --srdf '" +
         (kSrc / "data/robots/panda/panda.srdf").string() + "'";
}

#define PICKPLAN_REQUIRE_SHARED_DATA()                                                            \
  do {                                                                                            \
    if (!std::filesystem::is_directory(::pickplan::testing::shared_data() / "objects")) {         \
      const char* ci = std::getenv("CI");                                                         \
      if (ci != nullptr && std::string(ci) == "true") {                                           \
        FAIL() << "CI=true but shared data is missing at " << ::pickplan::testing::shared_data(); \
      }                                                                                           \
      GTEST_SKIP() << "shared data not found at " << ::pickplan::testing::shared_data();          \
    }                                                                                             \
  } while (0)

/// A fresh folder under the system temp dir, named after the process and the running test,
/// removed with everything in it when the object goes out of scope.
/// A fresh folder for a test, removed with the object. Each instance in a process has its own
/// (the second of a test gets a "-2" suffix, and so on).
struct ScopedTempDir {
  std::filesystem::path path;
  ScopedTempDir() {
    static std::atomic<int> made{0};
    const int n = ++made;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = std::filesystem::temp_directory_path() /
           ("pickplan-test-" + std::to_string(::getpid()) + "-" +
            (info ? std::string(info->test_suite_name()) + "." + info->name() : "global") +
            (n > 1 ? "-" + std::to_string(n) : std::string()));
    std::filesystem::create_directories(path);
  }
  ~ScopedTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;
};

#ifdef PICKPLAN_CLI
struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

/// Temporary files for a child process's stdout and stderr (unique per process and call),
/// read back and removed by take().
struct CapturedOutput {
  CapturedOutput() {
    static std::atomic<int> counter{0};
    const auto dir = std::filesystem::temp_directory_path();
    const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(counter++);
    out_path = dir / ("pickplan-cli-" + tag + ".out");
    err_path = dir / ("pickplan-cli-" + tag + ".err");
  }
  void take(std::string& out, std::string& err) const {
    out = slurp(out_path);
    err = slurp(err_path);
    std::filesystem::remove(out_path);
    std::filesystem::remove(err_path);
  }
  static std::string slurp(const std::filesystem::path& p) {
    std::string s;
    if (FILE* f = std::fopen(p.c_str(), "rb")) {
      std::array<char, 4096> buf;
      std::size_t n;
      while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) s.append(buf.data(), n);
      std::fclose(f);
    }
    return s;
  }
  std::filesystem::path out_path, err_path;
};

/// Runs a shell command line, capturing stdout and stderr (stdin from /dev/null). Safe to
/// call from several threads at once.
inline CommandResult run_shell(const std::string& command) {
  const CapturedOutput files;
  const std::string cmd = command + " >'" + files.out_path.string() + "' 2>'" +
                          files.err_path.string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  files.take(r.out, r.err);
  return r;
}

/// Runs the pickplan CLI with `args` (a shell-quoted string), capturing stdout and stderr.
/// `prefix` goes before the program (e.g. a command that runs it as another user).
inline CommandResult run_cli(const std::string& args, const std::string& prefix = "") {
  return run_shell(prefix + std::string(" '") + PICKPLAN_CLI + "' " + args);
}

inline std::string quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// The shipped Panda-on-a-table pick scenario with the part 2.5 m away (out of reach), written
/// into `dir`; its path.
inline std::filesystem::path far_pick_scenario(const std::filesystem::path& dir) {
  std::ifstream in(kSrc / "data/scenarios/panda_table_pick.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string data = (kSrc / "data").string() + "/";
  for (std::string::size_type at; (at = text.find("../")) != std::string::npos;)
    text.replace(at, 3, data);
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"x: 0.6, y: 0", "x: 2.5, y: 0"},
                                 {"x: 0.5, y: 0.1", "x: 2.5, y: 0.1"}}) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const auto path = dir / "far.yaml";
  std::ofstream(path) << text;
  return path;
}

struct LimitedResult {
  int exit_code = -1;      // 128 + signal when killed by a signal
  bool timed_out = false;  // killed at the time cap
  long max_rss_kb = 0;     // peak resident memory of the CLI and the processes it waited for
  std::string out, err;
};

/// Runs the CLI with `args` (no shell) under an address-space cap (RLIMIT_AS, bytes) and a
/// wall-clock cap: the process group is killed when `timeout_s` runs out.
inline LimitedResult run_cli_limited(const std::vector<std::string>& args,
                                     std::uintmax_t max_address_space, double timeout_s) {
  const CapturedOutput files;
  const auto& out_path = files.out_path;
  const auto& err_path = files.err_path;
  std::vector<std::string> argv_s{PICKPLAN_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const rlimit lim{max_address_space, max_address_space};
    ::setrlimit(RLIMIT_AS, &lim);
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execv(PICKPLAN_CLI, argv.data());
    ::_exit(127);
  }
  LimitedResult r;
  int status = 0;
  rusage ru{};
  const auto start = std::chrono::steady_clock::now();
  while (::wait4(pid, &status, WNOHANG, &ru) == 0) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
        timeout_s) {
      r.timed_out = true;
      ::kill(-pid, SIGKILL);
      ::wait4(pid, &status, 0, &ru);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(-pid, SIGKILL);  // whatever the CLI left behind
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.max_rss_kb = ru.ru_maxrss;
  files.take(r.out, r.err);
  return r;
}
#endif  // PICKPLAN_CLI

}  // namespace pickplan::testing
