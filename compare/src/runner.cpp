#include "granular/compare/runner.hpp"

#include <sys/utsname.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "engines.hpp"
#include "granular/compare/io.hpp"
#include "granular/compare/steady_state.hpp"
#include "granular/theory/closed_forms.hpp"
#include "granular/theory/moment_equations.hpp"
#include "granular_version.hpp"

namespace granular::compare {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

std::vector<Point> scene_points(const Scene& s) {
  std::vector<Point> pts;
  for (std::size_t i = 0; i < s.e.size(); ++i)
    for (std::size_t j = 0; j < s.nu.size(); ++j) pts.push_back({i * s.nu.size() + j, s.e[i], s.nu[j]});
  return pts;
}

std::vector<Point> shard_points(const std::vector<Point>& points, int i, int n) {
  if (n < 1 || i < 1 || i > n)
    throw UsageError("shard " + std::to_string(i) + "/" + std::to_string(n) +
                     " is not of the form I/N with 1 <= I <= N");
  std::vector<Point> out;
  for (const auto& p : points)
    if (p.index % static_cast<std::size_t>(n) == static_cast<std::size_t>(i - 1)) out.push_back(p);
  return out;
}

std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto bad = [&]() { return UsageError("--shard: '" + text + "' is not of the form I/N with 1 <= I <= N"); };
  if (slash == std::string::npos) throw bad();
  int i = 0, n = 0;
  try {
    std::size_t p1 = 0, p2 = 0;
    i = std::stoi(text.substr(0, slash), &p1);
    n = std::stoi(text.substr(slash + 1), &p2);
    if (p1 != slash || p2 != text.size() - slash - 1) throw bad();
  } catch (const std::logic_error&) {
    throw bad();
  }
  if (n < 1 || i < 1 || i > n) throw bad();
  return {i, n};
}

std::vector<Task> scene_tasks(const Scene& s, const std::vector<Point>& points) {
  std::vector<Task> tasks;
  for (const auto& p : points)
    for (Method m : s.methods) tasks.push_back({m, p});
  return tasks;
}

MethodResult run_task(const Scene& s, const Task& t) {
  MethodResult r;
  switch (t.method) {
    case Method::TheoryHs:
    case Method::TheoryMm:
      r = detail::run_theory(s, t);
      break;
    case Method::DsmcHs:
    case Method::DsmcMm:
    case Method::DsmcMatched:
      r = detail::run_dsmc(s, t);
      break;
    case Method::Md:
      r = detail::run_md(s, t);
      break;
  }
  r.method = t.method;
  r.point = t.point;
  r.seed = point_seed(s.seed, t.point.e, t.point.nu, t.method);
  r.version = GRANULAR_GIT_DESCRIBE;
  return r;
}

// ---------------------------------------------------------------------------
// Serialisation
// ---------------------------------------------------------------------------

namespace {

json number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
double to_number(const json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}
json estimate_json(const Estimate& e) {
  return {{"value", number(e.value)}, {"standard_error", number(e.standard_error)}, {"samples", e.samples}};
}
Estimate estimate_from(const json& j) {
  return {to_number(j.at("value")), to_number(j.at("standard_error")), j.at("samples").get<std::size_t>()};
}

// The settings that decide a method's result at a point (not the grid, the
// method list or the description): a stored result with another fingerprint
// is stale.
json method_settings(const Scene& s, Method m) {
  json j;
  j["seed"] = s.seed;
  j["forcing.F"] = s.forcing;
  j["max_order"] = s.max_order;
  j["observables"] = s.observables;
  switch (m) {
    case Method::TheoryHs:
    case Method::TheoryMm:
      j["theory.order"] = s.theory.order;
      j["theory.nonlinear"] = s.theory.nonlinear;
      break;
    case Method::DsmcHs:
    case Method::DsmcMm:
      j["sampling"] = {s.sampling.snapshots, s.sampling.interval, s.sampling.transient};
      j["dsmc.particles"] = s.dsmc.particles;
      break;
    case Method::DsmcMatched:
      j["sampling"] = {s.sampling.snapshots, s.sampling.interval, s.sampling.transient};
      j["dsmc.particles"] = s.dsmc.particles;
      j["md.kick_ratio"] = s.md.kick_ratio;
      if (s.md.random_pairs) j["md.kick_scheme"] = "pairs";
      if (s.md.kicked_particles != 0) {
        j["md.kicked_particles"] = s.md.kicked_particles;
        j["md.particles"] = s.md.particles ? json(*s.md.particles) : json(nullptr);
        j["md.box"] = s.md.box ? json(*s.md.box) : json(nullptr);
      }
      break;
    case Method::Md:
      j["sampling"] = {s.sampling.snapshots, s.sampling.interval, s.sampling.transient};
      j["md.particles"] = s.md.particles ? json(*s.md.particles) : json(nullptr);
      j["md.box"] = s.md.box ? json(*s.md.box) : json(nullptr);
      j["md.kick_ratio"] = s.md.kick_ratio;
      j["md.tc"] = s.md.tc;
      // Only when set, so that results stored before these keys stay valid.
      if (s.md.random_pairs) j["md.kick_scheme"] = "pairs";
      if (s.md.kicked_particles != 0) j["md.kicked_particles"] = s.md.kicked_particles;
      break;
  }
  return j;
}

std::string token(double x) {
  std::string t = format_double(x);
  std::replace(t.begin(), t.end(), '.', 'p');
  return t;
}

}  // namespace

std::string result_file_name(const Task& t) {
  return std::string(method_name(t.method)) + "_e" + token(t.point.e) + "_nu" + token(t.point.nu) + ".json";
}

namespace {
bool result_from_json_unchecked(const Scene& s, const json& j, MethodResult& r);
// Version of the result-file layout: files of another version (or unreadable
// ones) are stale, so their task runs again instead of failing the run.
// Every file carries a checksum of its content: one without (written before
// checksums) or with a wrong one (edited, damaged) is stale too.
constexpr int result_format = 2;

// FNV-1a 64 of the compact dump of everything but the checksum itself.
std::string content_checksum(const json& j) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : j.dump()) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}
}  // namespace

std::string result_to_json(const Scene& s, const MethodResult& r) {
  json j;
  j["format"] = result_format;
  j["version"] = r.version;
  j["method"] = method_name(r.method);
  j["e"] = r.point.e;
  j["nu"] = r.point.nu;
  j["index"] = r.point.index;
  j["settings"] = method_settings(s, r.method);
  j["seed"] = r.seed;
  j["particles"] = r.particles;
  j["temperature"] = estimate_json(r.temperature);
  j["collision_frequency"] = estimate_json(r.collision_frequency);
  j["enskog_frequency"] = number(r.enskog_frequency);
  auto& a = j["a"] = json::array();
  for (const auto& x : r.a) a.push_back(estimate_json(x));
  j["collisions"] = r.collisions;
  j["seconds"] = r.seconds;
  auto& d = j["distribution"] = json::array();
  for (const auto& b : r.distribution)
    d.push_back({b.c_lo, b.c_mid, b.c_hi, b.fraction, b.f, b.f_se, b.f_mb, number(b.g), number(b.g_se),
                 b.tail, b.tail_mb});
  if (r.chaos.measured) {
    const ChaosSummary& c = r.chaos;
    j["chaos"] = {{"pre_first_shell", estimate_json(c.pre_first_shell)},
                  {"post_first_shell", estimate_json(c.post_first_shell)},
                  {"pre_contact", estimate_json(c.pre_contact)},
                  {"post_contact", estimate_json(c.post_contact)},
                  {"decay_exponent", number(c.decay_exponent)},
                  {"decay_exponent_se", number(c.decay_exponent_se)},
                  {"fit_from", c.fit_from},
                  {"fit_to", c.fit_to},
                  {"g_contact", estimate_json(c.g_contact)},
                  {"chi", c.chi},
                  {"mean_normal_speed", estimate_json(c.mean_normal_speed)},
                  {"mean_normal_speed_chaos", number(c.mean_normal_speed_chaos)},
                  {"mean_normal_speed_reference", estimate_json(c.mean_normal_speed_reference)}};
  }
  auto& corr = j["correlations"] = json::array();
  for (const auto& c : r.correlations)
    corr.push_back({c.r, estimate_json(c.parallel), estimate_json(c.approaching), estimate_json(c.separating),
                    estimate_json(c.g)});
  auto& speeds = j["collision_speeds"] = json::array();
  for (const auto& b : r.collision_speeds)
    speeds.push_back({b.x_lo, b.x_mid, b.x_hi, number(b.fraction), number(b.fraction_se), b.chaos, b.chaos_a2,
                      number(b.chaos_f), number(b.chaos_f_se)});
  if (!r.structure_factors.empty()) {
    auto& sf = j["structure_factors"] = json::array();
    for (const auto& q : r.structure_factors)
      sf.push_back({q.k, q.vectors, estimate_json(q.s_perp), estimate_json(q.s_par), estimate_json(q.s_nn),
                    q.tau_perp, q.tau_par, q.tau_nn, q.se_resolved});
    j["structure_factor_seconds"] = r.structure_factor_seconds;
  }
  j["note"] = r.note;
  j["checksum"] = content_checksum(j);
  return j.dump(1) + "\n";
}

bool result_from_json(const Scene& s, const std::string& text, MethodResult& r) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return false;
  try {
    if (j.value("format", 0) != result_format || !j.contains("checksum") || !j.at("checksum").is_string())
      return false;
    const std::string sum = j.at("checksum").get<std::string>();
    j.erase("checksum");
    if (sum != content_checksum(j)) return false;  // edited or damaged: recomputed
    MethodResult parsed;
    if (!result_from_json_unchecked(s, j, parsed)) return false;
    // Damage that still parses: every list the tables index must be whole.
    if (parsed.a.size() != static_cast<std::size_t>(s.max_order - 1)) return false;
    r = std::move(parsed);
    return true;
  } catch (const json::exception&) {
    return false;  // a key missing or of the wrong type: stale
  } catch (const std::out_of_range&) {
    return false;
  }
}

bool result_from_json(const Scene& s, const Task& t, const std::string& text, MethodResult& r) {
  MethodResult parsed;
  if (!result_from_json(s, text, parsed)) return false;
  // A file whose own method and point disagree with the task's (copied over
  // another point's file) belongs to another task: recomputed.
  if (parsed.method != t.method || parsed.point.index != t.point.index || parsed.point.e != t.point.e ||
      parsed.point.nu != t.point.nu || parsed.seed != point_seed(s.seed, t.point.e, t.point.nu, t.method))
    return false;
  r = std::move(parsed);
  return true;
}

namespace {
bool result_from_json_unchecked(const Scene& s, const json& j, MethodResult& r) {
  Method m{};
  bool found = false;
  for (Method c :
       {Method::TheoryHs, Method::TheoryMm, Method::DsmcHs, Method::DsmcMm, Method::Md, Method::DsmcMatched})
    if (j.at("method").get<std::string>() == method_name(c)) {
      m = c;
      found = true;
    }
  if (!found) return false;
  if (j.at("settings") != method_settings(s, m)) return false;
  r.method = m;
  r.point = {j.at("index").get<std::size_t>(), j.at("e").get<double>(), j.at("nu").get<double>()};
  r.seed = j.at("seed").get<std::uint64_t>();
  r.particles = j.at("particles").get<std::uint64_t>();
  r.temperature = estimate_from(j.at("temperature"));
  r.collision_frequency = estimate_from(j.at("collision_frequency"));
  r.enskog_frequency = to_number(j.at("enskog_frequency"));
  r.a.clear();
  for (const auto& x : j.at("a")) r.a.push_back(estimate_from(x));
  r.collisions = j.at("collisions").get<std::uint64_t>();
  r.seconds = j.at("seconds").get<double>();
  r.distribution.clear();
  for (const auto& b : j.at("distribution"))
    r.distribution.push_back({b.at(0).get<double>(), b.at(1).get<double>(), b.at(2).get<double>(),
                              b.at(3).get<double>(), b.at(4).get<double>(), b.at(5).get<double>(),
                              b.at(6).get<double>(), to_number(b.at(7)), to_number(b.at(8)),
                              b.at(9).get<double>(), b.at(10).get<double>()});
  r.chaos = {};
  if (j.contains("chaos")) {
    const json& c = j.at("chaos");
    r.chaos.measured = true;
    r.chaos.pre_first_shell = estimate_from(c.at("pre_first_shell"));
    r.chaos.post_first_shell = estimate_from(c.at("post_first_shell"));
    r.chaos.pre_contact = estimate_from(c.at("pre_contact"));
    r.chaos.post_contact = estimate_from(c.at("post_contact"));
    r.chaos.decay_exponent = to_number(c.at("decay_exponent"));
    r.chaos.decay_exponent_se = to_number(c.at("decay_exponent_se"));
    r.chaos.fit_from = c.at("fit_from").get<double>();
    r.chaos.fit_to = c.at("fit_to").get<double>();
    r.chaos.g_contact = estimate_from(c.at("g_contact"));
    r.chaos.chi = c.at("chi").get<double>();
    r.chaos.mean_normal_speed = estimate_from(c.at("mean_normal_speed"));
    r.chaos.mean_normal_speed_chaos = to_number(c.at("mean_normal_speed_chaos"));
    r.chaos.mean_normal_speed_reference = estimate_from(c.at("mean_normal_speed_reference"));
  }
  r.correlations.clear();
  for (const auto& c : j.at("correlations"))
    r.correlations.push_back({c.at(0).get<double>(), estimate_from(c.at(1)), estimate_from(c.at(2)),
                              estimate_from(c.at(3)), estimate_from(c.at(4))});
  r.collision_speeds.clear();
  for (const auto& b : j.at("collision_speeds"))
    r.collision_speeds.push_back({b.at(0).get<double>(), b.at(1).get<double>(), b.at(2).get<double>(),
                                  to_number(b.at(3)), to_number(b.at(4)), b.at(5).get<double>(),
                                  b.at(6).get<double>(), to_number(b.at(7)), to_number(b.at(8))});
  r.structure_factors.clear();
  if (j.contains("structure_factors")) {
    for (const auto& q : j.at("structure_factors")) {
      StructureFactorRow row{q.at(0).get<double>(), q.at(1).get<int>(), estimate_from(q.at(2)),
                             estimate_from(q.at(3)), estimate_from(q.at(4))};
      if (q.size() > 5) {  // written since the autocorrelation times were added
        row.tau_perp = q.at(5).get<double>(), row.tau_par = q.at(6).get<double>();
        row.tau_nn = q.at(7).get<double>(), row.se_resolved = q.at(8).get<bool>();
      }
      r.structure_factors.push_back(row);
    }
    r.structure_factor_seconds = j.at("structure_factor_seconds").get<double>();
  }
  r.note = j.at("note").get<std::string>();
  r.version = j.at("version").get<std::string>();
  return true;
}

}  // namespace

std::string scene_to_json(const Scene& s) {
  json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["source"] = s.source;
  json methods = json::array();
  for (Method m : s.methods) methods.push_back(method_name(m));
  j["methods"] = methods;
  j["e"] = s.e;
  j["nu"] = s.nu;
  j["seed"] = s.seed;
  j["forcing.F"] = s.forcing;
  j["max_order"] = s.max_order;
  j["observables"] = s.observables;
  j["sampling"] = {{"snapshots", s.sampling.snapshots},
                   {"interval_collision_times", s.sampling.interval},
                   {"transient_collision_times", s.sampling.transient}};
  j["theory"] = {{"order", s.theory.order}, {"nonlinear", s.theory.nonlinear}};
  j["dsmc"] = {{"particles", s.dsmc.particles}};
  j["md"] = {{"particles", s.md.particles ? json(*s.md.particles) : json(nullptr)},
             {"box", s.md.box ? json(*s.md.box) : json(nullptr)},
             {"kick_ratio", s.md.kick_ratio},
             {"tc", s.md.tc}};
  return j.dump(2);
}

// ---------------------------------------------------------------------------
// Running
// ---------------------------------------------------------------------------

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}
const volatile std::sig_atomic_t* stop_flag() { return &g_stop; }
bool stop_requested() { return g_stop != 0; }
void request_stop() noexcept { g_stop = 1; }

namespace {
struct sigaction g_old_int {
}, g_old_term{};
}  // namespace

StopSignalScope::StopSignalScope() {
  g_stop = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}
StopSignalScope::~StopSignalScope() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

namespace {

class Progress {
 public:
  Progress(const std::vector<Task>& tasks, bool enabled) : enabled_(enabled), total_(tasks.size()) {
    for (const auto& t : tasks) ++remaining_[t.method];
  }
  void done(const Task& t, double seconds, bool skipped, int jobs) {
    std::lock_guard lock(mutex_);
    ++finished_;
    --remaining_[t.method];
    if (!skipped) {
      sum_[t.method] += seconds;
      ++count_[t.method];
    }
    if (!enabled_) return;
    std::ostringstream os;
    os << "granular: [" << finished_ << "/" << total_ << "] " << method_name(t.method) << " e=" << t.point.e
       << " nu=" << t.point.nu << (skipped ? " already done" : " done in " + fixed(seconds) + " s");
    std::string eta;
    for (const auto& [m, left] : remaining_) {
      if (left == 0 || count_[m] == 0) continue;
      eta += std::string(eta.empty() ? "" : ", ") + method_name(m) + " " +
             fixed(sum_[m] / count_[m] * left / std::max(1, jobs)) + " s";
    }
    if (!eta.empty()) os << "; ETA " << eta;
    std::cerr << os.str() << std::endl;
  }

 private:
  static std::string fixed(double x) {
    std::ostringstream os;
    os.precision(x < 10 ? 2 : 0);
    os << std::fixed << x;
    return os.str();
  }
  bool enabled_;
  std::size_t total_, finished_ = 0;
  std::map<Method, std::size_t> remaining_, count_;
  std::map<Method, double> sum_;
  std::mutex mutex_;
};

}  // namespace

void validate_tasks(const Scene& s, const std::vector<Task>& tasks) {
  for (const auto& t : tasks) {
    try {
      if (t.method == Method::DsmcHs || t.method == Method::DsmcMm) detail::validate_dsmc(s, t);
      if (t.method == Method::Md) detail::validate_md(s, t);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string(method_name(t.method)) + " at e = " + format_double(t.point.e) +
                       ", nu = " + format_double(t.point.nu) + ": " + e.what());
    }
  }
}

std::vector<MethodResult> run_tasks(const Scene& s, const std::vector<Task>& tasks, const RunOptions& o) {
  validate_tasks(s, tasks);
  std::vector<MethodResult> results(tasks.size());
  std::vector<std::string> errors(tasks.size());
  Progress progress(tasks, o.progress);
  std::atomic<std::size_t> next{0};
  const fs::path points_dir = o.out_dir.empty() ? fs::path() : fs::path(o.out_dir) / "points";
  // Temporary files of an earlier run that was killed outright are removed,
  // but only provably stale ones: written on this host by a process that no
  // longer exists. Another process's in-flight file (a concurrent shard into
  // the same directory) is left alone.
  if (!o.out_dir.empty()) remove_stale_temporaries(points_dir.string());
  std::atomic<std::size_t> finished{0};
  std::atomic<bool> no_steady_state{false};
  auto worker = [&]() {
    for (std::size_t k = next++; k < tasks.size(); k = next++) {
      const Task& t = tasks[k];
      if (stop_requested()) continue;
      try {
        if (!o.out_dir.empty()) {
          const fs::path file = points_dir / result_file_name(t);
          if (fs::exists(file) && result_from_json(s, t, read_file(file.string()), results[k])) {
            ++finished;
            progress.done(t, 0, true, o.jobs);
            continue;
          }
        }
        results[k] = run_task(s, t);
        if (stop_requested()) continue;  // the engine may have returned early: not a result
        if (!o.out_dir.empty())
          write_file_atomic((points_dir / result_file_name(t)).string(), result_to_json(s, results[k]));
        ++finished;
        progress.done(t, results[k].seconds, false, o.jobs);
      } catch (const std::exception& e) {
        if (stop_requested()) continue;  // an engine stopped by the signal: not a failure
        if (dynamic_cast<const NoSteadyState*>(&e)) no_steady_state = true;
        errors[k] = std::string(method_name(t.method)) + " at e = " + format_double(t.point.e) +
                    ", nu = " + format_double(t.point.nu) + ": " + e.what();
        if (o.keep_going) {
          results[k] = placeholder_result(s, t, std::string("failed: ") + e.what());
          if (o.progress) std::cerr << "granular: " << errors[k] << std::endl;
          errors[k].clear();
        }
      }
    }
  };
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(tasks.size())));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (auto& th : threads) th.join();
  if (stop_requested()) {
    // Only tasks whose result is complete count (stored, or found stored).
    const std::size_t n = finished;
    throw Interrupted("interrupted: " + std::to_string(n) + " of " + std::to_string(tasks.size()) +
                      " tasks finished" +
                      (o.out_dir.empty() || n == 0 || !fs::is_directory(points_dir)
                           ? std::string()
                           : "; they are kept in " + points_dir.string() + ", rerun to continue"));
  }
  if (no_steady_state)
    for (const auto& e : errors)
      if (e.find("no steady state") != std::string::npos) throw NoSteadyState(e);
  for (const auto& e : errors)
    if (!e.empty()) throw std::runtime_error(e);
  return results;
}

MethodResult placeholder_result(const Scene& s, const Task& t, const std::string& note) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MethodResult r;
  r.method = t.method;
  r.point = t.point;
  r.seed = point_seed(s.seed, t.point.e, t.point.nu, t.method);
  r.temperature = r.collision_frequency = {nan, nan, 0};
  r.enskog_frequency = nan;
  r.a.assign(static_cast<std::size_t>(s.max_order - 1), Estimate{nan, nan, 0});
  r.failed = true;
  r.note = note;
  return r;
}

std::vector<MethodResult> available_results(const Scene& s, const std::vector<Task>& tasks,
                                            const std::string& dir) {
  std::vector<MethodResult> results(tasks.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const fs::path file = fs::path(dir) / "points" / result_file_name(tasks[k]);
    if (!(fs::exists(file) && result_from_json(s, tasks[k], read_file(file.string()), results[k])))
      results[k] =
          placeholder_result(s, tasks[k], "not run: no current result points/" + result_file_name(tasks[k]));
  }
  return results;
}

namespace {
// Two result files of one task agree when everything but the wall time, the
// program version and the checksum is equal.
bool same_values(const std::string& a, const std::string& b) {
  json x = json::parse(a), y = json::parse(b);
  for (json* j : {&x, &y})
    for (const char* key : {"seconds", "version", "checksum"}) j->erase(key);
  return x == y;
}
}  // namespace

std::vector<MethodResult> load_results(const Scene& s, const std::vector<Task>& tasks,
                                       const std::vector<std::string>& dirs) {
  std::vector<MethodResult> results(tasks.size());
  std::vector<std::string> missing;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    bool found = false;
    std::string found_file, found_text;
    for (const auto& d : dirs) {
      const fs::path file = fs::path(d) / "points" / result_file_name(tasks[k]);
      MethodResult r;
      if (!fs::exists(file)) continue;
      const std::string text = read_file(file.string());
      if (!result_from_json(s, tasks[k], text, r)) continue;
      if (!found) {
        results[k] = std::move(r);
        found = true;
        found_file = file.string();
        found_text = text;
        continue;
      }
      // The same task in two directories (shards that overlap, or a rerun):
      // the values must agree; which one to trust cannot be decided here.
      if (!same_values(found_text, text))
        throw UsageError("conflicting results for " + result_file_name(tasks[k]) + ": " + found_file +
                         " and " + file.string() + " hold different values (remove the wrong one)");
    }
    if (!found) missing.push_back(result_file_name(tasks[k]));
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i) list += (i ? ", " : "") + missing[i];
    if (missing.size() > 5) list += ", ...";
    throw UsageError(std::to_string(missing.size()) + " of " + std::to_string(tasks.size()) +
                     " results missing or stale (" + list + ")");
  }
  return results;
}

// ---------------------------------------------------------------------------
// Tables
// ---------------------------------------------------------------------------

namespace {

std::string column_token(Method m) {
  std::string t = method_name(m);
  std::replace(t.begin(), t.end(), '-', '_');
  return t;
}

const MethodResult* find(const std::vector<MethodResult>& rs, Method m, std::size_t index) {
  for (const auto& r : rs)
    if (r.method == m && r.point.index == index) return &r;
  return nullptr;
}

bool is_theory(Method m) { return m == Method::TheoryHs || m == Method::TheoryMm; }

}  // namespace

Table comparison_table(const Scene& s, const std::vector<MethodResult>& results) {
  std::vector<Column> cols = {{"e", "1", "normal coefficient of restitution"},
                              {"nu", "1", "volume fraction"}};
  for (Method m : s.methods) {
    cols.push_back({"a2_" + column_token(m), "1", std::string("a2 from ") + method_name(m)});
    if (!is_theory(m))
      cols.push_back({"a2_" + column_token(m) + "_se", "1", "standard error of the mean over snapshots"});
  }
  const bool md_dsmc = s.has(Method::Md) && s.has(Method::DsmcHs);
  if (md_dsmc) {
    cols.push_back({"md_minus_dsmc", "1", "a2(md) - a2(dsmc-hs)"});
    cols.push_back({"md_minus_dsmc_pct", "%", "100 (a2(md) - a2(dsmc-hs)) / |a2(dsmc-hs)|"});
    cols.push_back({"md_minus_dsmc_nse", "1", "(a2(md) - a2(dsmc-hs)) / sqrt(se_md^2 + se_dsmc^2)"});
  }
  const bool md_matched = s.has(Method::Md) && s.has(Method::DsmcMatched);
  if (md_matched) {
    cols.push_back(
        {"md_minus_dsmc_matched", "1", "a2(md) - a2(dsmc-matched): molecular chaos at equal forcing"});
    cols.push_back({"md_minus_dsmc_matched_se", "1", "sqrt(se_md^2 + se_dsmc_matched^2)"});
    cols.push_back({"md_minus_dsmc_matched_nse", "1", "(a2(md) - a2(dsmc-matched)) / its standard error"});
  }
  if (s.has(Method::DsmcHs) && s.has(Method::TheoryHs))
    cols.push_back({"dsmc_minus_theory_hs", "1", "a2(dsmc-hs) - a2(theory-hs)"});
  if (s.has(Method::DsmcMm) && s.has(Method::TheoryMm))
    cols.push_back({"dsmc_minus_theory_mm", "1", "a2(dsmc-mm) - a2(theory-mm)"});
  if (s.has(Method::Md))
    cols.push_back({"nu_coll_ratio_md", "1", "nu_coll(md) / Enskog nu_coll at md's T and a2"});
  const bool chaos = s.has(Method::Md) && s.wants("correlations");
  if (chaos) {
    cols.push_back(
        {"pre_contact", "1", "approaching-pair <c1|| c2||> extrapolated to contact (molecular chaos: 0)"});
    cols.push_back({"pre_contact_se", "1", "standard error (noise only)"});
    cols.push_back({"post_contact", "1", "separating-pair <c1|| c2||> extrapolated to contact"});
    cols.push_back({"post_contact_se", "1", "standard error (noise only)"});
    cols.push_back({"decay_exponent", "1", "alpha of <c1|| c2||>(r) ~ r^-alpha"});
    cols.push_back({"decay_exponent_se", "1", "standard error"});
    cols.push_back({"g_sigma_over_chi", "1", "g(r -> sigma) / chi_CS(nu)"});
  }
  for (Method m : s.methods)
    cols.push_back({"seconds_" + column_token(m), "s", std::string("wall seconds of ") + method_name(m)});

  Table t("comparison", cols);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& p : scene_points(s)) {
    if (s.methods.empty() || !find(results, s.methods.front(), p.index)) continue;  // not in this shard
    std::vector<Cell> row = {p.e, p.nu};
    auto a2 = [&](Method m) {
      const MethodResult* r = find(results, m, p.index);
      return r ? r->a.at(0) : Estimate{nan, nan, 0};
    };
    for (Method m : s.methods) {
      row.push_back(a2(m).value);
      if (!is_theory(m)) row.push_back(a2(m).standard_error);
    }
    if (md_dsmc) {
      const Estimate a = a2(Method::Md), b = a2(Method::DsmcHs);
      const double d = a.value - b.value;
      row.push_back(d);
      row.push_back(100.0 * d / std::abs(b.value));
      row.push_back(d / std::hypot(a.standard_error, b.standard_error));
    }
    if (md_matched) {
      const Estimate a = a2(Method::Md), b = a2(Method::DsmcMatched);
      const double d = a.value - b.value, se = std::hypot(a.standard_error, b.standard_error);
      row.push_back(d);
      row.push_back(se);
      row.push_back(d / se);
    }
    if (s.has(Method::DsmcHs) && s.has(Method::TheoryHs))
      row.push_back(a2(Method::DsmcHs).value - a2(Method::TheoryHs).value);
    if (s.has(Method::DsmcMm) && s.has(Method::TheoryMm))
      row.push_back(a2(Method::DsmcMm).value - a2(Method::TheoryMm).value);
    if (s.has(Method::Md)) {
      const MethodResult* r = find(results, Method::Md, p.index);
      row.push_back(r ? r->collision_frequency.value / r->enskog_frequency : nan);
      if (chaos) {
        const bool ok = r && r->chaos.measured;
        const ChaosSummary c = ok ? r->chaos : ChaosSummary{};
        row.push_back(ok ? c.pre_contact.value : nan);
        row.push_back(ok ? c.pre_contact.standard_error : nan);
        row.push_back(ok ? c.post_contact.value : nan);
        row.push_back(ok ? c.post_contact.standard_error : nan);
        row.push_back(ok ? c.decay_exponent : nan);
        row.push_back(ok ? c.decay_exponent_se : nan);
        row.push_back(ok ? c.g_contact.value / c.chi : nan);
      }
    }
    for (Method m : s.methods) {
      const MethodResult* r = find(results, m, p.index);
      row.push_back(r ? r->seconds : nan);
    }
    t.add_row(std::move(row));
  }
  return t;
}

Table sonine_table(const Scene& s, const std::vector<MethodResult>& results) {
  std::vector<Column> cols = {{"method", "", "method"},
                              {"e", "1", "restitution"},
                              {"nu", "1", "volume fraction"},
                              {"particles", "1", "particles (0: theory)"},
                              {"T", "m sigma^2/t^2", "granular temperature"},
                              {"T_se", "m sigma^2/t^2", "standard error"},
                              {"nu_coll", "1/t", "collision frequency per particle"},
                              {"nu_coll_se", "1/t", "standard error"},
                              {"nu_coll_enskog", "1/t", "Enskog nu_coll at the measured T and a2"}};
  for (int k = 2; k <= s.max_order; ++k) {
    cols.push_back({"a" + std::to_string(k), "1", "Sonine coefficient a_" + std::to_string(k)});
    cols.push_back({"a" + std::to_string(k) + "_se", "1", "standard error"});
  }
  cols.push_back({"collisions", "1", "collisions in the run"});
  cols.push_back({"seconds", "s", "wall seconds"});
  cols.push_back({"seed", "", "seed of this point"});
  Table t("sonine", cols);
  for (const auto& r : results) {
    std::vector<Cell> row = {std::string(method_name(r.method)),
                             r.point.e,
                             r.point.nu,
                             static_cast<std::int64_t>(r.particles),
                             r.temperature.value,
                             r.temperature.standard_error,
                             r.collision_frequency.value,
                             r.collision_frequency.standard_error,
                             r.enskog_frequency};
    for (int k = 2; k <= s.max_order; ++k) {
      const Estimate a = r.a.at(static_cast<std::size_t>(k - 2));
      row.push_back(a.value);
      row.push_back(a.standard_error);
    }
    row.push_back(static_cast<std::int64_t>(r.collisions));
    row.push_back(r.seconds);
    row.push_back(std::to_string(r.seed));
    t.add_row(std::move(row));
  }
  return t;
}

Table distribution_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("distribution", {{"method", "", ""},
                           {"e", "1", ""},
                           {"nu", "1", ""},
                           {"c", "1", "bin centre (scaled speed)"},
                           {"f", "1", "speed density"},
                           {"f_se", "1", "standard error"},
                           {"f_mb", "1", "Maxwell-Boltzmann bin mass / width"},
                           {"g", "1", "fraction / Maxwell-Boltzmann fraction - 1"},
                           {"g_se", "1", "standard error"},
                           {"tail", "1", "pi^{3/2} f~(c), Maxwell-Boltzmann: exp(-c^2)"},
                           {"tail_mb", "1", "Maxwell-Boltzmann value of tail"}});
  for (const auto& r : results)
    for (const auto& b : r.distribution)
      t.add_row({std::string(method_name(r.method)), r.point.e, r.point.nu, b.c_mid, b.f, b.f_se, b.f_mb, b.g,
                 b.g_se, b.tail, b.tail_mb});
  return t;
}

Table correlation_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("correlations", {{"method", "", ""},
                           {"e", "1", ""},
                           {"nu", "1", ""},
                           {"r", "sigma", "shell centre"},
                           {"parallel", "1", "<c1|| c2||>(r), all pairs"},
                           {"parallel_se", "1", "standard error"},
                           {"approaching", "1", "approaching pairs (r < 2)"},
                           {"approaching_se", "1", ""},
                           {"separating", "1", "separating pairs (r < 2)"},
                           {"separating_se", "1", ""},
                           {"g", "1", "radial distribution function (r < 2)"},
                           {"g_se", "1", ""}});
  for (const auto& r : results)
    for (const auto& c : r.correlations)
      t.add_row({std::string(method_name(r.method)), r.point.e, r.point.nu, c.r, c.parallel.value,
                 c.parallel.standard_error, c.approaching.value, c.approaching.standard_error,
                 c.separating.value, c.separating.standard_error, c.g.value, c.g.standard_error});
  return t;
}

Table collision_speed_table(const Scene&, const std::vector<MethodResult>& results) {
  Table t("collision_speeds",
          {{"method", "", ""},
           {"e", "1", ""},
           {"nu", "1", ""},
           {"x", "1", "bin centre, x = |g.n|/(2 sqrt(T)) before the collision"},
           {"x_lo", "1", "bin edge"},
           {"x_hi", "1", "bin edge"},
           {"fraction", "1", "measured fraction of collisions in the bin"},
           {"fraction_se", "1", "standard error over snapshot windows"},
           {"chaos", "1", "molecular chaos, Maxwellian: exp(-x_lo^2) - exp(-x_hi^2)"},
           {"chaos_a2", "1", "molecular chaos with the measured a2 (first Sonine order)"},
           {"chaos_f", "1", "molecular chaos for the measured f (random pairs of the snapshots)"},
           {"chaos_f_se", "1", "standard error over snapshot windows"},
           {"ratio", "1", "fraction / chaos_f"},
           {"ratio_se", "1", "standard error (both errors)"}});
  for (const auto& r : results)
    for (const auto& b : r.collision_speeds) {
      const double ratio = b.fraction / b.chaos_f;
      const double ratio_se =
          std::abs(ratio) * std::hypot(b.fraction_se / b.fraction, b.chaos_f_se / b.chaos_f);
      t.add_row({std::string(method_name(r.method)), r.point.e, r.point.nu, b.x_mid, b.x_lo, b.x_hi,
                 b.fraction, b.fraction_se, b.chaos, b.chaos_a2, b.chaos_f, b.chaos_f_se, ratio, ratio_se});
    }
  return t;
}

void write_outputs(const Scene& s, const std::vector<MethodResult>& results, const std::string& dir) {
  write_file_atomic((fs::path(dir) / "comparison.csv").string(), comparison_table(s, results).to_csv());
  write_file_atomic((fs::path(dir) / "sonine.csv").string(), sonine_table(s, results).to_csv());
  {
    // Theory curves for the figures on a fine grid of e: closed forms and the
    // steady state of the moment equations at the scene's order (e = 1 has no
    // steady state: left empty).
    Table curves("theory_curves",
                 {{"e", "1", ""},
                  {"a2_hs_first_sonine", "1", "a2^HS(3, e), first Sonine"},
                  {"a2_mm_small_inelasticity", "1", "(1-e^2)^2/4"},
                  {"a2_hs_moments", "1", "hard spheres, moment equations at theory.order"},
                  {"a2_mm_moments", "1", "pseudo-Maxwell, moment equations (exact for this model)"}});
    for (int i = 0; i <= 100; ++i) {
      const double e = i / 100.0;
      double hs = std::numeric_limits<double>::quiet_NaN(), mm = hs;
      if (i < 100) {
        theory::MomentParams p;
        p.order = s.theory.order;
        p.nonlinear = s.theory.nonlinear;
        p.e = e;
        hs = theory::solve_steady(p).a.at(0);
        p.model = theory::Model::PseudoMaxwell;
        mm = theory::solve_steady(p).a.at(0);
      }
      curves.add_row({e, theory::a2_hard_spheres(3, e), theory::a2_pseudo_maxwell(e), hs, mm});
    }
    write_file_atomic((fs::path(dir) / "theory_curves.csv").string(), curves.to_csv());
  }
  const Table dist = distribution_table(s, results);
  if (!dist.rows().empty()) write_file_atomic((fs::path(dir) / "distribution.csv").string(), dist.to_csv());
  const Table corr = correlation_table(s, results);
  if (!corr.rows().empty()) write_file_atomic((fs::path(dir) / "correlations.csv").string(), corr.to_csv());
  const Table sf = structure_factor_table(s, results);
  if (!sf.rows().empty()) {
    write_file_atomic((fs::path(dir) / "structure_factors.csv").string(), sf.to_csv());
    write_file_atomic((fs::path(dir) / "correlation_theory.csv").string(),
                      correlation_theory_table(s, results).to_csv());
    write_file_atomic((fs::path(dir) / "structure_summary.csv").string(),
                      structure_summary_table(s, results).to_csv());
  }
  const Table speeds = collision_speed_table(s, results);
  if (!speeds.rows().empty())
    write_file_atomic((fs::path(dir) / "collision_speeds.csv").string(), speeds.to_csv());
  json meta;
  meta["scene"] = json::parse(scene_to_json(s));
  meta["version"] = GRANULAR_GIT_DESCRIBE;
  utsname u{};
  if (uname(&u) == 0)
    meta["machine"] = {{"system", u.sysname},
                       {"release", u.release},
                       {"host", u.nodename},
                       {"arch", u.machine},
                       {"hardware_threads", std::thread::hardware_concurrency()}};
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      meta["machine"]["cpu"] = line.substr(line.find(':') + 2);
      break;
    }
  auto& runs = meta["runs"] = json::array();
  double total = 0;
  for (const auto& r : results) {
    runs.push_back({{"method", method_name(r.method)},
                    {"e", r.point.e},
                    {"nu", r.point.nu},
                    {"seed", r.seed},
                    {"seconds", r.seconds},
                    {"collisions", r.collisions},
                    {"note", r.note},
                    {"version", r.version}});
    total += r.seconds;
  }
  meta["total_task_seconds"] = total;
  write_file_atomic((fs::path(dir) / "run.json").string(), meta.dump(2) + "\n");
}

}  // namespace granular::compare
