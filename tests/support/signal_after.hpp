#pragma once
// Sends a signal to a command once a given line of progress has appeared on
// its stderr (instead of after a fixed sleep, which flakes on a loaded
// machine). Gives up waiting after 120 s, or as soon as the command exits.
#include <string>

#include "run_command.hpp"

namespace granular::test {

/// Runs `command` in the background, waits until its stderr contains
/// `progress` (a fixed string, no single quotes), sends `signal` (e.g. "INT"),
/// waits for it and prints "code=<exit code>" on stdout; the command's stdout
/// and stderr are passed through.
inline CommandResult signal_after_progress(const std::string& command, const std::string& progress,
                                           const std::string& signal) {
  static int counter = 0;
  const std::string err =
      "/tmp/granular_signal_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::string script =
      "(" + command + " 2>" + err + " & pid=$!; i=0; while ! grep -qF '" + progress + "' " + err +
      " && kill -0 $pid 2>/dev/null && [ $i -lt 2400 ]; do sleep 0.05; i=$((i+1)); done; kill -" + signal +
      " $pid; wait $pid; echo code=$?; cat " + err + " >&2; rm -f " + err + ")";
  return run_command(script);
}

}  // namespace granular::test
