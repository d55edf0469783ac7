#pragma once
// Runs the magvis executable (MAGVIS_EXE, set by the test's CMake target) with
// arguments, stdout and stderr together, for the command-line tests.
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#ifndef MAGVIS_EXE
#error "MAGVIS_EXE must name the magvis executable"
#endif

namespace magvis::test {

/// The whole content of a file (empty if it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Command {
  int status = -1;
  std::string output;
};

/// `env` is a prefix such as "PATH=/nowhere" (empty: none).
inline Command runMagvis(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + (env.empty() ? "" : " ") + "'" MAGVIS_EXE "' " + args + " 2>&1";
  Command c;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return c;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) c.output.append(buf, n);
  const int st = ::pclose(p);
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return c;
}

}  // namespace magvis::test
