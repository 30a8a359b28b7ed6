#pragma once
// Sends a signal to a command once a given line of progress has appeared on
// its stderr, or once its signal handler is installed (instead of after a
// fixed sleep, which flakes on a loaded machine). Gives up waiting after
// 120 s, or as soon as the command exits.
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

/// Runs `command` (one simple command, so that $! is its process) in the
/// background, waits until its SIGINT or SIGTERM handler is installed (the
/// signal's bit in SigCgt of /proc/PID/status: the process has started and
/// will catch the signal, rather than die of it), sends `signal` ("INT" or
/// "TERM"), and reports like signal_after_progress. For commands without a
/// progress line; the run must be far longer than the test.
inline CommandResult signal_when_caught(const std::string& command, const std::string& signal) {
  static int counter = 0;
  const std::string err =
      "/tmp/granular_caught_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
  // SigCgt is a hex mask, bit n-1 for signal n: SIGINT (2) 0x2, SIGTERM (15) 0x4000;
  // the last four hex digits hold both.
  const std::string bit = signal == "INT" ? "0x2" : "0x4000";
  const std::string caught =
      "{ m=$(sed -n 's/^SigCgt:[[:space:]]*//p' /proc/$pid/status 2>/dev/null); [ -n \"$m\" ] && "
      "[ $(( 0x${m#\"${m%????}\"} & " +
      bit + " )) -ne 0 ]; }";
  const std::string script = "(" + command + " 2>" + err + " & pid=$!; i=0; while ! " + caught +
                             " && kill -0 $pid 2>/dev/null && [ $i -lt 2400 ]; do sleep 0.05; i=$((i+1)); "
                             "done; kill -" +
                             signal + " $pid; wait $pid; echo code=$?; cat " + err + " >&2; rm -f " + err +
                             ")";
  return run_command(script);
}

}  // namespace granular::test
