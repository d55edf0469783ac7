#pragma once
// SIGINT and SIGTERM as a request to stop, for the commands that can end
// early with what they have computed (run, demo, simulate, convert, serve).
// The first signal sets the flag that the command's processing loop asks
// (through predicate()); a second one more than 1 s later ends the process at
// once (the signal's default action). Within 1 s it is the same request
// delivered twice (coreutils `timeout` signals its child, then its process
// group: the second copy killed `timeout 60 magvis serve` before it wrote its
// statistics) and is ignored.
#include <functional>
#include <string>

namespace magvis::app {

/// The exit status of a command that stopped before the end of its input
/// and wrote what it had (marked incomplete); `serve` uses it for a log not
/// served to its end.
constexpr int kExitIncomplete = 3;

class StopSignals {
 public:
  /// Installs the handlers. `restart`: interrupted system calls are restarted
  /// (SA_RESTART); serve asks for false, so that its poll returns on a signal.
  explicit StopSignals(bool restart = true);
  /// Puts back the handlers that were there before.
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  /// A signal has come.
  static bool requested();
  /// "SIGINT" or "SIGTERM" (empty: none yet).
  static std::string name();
  /// requested() as a callable for the session's `stop` options.
  static std::function<bool()> predicate() {
    return [] { return requested(); };
  }
};

/// Prints "magvis <command>: interrupted by <signal>: <what>" on stderr and
/// ends the command with kExitIncomplete.
[[noreturn]] void interrupted(const std::string& command, const std::string& what);

}  // namespace magvis::app
