#pragma once
// The comparison runner: a scene's (method, e, nu) tasks, run in parallel,
// each result stored in its own file so that reruns skip finished work and
// shards of one scene can run on different machines and be merged.
#include <csignal>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "granular/compare/harness/result_files.hpp"
#include "granular/compare/harness/results.hpp"
#include "granular/compare/harness/scene.hpp"

namespace granular::compare {

/// Runs one task (builds only the engine that task needs).
MethodResult run_task(const Scene& s, const Task& t);

/// Stop requests (SIGINT/SIGTERM): install_stop_handlers() makes both set a
/// flag; run_tasks starts no new task once it is set, engines that can stop
/// mid-run (MD) return early, unfinished tasks write nothing, and run_tasks
/// throws Interrupted after the running tasks have ended.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
void install_stop_handlers();
/// The flag itself (for engines that poll it); non-zero once a stop was asked.
const volatile std::sig_atomic_t* stop_flag();
bool stop_requested();
/// True once SIGINT or SIGTERM set the flag (request_stop() alone does not).
bool stop_signalled();
/// Sets the flag as a signal would (e.g. when a collision limit is reached).
void request_stop() noexcept;
/// The same handlers for the length of one command (cli::dispatch wraps every
/// command in one): the flag is cleared on entry and the previous handlers come
/// back on exit.
class StopSignalScope {
 public:
  StopSignalScope();
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;
};

struct RunOptions {
  std::string out_dir;  ///< "" = keep nothing on disk
  int jobs = 1;
  bool progress = false;  ///< progress and ETA lines on stderr
  /// false: the first failed task makes run_tasks throw (after the others
  /// ended). true: a failed task gives a result with NaN values and
  /// `failed` set (nothing stored, so a rerun tries it again).
  bool keep_going = false;
};

/// Throws UsageError naming the task when an engine refuses its parameters.
void validate_tasks(const Scene& s, const std::vector<Task>& tasks);
/// Runs the tasks (skipping those with a valid result file in out_dir/points),
/// `jobs` at a time, and returns all results in task order.
std::vector<MethodResult> run_tasks(const Scene& s, const std::vector<Task>& tasks, const RunOptions& o);

/// Loads every result of the scene's tasks from the given directories;
/// throws UsageError listing what is missing, or naming both files when two
/// directories hold different values for the same task.
std::vector<MethodResult> load_results(const Scene& s, const std::vector<Task>& tasks,
                                       const std::vector<std::string>& dirs);

/// A result with NaN values, `failed` set and the given note, for a task
/// that failed or has not run.
MethodResult placeholder_result(const Scene& s, const Task& t, const std::string& note);
/// The results stored in DIR/points for the tasks; a task without a current
/// result file gets a placeholder_result ("not run: ..."). Runs nothing.
std::vector<MethodResult> available_results(const Scene& s, const std::vector<Task>& tasks,
                                            const std::string& dir);

}  // namespace granular::compare
