#pragma once
// Runs a shell command for the command-line tests and returns its exit status and its output
// (stdout; the caller appends 2>&1 to capture stderr too).
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace grainfit::testing {

struct CommandOutcome {
  int status = -1;     ///< exit status, or -1 if the command did not exit normally
  std::string output;  ///< everything it printed
};

inline CommandOutcome run_command(const std::string& cmd) {
  CommandOutcome o;
  FILE* pipe = popen(cmd.c_str(), "r");
  char buf[4096];
  while (pipe && fgets(buf, sizeof buf, pipe)) o.output += buf;
  const int raw = pipe ? pclose(pipe) : -1;
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return o;
}

}  // namespace grainfit::testing
