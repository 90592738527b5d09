#pragma once
// Test support: run the real slurry binary (SLURRY_BINARY, set by tests/CMakeLists.txt) with
// arguments through the shell, capturing stdout + stderr and the exit status.
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace slurry::test {

struct Outcome {
  int status;
  std::string output;
};

inline Outcome run_slurry(const std::string& args) {
  const std::string cmd = std::string(SLURRY_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (pipe && fgets(buf, sizeof buf, pipe)) out += buf;
  const int st = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace slurry::test
