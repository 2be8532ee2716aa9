#pragma once
// Running the `rescan` executable (RESCAN_BINARY, set by tests/cli/CMakeLists.txt) from tests: exit code,
// stdout and stderr; and starting it in the background to kill it part-way.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace cli_support {

struct CmdResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Runs `rescan <args>` with no stdin; stdout and stderr go through files in `dir`.
inline CmdResult rescanCmd(const std::string& args, const std::filesystem::path& dir) {
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string(RESCAN_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  CmdResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// Starts `rescan <args>` through /bin/sh in its own process (output to `log`); returns its pid, or -1.
inline pid_t rescanStart(const std::string& args, const std::filesystem::path& log) {
  const std::string cmd = "exec " + std::string(RESCAN_BINARY) + " " + args + " >" + log.string() + " 2>&1 </dev/null";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

inline int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace cli_support
