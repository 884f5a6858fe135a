// `trackride sweep`: every combination of a scenario's swept keys (or one
// shard of them), in parallel, into DIR/sweep.csv (one row per case), with
// the directory rules of sweep_store.hpp (--resume, the manifest); and
// `trackride sweep-merge`, which joins shards.
#include "sweep.hpp"

#include "progress.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "trackride/errors.hpp"
#include "trackride/sweep.hpp"
#include "trackride/sweep_store.hpp"
#include "trackride/sweep_table.hpp"

namespace fs = std::filesystem;

int sweep_command(const SweepOptions& o, const std::atomic<int>& stop_signal) {
  // Threads beyond a few per core only cost memory; a million would abort
  // the process when the system refuses them.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int max_jobs = static_cast<int>(std::max(64u, 4 * cores));
  if (o.jobs > max_jobs)
    throw trackride::InputError("command line", "--jobs",
                                std::to_string(o.jobs) + " threads: at most " + std::to_string(max_jobs) +
                                    " (four per core, at least 64)");
  const trackride::SweepShard shard = o.shard.empty() ? trackride::SweepShard{} : trackride::parse_sweep_shard(o.shard);
  const trackride::SweepPlan plan = trackride::plan_sweep(trackride::SweepScenario::from_file(o.scenario), o.sets, shard);
  const fs::path dir(o.out_dir);
  trackride::SweepDirectory store(plan, o.out_dir, o.resume);  // one sweep (or run) per directory at a time
  const std::vector<trackride::SweepCase>& todo = store.todo();
  const int jobs = static_cast<int>(std::min<std::size_t>(o.jobs > 0 ? o.jobs : cores, std::max<std::size_t>(1, todo.size())));
  std::fprintf(stderr, "sweep %s%s: %zu cases (%zu done before), %d threads\n", o.scenario.c_str(),
               shard.whole() ? "" : (" shard " + o.shard + " of " + std::to_string(plan.cases.size()) + " cases").c_str(),
               store.total(), store.done(), jobs);
  Progress progress(store.total(), store.done(), "cases");
  const auto t0 = std::chrono::steady_clock::now();
  trackride::run_sweep(plan.scenario, plan.sets, todo, jobs, o.keep_runs ? (dir / "cases").string() : "",
                       [&](const trackride::SweepCase& c, const trackride::CaseOutcome& out) {
                         if (!out.ok && stop_signal.load() != 0) return;  // cut short: not done
                         store.record(c.index, trackride::sweep_table_row(c, out, plan.fingerprints[static_cast<std::size_t>(c.index)]));
                         std::string values;
                         for (std::size_t a = 0; a < plan.keys.size(); ++a)
                           values += " " + plan.keys[a] + "=" + c.values[a];
                         char how[64];
                         std::snprintf(how, sizeof how, "%s in %.2f s:", out.ok ? "ok" : "FAILED", out.wall_s);
                         progress.update(out.ok, "case " + std::to_string(c.index),
                                         how + values + (out.ok ? "" : ": " + out.error));
                       },
                       &stop_signal);
  if (const int sig = stop_signal.load(); sig != 0) {
    std::fprintf(stderr, "\ntrackride: sweep interrupted by signal %d: %zu of %zu cases done, kept in %s; "
                 "the rest did not run (rerun with --resume)\n", sig, store.done(), store.total(),
                 store.partial_path().c_str());
    return 128 + sig;
  }
  const std::size_t failed = store.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu cases (%zu run now, %zu failed) in %.2f s -> %s\n", o.scenario.c_str(), store.total(),
              todo.size(), failed, wall, store.table_path().c_str());
  return failed ? 1 : 0;
}

int sweep_merge_command(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  const trackride::SweepMerge m = trackride::merge_sweep_shards(shard_dirs, out_dir);
  std::printf("%d shards: %zu cases (%zu failed) -> %s\n", m.shards, m.cases, m.failed,
              (fs::path(out_dir) / "sweep.csv").string().c_str());
  return m.failed ? 1 : 0;
}
