#pragma once
// Small helpers shared by the subcommands.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

namespace magvis::app {

/// Prints "magvis <command>: <message>" to stderr and exits the command with
/// status 2 (CLI11 exits quietly on RuntimeError, so the message is printed here).
[[noreturn]] inline void fail(const std::string& command, const std::string& msg) {
  std::fprintf(stderr, "magvis %s: %s\n", command.c_str(), msg.c_str());
  throw CLI::RuntimeError(2);
}

}  // namespace magvis::app
