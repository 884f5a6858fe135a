// `trackride sweep`: every combination of a scenario's swept keys, in
// parallel, into DIR/sweep.csv (one row per case). Rows are appended to
// DIR/sweep.partial.csv as cases finish, so an interrupted sweep can be
// resumed; sweep.csv is written, sorted by case, only when all are done.
#include "sweep.hpp"

#include "progress.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <thread>

#include "trackride/json_input.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep_json.hpp"
#include "trackride/summary_json.hpp"
#include "trackride/version.hpp"
#include "trackride/output.hpp"
#include "trackride/scenario.hpp"
#include "trackride/sweep.hpp"
#include "trackride/sweep_table.hpp"

namespace {

namespace fs = std::filesystem;

// The rows of DIR/sweep.csv or sweep.partial.csv from an earlier run of this
// sweep (none if the file is missing); a last row cut short is said on stderr.
std::map<int, std::string> done_rows(const fs::path& file, const std::string& header,
                                     const std::vector<trackride::SweepCase>& cases) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  trackride::SweepTableRows t = trackride::read_sweep_table(text, file.string(), header, cases);
  if (t.cut_line != 0)
    std::fprintf(stderr, "trackride: %s: line %zu was cut short; that case runs again\n", file.string().c_str(),
                 t.cut_line);
  return std::move(t.rows);
}

// What a sweep computes, case by case: a fingerprint of each case's expanded
// scenario (every key and value after every override, the vehicle inlined,
// the files it reads) and of the program's version, kept in
// DIR/sweep.manifest.json so that --resume can refuse a table of another sweep.
struct Manifest {
  nlohmann::json base;                    ///< the expanded scenario before the swept keys
  std::vector<std::string> fingerprints;  ///< one per case
};

Manifest make_manifest(const nlohmann::json& root, const SweepOptions& o,
                       const std::vector<trackride::SweepCase>& cases) {
  const std::string base_dir = fs::path(o.scenario).parent_path().string();
  Manifest m;
  m.base = trackride::expanded_scenario(root, o.scenario, base_dir, o.sets);
  m.base.erase("sweep");
  for (const auto& c : cases) {
    std::vector<std::string> overrides = o.sets;
    overrides.insert(overrides.end(), c.overrides.begin(), c.overrides.end());
    nlohmann::json expanded = trackride::expanded_scenario(root, o.scenario, base_dir, overrides);
    expanded.erase("sweep");
    m.fingerprints.push_back(trackride::fingerprint_hex(std::string(trackride::version()) + "\n" + expanded.dump()));
  }
  return m;
}

nlohmann::json manifest_json(const Manifest& m, const std::vector<trackride::SweepCase>& cases,
                             const std::vector<std::string>& keys) {
  nlohmann::json j = {{"trackride_version", trackride::version()}, {"keys", keys}, {"base", m.base}};
  nlohmann::json& list = j["cases"] = nlohmann::json::array();
  for (std::size_t k = 0; k < cases.size(); ++k) {
    nlohmann::json values = nlohmann::json::array();
    for (const auto& v : cases[k].values) values.push_back(nlohmann::json::parse(v));
    list.push_back({{"case", cases[k].index}, {"values", values}, {"fingerprint", m.fingerprints[k]}});
  }
  return j;
}

// Refuses a directory whose finished rows were made by another sweep,
// naming what differs.
void check_same_sweep(const fs::path& file, const nlohmann::json& old, const nlohmann::json& now,
                      const std::map<int, std::string>& rows) {
  const std::string name = file.string();
  auto refuse = [&](const std::string& what) {
    throw trackride::InputError(name, "", "made by a different sweep: " + what +
                                              "; remove the directory's tables or run without --resume");
  };
  if (!old.is_object() || !old.contains("cases")) refuse("unreadable manifest");
  if (old.value("trackride_version", "") != now["trackride_version"])
    refuse("trackride " + old.value("trackride_version", std::string("?")) + ", this is " +
           now["trackride_version"].get<std::string>());
  if (old["keys"] != now["keys"]) refuse("swept keys " + old["keys"].dump() + ", now " + now["keys"].dump());
  if (old["base"] != now["base"]) {
    std::string where;
    const nlohmann::json patch = nlohmann::json::diff(old["base"], now["base"]);
    for (std::size_t k = 0; k < patch.size() && k < 3; ++k) where += (k ? ", " : "") + patch[k]["path"].get<std::string>();
    refuse("the scenario differs at " + where + " (the file, the vehicle, a --set)");
  }
  if (old["cases"].size() != now["cases"].size())
    refuse(std::to_string(old["cases"].size()) + " cases, now " + std::to_string(now["cases"].size()));
  for (const auto& [index, line] : rows) {
    const nlohmann::json& a = old["cases"][index];
    const nlohmann::json& b = now["cases"][index];
    if (a["values"] != b["values"])
      refuse("case " + std::to_string(index) + " had values " + a["values"].dump() + ", now " + b["values"].dump());
    if (a["fingerprint"] != b["fingerprint"])
      refuse("case " + std::to_string(index) + " reads a file whose contents changed");
  }
}


}  // namespace

int sweep_command(const SweepOptions& o, const std::atomic<int>& stop_signal) {
  // Threads beyond a few per core only cost memory; a million would abort
  // the process when the system refuses them.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int max_jobs = static_cast<int>(std::max(64u, 4 * cores));
  if (o.jobs > max_jobs)
    throw trackride::InputError("command line", "--jobs",
                                std::to_string(o.jobs) + " threads: at most " + std::to_string(max_jobs) +
                                    " (four per core, at least 64)");
  const nlohmann::json root = trackride::parse_json_file(o.scenario);
  const auto axes = trackride::read_sweep_axes(root, o.scenario);
  if (axes.empty()) throw trackride::InputError(o.scenario, "sweep", "missing: nothing to sweep");
  const auto cases = trackride::expand_sweep(axes);
  // A sweep whose first case cannot even be read is an input error, not a table of failures.
  {
    std::vector<std::string> first = o.sets;
    first.insert(first.end(), cases[0].overrides.begin(), cases[0].overrides.end());
    trackride::scenario_from_json(root, o.scenario, fs::path(o.scenario).parent_path().string(), first);
  }
  std::vector<std::string> keys;
  for (const auto& a : axes) keys.push_back(a.key);
  const std::string header = trackride::sweep_table_header(keys);

  const fs::path dir(o.out_dir), table = dir / "sweep.csv", partial = dir / "sweep.partial.csv",
                 manifest_path = dir / "sweep.manifest.json";
  const trackride::DirectoryLock lock(dir.string());  // one sweep (or run) per directory at a time
  const nlohmann::json manifest = manifest_json(make_manifest(root, o, cases), cases, keys);
  std::map<int, std::string> rows;
  if (o.resume) {
    rows = done_rows(table, header, cases);
    for (auto& [k, line] : done_rows(partial, header, cases)) rows[k] = line;
    if (!rows.empty()) {
      if (!fs::exists(manifest_path))
        throw trackride::InputError(manifest_path.string(), "", "missing, so the finished rows cannot be checked "
                                    "against this sweep; remove the tables or run without --resume");
      check_same_sweep(manifest_path, trackride::parse_json_file(manifest_path.string()), manifest, rows);
    }
  }
  {
    trackride::AtomicFile f(manifest_path.string());
    std::fputs((manifest.dump(1) + "\n").c_str(), f.handle());
    f.commit();
  }
  std::vector<trackride::SweepCase> todo;
  for (const auto& c : cases)
    if (!rows.count(c.index)) todo.push_back(c);
  // The partial table holds every finished row, the resumed ones first.
  {
    std::FILE* f = std::fopen(partial.string().c_str(), "w");
    if (!f) throw std::runtime_error(partial.string() + ": cannot write");
    std::fprintf(f, "%s\n", header.c_str());
    for (const auto& [k, line] : rows) std::fprintf(f, "%s\n", line.c_str());
    std::fclose(f);
  }
  std::FILE* log = std::fopen(partial.string().c_str(), "a");
  if (!log) throw std::runtime_error(partial.string() + ": cannot append");
  const int jobs = static_cast<int>(std::min<std::size_t>(o.jobs > 0 ? o.jobs : cores, std::max<std::size_t>(1, todo.size())));
  std::fprintf(stderr, "sweep %s: %zu cases (%zu done before), %d threads\n", o.scenario.c_str(),
               cases.size(), cases.size() - todo.size(), jobs);
  Progress progress(cases.size(), cases.size() - todo.size(), "cases");
  const auto t0 = std::chrono::steady_clock::now();
  try {
    trackride::run_sweep(o.scenario, o.sets, todo, jobs, o.keep_runs ? (dir / "cases").string() : "",
                         [&](const trackride::SweepCase& c, const trackride::CaseOutcome& out) {
                           if (!out.ok && stop_signal.load() != 0) return;  // cut short: not done
                           rows[c.index] = trackride::sweep_table_row(c, out);
                           std::fprintf(log, "%s\n", rows[c.index].c_str());
                           std::fflush(log);
                           std::string values;
                           for (std::size_t a = 0; a < keys.size(); ++a) values += " " + keys[a] + "=" + c.values[a];
                           char how[64];
                           std::snprintf(how, sizeof how, "%s in %.2f s:", out.ok ? "ok" : "FAILED", out.wall_s);
                           progress.update(out.ok, "case " + std::to_string(c.index),
                                           how + values + (out.ok ? "" : ": " + out.error));
                         },
                         &stop_signal);
  } catch (...) {
    std::fclose(log);
    throw;
  }
  std::fclose(log);
  if (const int sig = stop_signal.load(); sig != 0) {
    std::fprintf(stderr, "\ntrackride: sweep interrupted by signal %d: %zu of %zu cases done, kept in %s; "
                 "the rest did not run (rerun with --resume)\n", sig, rows.size(), cases.size(),
                 partial.string().c_str());
    return 128 + sig;
  }
  trackride::AtomicFile out(table.string());
  std::fprintf(out.handle(), "%s\n", header.c_str());
  std::size_t failed = 0;
  for (const auto& [k, line] : rows) {
    std::fprintf(out.handle(), "%s\n", line.c_str());
    failed += line.find(",failed,") != std::string::npos;
  }
  out.commit();
  fs::remove(partial);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu cases (%zu run now, %zu failed) in %.2f s -> %s\n", o.scenario.c_str(),
              cases.size(), todo.size(), failed, wall, table.string().c_str());
  return failed ? 1 : 0;
}
