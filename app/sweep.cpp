// `trackride sweep`: every combination of a scenario's swept keys, in
// parallel, into DIR/sweep.csv (one row per case). Rows are appended to
// DIR/sweep.partial.csv as cases finish, so an interrupted sweep can be
// resumed; sweep.csv is written, sorted by case, only when all are done.
#include "sweep.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "trackride/json_input.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep_json.hpp"
#include "trackride/summary_json.hpp"
#include "trackride/output.hpp"
#include "trackride/scenario.hpp"
#include "trackride/sweep.hpp"

namespace {

namespace fs = std::filesystem;

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) q += (c == '"') ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return q + "\"";
}

std::string csv_value(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csv_field(v.get<std::string>());
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v.get<double>());
    return buf;
  }
  return csv_field(v.dump());
}

std::string row_text(const trackride::SweepCase& c, const trackride::CaseOutcome& out) {
  std::string row = std::to_string(c.index);
  auto field = [&row](const std::string& text) {
    row.push_back(',');
    row.append(text);
  };
  for (const auto& v : c.values) field(csv_value(nlohmann::json::parse(v)));
  field(out.ok ? "ok" : "failed");
  field(out.ok ? std::string() : csv_field(out.error));
  const nlohmann::json summary = out.ok ? trackride::summary_to_json(out.summary) : nlohmann::json::object();
  for (const std::string& f : trackride::sweep_summary_fields())
    field(summary.contains(f) ? csv_value(summary[f]) : std::string());
  return row;
}

// Rows of an earlier run of the same sweep, by case index; throws if the
// table is of a different sweep.
std::map<int, std::string> done_rows(const fs::path& file, const std::string& header) {
  std::map<int, std::string> rows;
  std::ifstream in(file);
  if (!in) return rows;
  std::string line;
  if (!std::getline(in, line)) return rows;
  if (line != header)
    throw trackride::InputError(file.string(), "", "made by a different sweep (its header differs); "
                                "remove it or run without --resume");
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    if (line.empty() || comma == std::string::npos) continue;  // a row cut short by an interrupt
    rows[std::stoi(line.substr(0, comma))] = line;
  }
  return rows;
}

class Progress {
 public:
  Progress(std::size_t total, std::size_t already)
      : total_(total), done_(already), start_done_(already), tty_(isatty(fileno(stderr)) != 0),
        t0_(std::chrono::steady_clock::now()) {}
  void update(const trackride::SweepCase& c, const trackride::CaseOutcome& out,
              const std::vector<std::string>& keys) {
    ++done_;
    failed_ += !out.ok;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double rate = static_cast<double>(done_ - start_done_) / std::max(elapsed, 1e-9);
    const double left = static_cast<double>(total_ - done_) / std::max(rate, 1e-9);
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * static_cast<double>(done_) / static_cast<double>(total_));
      std::fprintf(stderr, "\r%zu/%zu [%s%s] %.1f cases/s, %.0f s left%s   ", done_, total_,
                   std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), rate,
                   left, failed_ ? (", " + std::to_string(failed_) + " failed").c_str() : "");
      if (done_ == total_) std::fputc('\n', stderr);
    } else {
      std::string values;
      for (std::size_t a = 0; a < keys.size(); ++a) values += " " + keys[a] + "=" + c.values[a];
      std::fprintf(stderr, "case %d (%zu/%zu) %s in %.2f s:%s%s\n", c.index, done_, total_,
                   out.ok ? "ok" : "FAILED", out.wall_s, values.c_str(),
                   out.ok ? "" : (": " + out.error).c_str());
    }
  }
  std::size_t failed() const { return failed_; }

 private:
  std::size_t total_, done_, start_done_, failed_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace

int sweep_command(const SweepOptions& o, const std::atomic<int>& stop_signal) {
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
  std::string header = "case";
  for (const auto& a : axes) {
    keys.push_back(a.key);
    header.append(",").append(csv_field(a.key));
  }
  header.append(",status,error");
  for (const std::string& f : trackride::sweep_summary_fields()) header.append(",").append(f);

  const fs::path dir(o.out_dir), table = dir / "sweep.csv", partial = dir / "sweep.partial.csv";
  fs::create_directories(dir);
  std::map<int, std::string> rows;
  if (o.resume) {
    rows = done_rows(table, header);
    for (auto& [k, line] : done_rows(partial, header)) rows[k] = line;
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
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  std::fprintf(stderr, "sweep %s: %zu cases (%zu done before), %d threads\n", o.scenario.c_str(),
               cases.size(), cases.size() - todo.size(), jobs);
  Progress progress(cases.size(), cases.size() - todo.size());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    trackride::run_sweep(o.scenario, o.sets, todo, jobs, o.keep_runs ? (dir / "cases").string() : "",
                         [&](const trackride::SweepCase& c, const trackride::CaseOutcome& out) {
                           if (!out.ok && stop_signal.load() != 0) return;  // cut short: not done
                           rows[c.index] = row_text(c, out);
                           std::fprintf(log, "%s\n", rows[c.index].c_str());
                           std::fflush(log);
                           progress.update(c, out, keys);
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
