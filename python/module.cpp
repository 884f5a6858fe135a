// trackride._trackride: the library seen from Python (pybind11). The public
// API, its docstrings and its argument checks are in trackride/__init__.py;
// this file only converts. Every call that simulates releases the GIL, and in
// the main thread answers Ctrl-C (SIGINT) by stopping the run at its next
// output instant, as the CLI does.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "progress.hpp"
#include "trackride/errors.hpp"
#include "trackride/integrator.hpp"
#include "trackride/json_input.hpp"
#include "trackride/mobility_store.hpp"
#include "trackride/ride.hpp"
#include "trackride/run.hpp"
#include "trackride/summary_json.hpp"
#include "trackride/sweep.hpp"
#include "trackride/sweep_store.hpp"
#include "trackride/sweep_table.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/version.hpp"

namespace py = pybind11;
using trackride::SweepScenario;

namespace {

unsigned long g_main_thread = 0;  // Python's main thread, which alone runs signal handlers

// Runs fn() with the GIL released. In the main thread it runs on a helper
// thread while this one waits, checking Python's signal handlers every
// 50 ms: a KeyboardInterrupt sets `stop` (the run ends at its next output
// instant), is waited out, and is raised.
template <class F>
auto without_gil(std::atomic<int>& stop, F fn) -> decltype(fn()) {
  using R = decltype(fn());
  if (PyThread_get_thread_ident() != g_main_thread) {
    py::gil_scoped_release release;
    return fn();
  }
  std::optional<R> result;
  std::exception_ptr error;
  std::mutex m;
  std::condition_variable cv;
  bool finished = false, interrupted = false;
  std::thread helper([&] {
    try {
      result.emplace(fn());
    } catch (...) {
      error = std::current_exception();
    }
    const std::lock_guard<std::mutex> lock(m);
    finished = true;
    cv.notify_one();
  });
  for (;;) {
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(m);
      if (cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return finished; })) break;
    }
    if (!interrupted && PyErr_CheckSignals() != 0) {
      interrupted = true;  // the exception stays set until we return
      stop.store(SIGINT);
    }
  }
  helper.join();
  if (interrupted) throw py::error_already_set();
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

SweepScenario scenario_source(const std::string& path_or_text, bool is_path, const std::string& name,
                              const std::string& base_dir) {
  return is_path ? SweepScenario::from_file(path_or_text) : SweepScenario::from_text(path_or_text, name, base_dir);
}

// Columns of a rows x columns table as one Fortran-ordered array, so that
// each column is a contiguous float64 view.
py::array_t<double, py::array::f_style> column_table(const std::vector<std::vector<double>>& rows, std::size_t columns) {
  py::array_t<double, py::array::f_style> a({rows.size(), columns});
  auto v = a.mutable_unchecked<2>();
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < columns; ++c) v(r, c) = rows[r][c];
  return a;
}

struct RunOut {
  trackride::RunArtifacts run;
  std::string summary;
};

py::dict run(const std::string& source, bool is_path, const std::string& name, const std::string& base_dir,
             const std::vector<std::string>& overrides) {
  std::atomic<int> stop{0};
  const SweepScenario scenario = scenario_source(source, is_path, name, base_dir);
  RunOut out = without_gil(stop, [&] {
    trackride::Scenario s = scenario.load({}, overrides);
    s.solver.stop_signal = &stop;
    RunOut o{trackride::run_scenario(s), ""};
    o.summary = trackride::summary_json_text(o.run.summary);
    return o;
  });
  py::dict d;
  d["summary"] = out.summary;
  d["columns"] = out.run.columns;
  d["data"] = column_table(out.run.rows, out.run.columns.size());
  d["failure"] = out.run.failure;
  d["failure_t_s"] = out.run.failure_t_s;
  return d;
}

trackride::ListingRequest listing(double step_m, std::optional<double> from_m, std::optional<double> to_m) {
  trackride::ListingRequest r;
  r.from_m = from_m;
  r.to_m = to_m;
  r.step_m = step_m;
  r.source = "arguments";
  r.from_key = "from_m";
  r.to_key = "to_m";
  r.step_key = "step_m";
  return r;
}

py::array_t<double> as_array(const std::vector<double>& v) { return py::array_t<double>(v.size(), v.data()); }

py::dict road(const std::string& source, bool is_path, const std::string& name, const std::string& base_dir,
              const std::vector<std::string>& overrides, double step_m, std::optional<double> from_m,
              std::optional<double> to_m) {
  std::atomic<int> stop{0};
  std::vector<double> x, y;
  without_gil(stop, [&] {
    const trackride::Scenario s = scenario_source(source, is_path, name, base_dir).load({}, overrides);
    const trackride::ListingGrid g = trackride::listing_grid(s, listing(step_m, from_m, to_m), 1e8);
    x.reserve(g.count);
    y.reserve(g.count);
    return trackride::sample_road(*s.road, g, [&](double xk, double yk) {
      x.push_back(xk);
      y.push_back(yk);
    }, &stop);
  });
  py::dict d;
  d["x_m"] = as_array(x);
  d["y_m"] = as_array(y);
  return d;
}

py::dict trajectory(const std::string& source, bool is_path, const std::string& name, const std::string& base_dir,
                    const std::vector<std::string>& overrides, double step_m, std::optional<double> from_m,
                    std::optional<double> to_m) {
  std::atomic<int> stop{0};
  std::vector<double> x, y, angle, slope, curvature;
  double radius = 0;
  std::string fit;
  without_gil(stop, [&] {
    const trackride::Scenario s = scenario_source(source, is_path, name, base_dir).load({}, overrides);
    const trackride::ListingRequest request = listing(step_m, from_m, to_m);
    const trackride::ListingGrid g = trackride::listing_grid(s, request, 1e8);
    radius = s.vehicle.wheel_radius_m;
    fit = trackride::trajectory_fit_name(s.trajectory_fit());
    try {
      trackride::Trajectory t = trackride::listing_trajectory(s, request, g, &stop);
      trackride::for_each_trajectory_node(t, [&](const trackride::TrajectoryNode& n) {
        x.push_back(n.x_m);
        y.push_back(n.y_m);
        angle.push_back(trackride::normal_angle_rad(n.slope));
        slope.push_back(n.slope);
        curvature.push_back(n.curvature_per_m);
      }, &stop);
    } catch (const trackride::Interrupted&) {
      return false;  // the KeyboardInterrupt is raised by without_gil
    }
    return true;
  });
  py::dict d;
  d["x_m"] = as_array(x);
  d["y_m"] = as_array(y);
  d["normal_angle_rad"] = as_array(angle);
  d["slope"] = as_array(slope);
  d["curvature_per_m"] = as_array(curvature);
  d["wheel_radius_m"] = radius;
  d["fit"] = fit;
  return d;
}

std::vector<double> as_vector(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 1) throw trackride::InputError("arguments", "", "signals must be one-dimensional arrays");
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::string ride_metrics(const py::array_t<double, py::array::c_style | py::array::forcecast>& t_in,
                         const py::array_t<double, py::array::c_style | py::array::forcecast>& az_in,
                         const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>& ax_in,
                         double settle_s) {
  const std::vector<double> t = as_vector(t_in), az = as_vector(az_in),
                            ax = ax_in ? as_vector(*ax_in) : std::vector<double>();
  if (az.size() != t.size()) throw trackride::InputError("arguments", "az_mps2", "must have as many samples as t_s");
  if (ax_in && ax.size() != t.size())
    throw trackride::InputError("arguments", "ax_mps2", "must have as many samples as t_s");
  for (const auto* v : {&az, &ax})
    for (std::size_t k = 0; k < v->size(); ++k)
      if (!std::isfinite((*v)[k]))
        throw trackride::InputError("arguments", (v == &az ? "az_mps2[" : "ax_mps2[") + std::to_string(k) + "]",
                                    "is not a finite number");
  if (const auto p = trackride::ride_signal_problem(t))
    throw trackride::InputError("arguments", p->sample == trackride::RideSignalProblem::kWholeSignal
                                                 ? "t_s" : "t_s[" + std::to_string(p->sample) + "]", p->problem);
  if (!(settle_s >= 0.0) || !std::isfinite(settle_s))
    throw trackride::InputError("arguments", "settle_s", "must be a number >= 0");
  trackride::RideMetrics metrics;
  try {
    metrics = trackride::ride_metrics(t, az, ax, settle_s);
  } catch (const std::invalid_argument& e) {
    throw trackride::InputError("arguments", "settle_s", e.what());
  }
  nlohmann::json j = trackride::ride_metrics_to_json(metrics);
  if (!ax_in) j.erase("longitudinal");
  return j.dump();
}

// A sweep's cases as (index, values, overrides, fingerprint) tuples.
py::list case_tuples(const trackride::SweepPlan& plan, const std::vector<trackride::SweepCase>& cases) {
  py::list out;
  for (const trackride::SweepCase& c : cases)
    out.append(py::make_tuple(c.index, c.values, c.overrides, plan.fingerprints[static_cast<std::size_t>(c.index)]));
  return out;
}

py::tuple plan(const std::string& source, bool is_path, const std::string& name, const std::string& base_dir,
               const std::vector<std::string>& sets) {
  const trackride::SweepPlan p = trackride::plan_sweep(scenario_source(source, is_path, name, base_dir), sets);
  return py::make_tuple(p.header(), p.scenario.text(), case_tuples(p, p.cases));
}

// A sweep's rows (sweep_table_row's text) run on this machine's threads.
std::pair<std::string, std::vector<std::string>> sweep(const std::string& source, bool is_path, const std::string& name,
                               const std::string& base_dir, const std::vector<std::string>& sets, int jobs,
                               bool progress) {
  std::atomic<int> stop{0};
  const SweepScenario scenario = scenario_source(source, is_path, name, base_dir);
  return without_gil(stop, [&] {
    const trackride::SweepPlan plan = trackride::plan_sweep(scenario, sets);
    std::vector<std::string> rows(plan.cases.size());
    std::optional<Progress> bar;
    if (progress) bar.emplace(plan.cases.size(), 0, "cases");
    trackride::run_sweep(scenario, sets, plan.cases, jobs, "",
                         [&](const trackride::SweepCase& c, const trackride::CaseOutcome& out) {
                           rows[static_cast<std::size_t>(c.index)] =
                               trackride::sweep_table_row(c, out, plan.fingerprints[static_cast<std::size_t>(c.index)]);
                           if (bar) bar->update(out.ok, "case " + std::to_string(c.index), out.ok ? "ok" : out.error);
                         },
                         &stop);
    return std::make_pair(plan.header(), rows);
  });
}

// One case of a sweep, as a Dask worker runs it: the row, after checking that
// this worker computes what the client planned (same version, same files).
std::string sweep_case_row(const std::string& text, const std::string& name, const std::string& base_dir,
                           const std::vector<std::string>& sets, int index, const std::vector<std::string>& values,
                           const std::vector<std::string>& overrides, const std::string& fingerprint) {
  std::atomic<int> stop{0};
  return without_gil(stop, [&] {
    const SweepScenario scenario = SweepScenario::from_text(text, name, base_dir);
    const trackride::SweepCase c{index, values, overrides};
    if (const std::string here = scenario.fingerprint(sets, overrides); here != fingerprint)
      throw std::runtime_error("case " + std::to_string(index) + " computes something else here than where the sweep "
                               "was planned (fingerprint " + here + ", planned " + fingerprint +
                               "): another trackride version, or files that differ on this machine");
    return trackride::sweep_table_row(c, trackride::run_sweep_case(scenario, sets, c, "", &stop), fingerprint);
  });
}

// A sweep directory and the plan it holds to (SweepDirectory keeps a
// reference to its plan).
struct Store {
  trackride::SweepPlan plan;
  std::unique_ptr<trackride::SweepDirectory> dir;
};

// A mobility study planned from Python: each vehicle (name, path or JSON
// text, is_path) and the settings as trackride.mobility's keywords give them.
trackride::MobilityStudy mobility_study(const std::vector<std::tuple<std::string, std::string, bool>>& vehicles,
                                        const std::vector<double>& roughness_in, const std::vector<double>& obstacles_in,
                                        const std::vector<std::pair<std::string, double>>& courses,
                                        const std::string& spectrum, double window_m, double top_speed_kmh,
                                        const std::string& point, const std::string& shard) {
  trackride::MobilitySettings s;
  s.roughness_rms_in = roughness_in;
  s.obstacle_height_in = obstacles_in;
  for (const auto& [file, rating] : courses) s.measured_courses.push_back({file, rating});
  s.roughness_spectrum = spectrum;
  s.roughness_window_m = window_m;
  s.top_speed_kmh = top_speed_kmh;
  s.ride_point = point;
  std::vector<trackride::MobilityVehicleSource> sources;
  for (const auto& [name, source, is_path] : vehicles)
    sources.push_back({name, is_path ? source : "<vehicle dict>",
                       is_path ? trackride::parse_json_file(source) : trackride::parse_json_text(source, "<vehicle dict>")});
  return trackride::plan_mobility(sources, s, shard.empty() ? trackride::SweepShard{} : trackride::parse_sweep_shard(shard));
}

py::dict mobility_row_dict(const std::string& vehicle, const trackride::MobilityCourse& c, const trackride::MobilityRow& r) {
  py::dict d;
  d["vehicle"] = vehicle;
  d["table"] = trackride::mobility_table_name(c.table);
  d["course"] = trackride::mobility_course_stem(c);
  d["level_in"] = r.level;
  d["ok"] = r.ok;
  d["limited"] = r.limited;
  d["at_lowest"] = r.at_lowest;
  d["speed_kmh"] = r.speed_kmh;
  d["metric"] = r.metric;
  d["unit"] = trackride::mobility_metric_unit(c.table);
  d["runs"] = r.runs;
  d["error"] = r.error;
  d["profile_rms_in"] = r.profile_rms_in;
  d["scenario"] = r.scenario_json;
  return d;
}

// Every row of a study on this machine's threads, vehicle after vehicle.
py::list mobility_run(const trackride::MobilityStudy& study, int jobs, bool progress) {
  std::atomic<int> stop{0};
  std::vector<std::tuple<std::size_t, trackride::MobilityCourse, trackride::MobilityRow>> rows;
  without_gil(stop, [&] {
    trackride::MobilitySettings s = study.settings;
    s.jobs = jobs;
    s.stop = &stop;
    std::optional<Progress> bar;
    if (progress) bar.emplace(study.names.size() * study.courses.size(), 0, "courses");
    const std::vector<trackride::MobilityTables> t = trackride::fleet_mobility_tables(
        study.vehicles, s, [&](const trackride::MobilityRow& r, const trackride::FleetTask& task) {
          if (bar) {
            const auto [what, how] = trackride::mobility_progress_text(study, task, r);
            bar->update(r.ok, what, how);
          }
        });
    for (const trackride::FleetTask& task : study.tasks())
      rows.emplace_back(task.vehicle, task.course, t[task.vehicle].row(task.course));
    return true;
  });
  py::list out;
  for (const auto& [v, c, r] : rows) out.append(mobility_row_dict(study.names[v], c, r));
  return out;
}

// One row's work as a cluster task: everything it drives (the vehicle, the
// settings, the course and a measured course's profile as read), so that a
// worker reads no file and computes what a thread of mobility_run would.
std::string mobility_task_text(const trackride::MobilityStudy& study, std::size_t vehicle, std::size_t slot) {
  const trackride::MobilitySettings& s = study.settings;
  const trackride::MobilityCourse& c = study.courses.at(slot);
  const trackride::MobilityInputs& in = study.vehicles.at(vehicle);
  nlohmann::json j = {{"trackride_version", trackride::version()}, {"name", study.names[vehicle]},
                      {"where", study.wheres[vehicle]}, {"vehicle", nlohmann::json::parse(in.vehicle_json)},
                      {"low", s.low_speed_kmh}, {"top", s.top_speed_kmh}, {"step", s.bracket_step_kmh},
                      {"tolerance", s.tolerance_kmh}, {"power", s.power_limit_W}, {"peak", s.peak_limit_g},
                      {"window", s.roughness_window_m}, {"spectrum", s.roughness_spectrum}, {"point", s.ride_point},
                      {"table", static_cast<int>(c.table)}, {"level", c.level}, {"course", c.name}};
  if (c.table == trackride::MobilityTable::kMeasured) {
    const trackride::MeasuredProfile& p = in.measured.at(c.index);
    j["profile"] = {{"x_m", p.x_m}, {"y_m", p.y_m}, {"rms_in", p.rms_in}, {"file", s.measured_courses[c.index].file}};
  }
  return j.dump();
}

py::dict mobility_task_row(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  if (j.at("trackride_version").get<std::string>() != trackride::version())
    throw std::runtime_error("this worker runs trackride " + std::string(trackride::version()) + ", the study was planned "
                             "with " + j.at("trackride_version").get<std::string>());
  trackride::MobilitySettings s;
  s.low_speed_kmh = j.at("low");
  s.top_speed_kmh = j.at("top");
  s.bracket_step_kmh = j.at("step");
  s.tolerance_kmh = j.at("tolerance");
  s.power_limit_W = j.at("power");
  s.peak_limit_g = j.at("peak");
  s.roughness_window_m = j.at("window");
  s.roughness_spectrum = j.at("spectrum");
  s.ride_point = j.at("point");
  // The study of this one course: its row is the same whatever else the
  // study drives.
  trackride::MobilityCourse c{static_cast<trackride::MobilityTable>(j.at("table").get<int>()), j.at("level"),
                              j.at("course"), 0};
  std::vector<trackride::MeasuredProfile> measured;
  if (c.table == trackride::MobilityTable::kRoughness) s.roughness_rms_in = {c.level};
  if (c.table == trackride::MobilityTable::kObstacle) s.obstacle_height_in = {c.level};
  if (c.table == trackride::MobilityTable::kMeasured) {
    const nlohmann::json& p = j.at("profile");
    s.measured_courses = {{p.at("file"), c.level}};
    measured.push_back({p.at("x_m"), p.at("y_m"), p.at("rms_in")});
  }
  std::atomic<int> stop{0};
  const std::string name = j.at("name");
  trackride::MobilityRow row = without_gil(stop, [&] {
    s.stop = &stop;
    const trackride::MobilityInputs in = trackride::mobility_inputs(j.at("vehicle"), j.at("where"), s, measured);
    return trackride::mobility_row(in, s, c);
  });
  return mobility_row_dict(name, c, row);
}

// A study's directory as python3 -m trackride mobility writes it (the CLI's,
// trackride/mobility_store.hpp): the rows kept from before, each row the
// cluster returns, and the tables at the end.
struct MobilityStore {
  const trackride::MobilityStudy& study;
  trackride::MobilityDirectory dir;

  MobilityStore(const trackride::MobilityStudy& s, const std::string& out_dir, bool resume)
      : study(s), dir(s, out_dir, resume) {}
  // (vehicle, slot) of the shard's tasks without a row.
  std::vector<std::pair<std::size_t, std::size_t>> todo() const {
    std::vector<std::pair<std::size_t, std::size_t>> out;
    trackride::MobilityRow kept;
    for (const trackride::FleetTask& t : study.tasks())
      if (!dir.finished(t, kept)) out.emplace_back(t.vehicle, t.slot);
    return out;
  }
  // A row as mobility_task_row gave it (its scenario still JSON text).
  void record(std::size_t vehicle, std::size_t slot, const py::dict& d) {
    const trackride::FleetTask t{vehicle, study.courses.at(slot), slot};
    trackride::MobilityRow r;
    r.level = d["level_in"].cast<double>();
    r.ok = d["ok"].cast<bool>();
    r.limited = d["limited"].cast<bool>();
    r.at_lowest = d["at_lowest"].cast<bool>();
    r.speed_kmh = d["speed_kmh"].cast<double>();
    r.metric = d["metric"].cast<double>();
    r.runs = d["runs"].cast<int>();
    r.error = d["error"].cast<std::string>();
    r.scenario_json = d["scenario"].cast<std::string>();
    r.profile_rms_in = d["profile_rms_in"].cast<double>();
    r.course = t.course.name;
    dir.record(t, r);
  }
  // The files written, and how many of the shard's rows failed.
  std::pair<std::vector<std::string>, std::size_t> finish() { return {dir.finish(), dir.failed()}; }
};

}  // namespace

PYBIND11_MODULE(_trackride, m) {
  m.doc() = "trackride's compiled core; use the trackride package's functions";
  g_main_thread = PyThread_get_thread_ident();
  py::register_exception<trackride::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<trackride::SolverError>(m, "SolverError", PyExc_RuntimeError);
  m.def("version", [] { return std::string(trackride::version()); });
  m.def("run", &run);
  m.def("road", &road);
  m.def("trajectory", &trajectory);
  m.def("ride_metrics", &ride_metrics);
  m.def("sweep", &sweep);
  m.def("plan", &plan);
  m.def("sweep_case_row", &sweep_case_row);
  m.def("sweep_table_fields", &trackride::sweep_table_fields);
  py::class_<trackride::MobilityStudy>(m, "MobilityStudy")
      .def(py::init(&mobility_study))
      .def_property_readonly("names", [](const trackride::MobilityStudy& s) { return s.names; })
      .def_property_readonly("courses", [](const trackride::MobilityStudy& s) { return s.courses.size(); })
      .def("run", &mobility_run)
      .def("task_text", &mobility_task_text);
  py::class_<MobilityStore>(m, "MobilityStore")
      .def(py::init<const trackride::MobilityStudy&, const std::string&, bool>(), py::keep_alive<1, 2>())
      .def_property_readonly("done", [](const MobilityStore& s) { return s.dir.done(); })
      .def_property_readonly("total", [](const MobilityStore& s) { return s.dir.total(); })
      .def("todo", &MobilityStore::todo)
      .def("record", &MobilityStore::record)
      .def("finish", &MobilityStore::finish);
  m.def("mobility_task_row", &mobility_task_row);
  m.def("mobility_name", &trackride::measured_course_name);
  py::class_<Store>(m, "SweepStore")
      .def(py::init([](const std::string& source, bool is_path, const std::string& name, const std::string& base_dir,
                       const std::vector<std::string>& sets, const std::string& out_dir, bool resume,
                       const std::string& shard) {
             auto s = std::make_unique<Store>(Store{
                 trackride::plan_sweep(scenario_source(source, is_path, name, base_dir), sets,
                                       shard.empty() ? trackride::SweepShard{} : trackride::parse_sweep_shard(shard)),
                 nullptr});
             s->dir = std::make_unique<trackride::SweepDirectory>(s->plan, out_dir, resume);
             return s;
           }))
      .def_property_readonly("header", [](const Store& s) { return s.plan.header(); })
      .def_property_readonly("scenario_text", [](const Store& s) { return s.plan.scenario.text(); })
      .def_property_readonly("total", [](const Store& s) { return s.dir->total(); })
      .def_property_readonly("done", [](const Store& s) { return s.dir->done(); })
      .def_property_readonly("table_path", [](const Store& s) { return s.dir->table_path(); })
      .def_property_readonly("partial_path", [](const Store& s) { return s.dir->partial_path(); })
      .def("todo", [](const Store& s) { return case_tuples(s.plan, s.dir->todo()); })
      .def("record", [](Store& s, int index, const std::string& row) { s.dir->record(index, row); })
      .def("finish", [](Store& s) { return s.dir->finish(); });
}
