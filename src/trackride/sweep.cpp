#include "trackride/sweep.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include "trackride/json_input.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/scenario_json.hpp"
#include "trackride/sweep_json.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/version.hpp"

namespace trackride {
namespace {

double round_significant(double v) {
  if (v == 0.0) return 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return std::strtod(buf, nullptr);
}

}  // namespace

std::vector<SweepAxis> read_sweep_axes(const nlohmann::json& root, const std::string& file) {
  std::vector<SweepAxis> axes;
  if (!root.is_object() || !root.contains("sweep")) return axes;
  const nlohmann::json& list = root["sweep"];
  if (!list.is_array() || list.empty())
    throw InputError(file, "sweep", "must be a non-empty list of {\"key\", \"values\" or \"from\"/\"to\"/\"step\"}");
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string where = "sweep[" + std::to_string(k) + "]";
    if (!list[k].is_object()) throw InputError(file, where, "must be an object");
    JsonObjectReader r(list[k], file, where);
    SweepAxis axis;
    axis.key = r.string("key");
    if (axis.key.empty() || axis.key == "sweep") r.fail("key", "must name a scenario key");
    for (const SweepAxis& a : axes)
      if (a.key == axis.key) r.fail("key", "\"" + axis.key + "\" is swept twice");
    if (r.has("values")) {
      const nlohmann::json& v = r.raw("values");
      if (!v.is_array() || v.empty()) r.fail("values", "must be a non-empty list");
      for (const nlohmann::json& value : v) axis.values.push_back(value.dump());
    } else {
      const double from = r.number("from", Range::kAny);
      const double to = r.number("to", Range::kAny);
      const double step = r.number("step", Range::kPositive);
      if (to < from) r.fail("to", "must be >= from");
      const double count = std::floor((to - from) / step + 1e-3) + 1.0;
      if (count > 1e6) r.fail("step", "gives more than 10^6 values");
      for (long i = 0; i < static_cast<long>(count); ++i)
        axis.values.push_back(nlohmann::json(round_significant(from + static_cast<double>(i) * step)).dump());
    }
    r.finish();
    axes.push_back(std::move(axis));
  }
  // Every combination is a case held in memory with its overrides: a million
  // is far beyond a day of runs on one machine, and refused before it is built.
  double cases = 1.0;
  for (const SweepAxis& a : axes) cases *= static_cast<double>(a.values.size());
  if (cases > kMaxSweepCases)
    throw InputError(file, "sweep", "gives " + std::to_string(static_cast<long long>(std::min(cases, 9e18))) +
                                        " cases, more than the limit of 1000000: sweep fewer values or split it");
  return axes;
}

std::vector<SweepAxis> read_sweep_axes(const std::string& path) {
  return read_sweep_axes(parse_json_file(path), path);
}

std::vector<SweepCase> expand_sweep(const std::vector<SweepAxis>& axes) {
  std::vector<SweepCase> cases;
  if (axes.empty()) return cases;
  std::vector<std::size_t> at(axes.size(), 0);
  for (int index = 0;; ++index) {
    SweepCase c;
    c.index = index;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      c.values.push_back(axes[a].values[at[a]]);
      c.overrides.push_back(axes[a].key + "=" + axes[a].values[at[a]]);
    }
    cases.push_back(std::move(c));
    std::size_t a = axes.size();
    while (a > 0 && ++at[a - 1] == axes[a - 1].values.size()) at[--a] = 0;
    if (a == 0) return cases;
  }
}

const std::vector<std::string>& sweep_summary_fields() {
  static const std::vector<std::string> fields = {
      "vertical_amplitude_m", "pitch_amplitude_rad", "min_y_m", "max_y_m", "max_abs_pitch_rad",
      "contact_switches", "min_normal_force_N", "max_normal_force_N", "max_tension_N",
      "slack_time_s", "final_x_m", "steps", "rhs_evaluations", "wall_time_s", "start_equilibrium"};
  return fields;
}

struct SweepScenario::Impl {
  nlohmann::json root;
  std::string name, base_dir;
  // Every file the cases name, read once: the bytes the manifest's
  // fingerprints are of are the bytes every case runs on.
  InputFiles files;
};

SweepScenario SweepScenario::from_file(const std::string& path) {
  SweepScenario s;
  auto impl = std::make_shared<Impl>();
  impl->root = parse_json_file(path);
  impl->name = path;
  impl->base_dir = std::filesystem::path(path).parent_path().string();
  s.impl_ = std::move(impl);
  return s;
}

SweepScenario SweepScenario::from_text(const std::string& json_text, const std::string& name,
                                       const std::string& base_dir) {
  SweepScenario s;
  auto impl = std::make_shared<Impl>();
  impl->root = parse_json_text(json_text, name);
  impl->name = name;
  impl->base_dir = base_dir;
  s.impl_ = std::move(impl);
  return s;
}

const std::string& SweepScenario::name() const { return impl_->name; }
const std::string& SweepScenario::base_dir() const { return impl_->base_dir; }
std::string SweepScenario::text() const { return impl_->root.dump(); }
std::vector<SweepAxis> SweepScenario::axes() const { return read_sweep_axes(impl_->root, impl_->name); }

namespace {
std::vector<std::string> joined(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<std::string> out = a;
  out.insert(out.end(), b.begin(), b.end());
  return out;
}
}  // namespace

Scenario SweepScenario::load(const std::vector<std::string>& sets, const std::vector<std::string>& overrides,
                             const std::atomic<int>* stop, ScenarioReuse* reuse) const {
  return scenario_from_json(impl_->root, impl_->name, impl_->base_dir, joined(sets, overrides), stop, reuse,
                            &impl_->files);
}

std::string SweepScenario::expanded_text(const std::vector<std::string>& sets,
                                         const std::vector<std::string>& overrides) const {
  nlohmann::json expanded =
      expanded_scenario(impl_->root, impl_->name, impl_->base_dir, joined(sets, overrides), impl_->files);
  expanded.erase("sweep");
  return expanded.dump();
}

std::string SweepScenario::fingerprint(const std::vector<std::string>& sets,
                                       const std::vector<std::string>& overrides) const {
  return fingerprint_hex(std::string(version()) + "\n" + expanded_text(sets, overrides));
}

CaseOutcome run_sweep_case(const SweepScenario& scenario, const std::vector<std::string>& sets, const SweepCase& c,
                           const std::string& keep_runs_dir, const std::atomic<int>* stop_signal, RunReuse* reuse) {
  CaseOutcome out;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    Scenario s = scenario.load(sets, c.overrides, stop_signal, reuse ? &reuse->scenario : nullptr);
    s.solver.stop_signal = stop_signal;
    const RunArtifacts run = run_scenario(s, nullptr, reuse ? &reuse->trajectory : nullptr);
    if (!keep_runs_dir.empty())
      write_run(run, (std::filesystem::path(keep_runs_dir) / ("case_" + std::to_string(c.index))).string());
    out.summary = run.summary;
    out.ok = run.failure.empty();
    out.error = run.failure;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void run_sweep(const SweepScenario& scenario, const std::vector<std::string>& sets,
               const std::vector<SweepCase>& cases, int jobs, const std::string& keep_runs_dir,
               const std::function<void(const SweepCase&, const CaseOutcome&)>& on_done,
               const std::atomic<int>* stop_signal) {
  if (jobs < 1) throw std::invalid_argument("run_sweep: jobs must be >= 1");
  std::atomic<std::size_t> next{0};
  std::mutex report;
  std::exception_ptr reporting_failed;  // on_done threw: stop handing out cases
  auto worker = [&] {
    const SerialTrajectoryBuilds serial;  // the pool already uses the cores
    RunReuse reuse;
    for (std::size_t k = next++; k < cases.size(); k = next++) {
      if (stop_signal && stop_signal->load() != 0) return;
      const CaseOutcome out = run_sweep_case(scenario, sets, cases[k], keep_runs_dir, stop_signal, &reuse);
      const std::lock_guard<std::mutex> lock(report);
      if (reporting_failed) return;
      try {
        on_done(cases[k], out);
      } catch (...) {
        reporting_failed = std::current_exception();
        next = cases.size();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  const int n = std::min<int>(jobs, static_cast<int>(cases.size()));
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (reporting_failed) std::rethrow_exception(reporting_failed);
}

}  // namespace trackride
