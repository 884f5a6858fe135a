// Speed benchmarks (Google Benchmark); figures and commands in
// docs/PERFORMANCE.md. Targets, one core:
//   Fig 4 scenario (4 s simulated): 1000x real time (integration <= 4 ms) at
//   an amplitude within 0.1 % of an rtol 1e-9 run;
//   trajectory of 1 km of measured road at 1 mm spacing: <= 50 ms;
//   both M113 mobility tables on 2 cores: <= 10 s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <random>

#include "trackride/equilibrium.hpp"
#include "trackride/integrator.hpp"
#include "trackride/mobility.hpp"
#include "trackride/run.hpp"
#include "trackride/scenario.hpp"
#include "trackride/sweep.hpp"
#include "trackride/trajectory.hpp"

namespace {

using namespace trackride;

const std::string kSource = TRACKRIDE_SOURCE_DIR;

// Integration alone: trajectory, band calibration and start-up equilibrium
// are built once outside the timed loop, as `wall_time_s` in summary.json.
void integrate_scenario(benchmark::State& state, const std::string& file,
                        std::vector<std::string> overrides) {
  const Scenario s = load_scenario(kSource + "/scenarios/paper/" + file, overrides);
  // (the traditional model starts from the same equilibrium, pressed into the road)
  const std::unique_ptr<Model> model_ptr = make_model(s, make_trajectory(s));
  const Model& model = *model_ptr;
  const InitialState start = static_equilibrium(model, s.start_x_m, s.speed_mps());
  RunStats stats;
  for (auto _ : state) {
    RunResult r = simulate(model, start, s.duration_s, s.output_interval_s, s.solver);
    stats = r.stats;
    benchmark::DoNotOptimize(r.samples.back().y[1]);
  }
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["rhs"] = static_cast<double>(stats.rhs_evaluations);
  state.counters["roots"] = static_cast<double>(stats.root_evaluations);
  state.counters["switches"] = static_cast<double>(stats.contact_switches);
  state.counters["x_real_time"] = benchmark::Counter(
      s.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Fig4Reduced(benchmark::State& state) {
  integrate_scenario(state, "fig4_sine015_60kmh.json", {});
}
BENCHMARK(BM_Fig4Reduced)->Unit(benchmark::kMillisecond);

void BM_Fig4ReducedRtol1e5(benchmark::State& state) {
  integrate_scenario(state, "fig4_sine015_60kmh.json", {"solver.rtol=1e-5", "solver.atol=1e-7"});
}
BENCHMARK(BM_Fig4ReducedRtol1e5)->Unit(benchmark::kMillisecond);

// Every solver.method on Fig 4 at the default tolerances, in one run so
// that the ratios are measured together: range(0) = 0 dopri, 1 adams, 2 bdf,
// 3 erk, 4 ark4, 5 ark5, 6 auto.
void BM_Fig4Method(benchmark::State& state) {
  static const char* kMethods[] = {"dopri", "adams", "bdf", "erk", "ark4", "ark5", "auto"};
  integrate_scenario(state, "fig4_sine015_60kmh.json",
                     {std::string("solver.method=") + kMethods[state.range(0)]});
  state.SetLabel(kMethods[state.range(0)]);
}
BENCHMARK(BM_Fig4Method)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

// Fig 4 as `trackride run` does it, in parts, so that the outputs' cost is
// measured against the integration's in one run: range(0) = 0 run_scenario
// in memory (trajectory, equilibrium, integration with the 1 ms grid and the
// ride meter, the rows kept), 1 the same streaming timeseries.csv and
// writing summary.json (RunWriter, as the CLI). Counters: the trajectory's
// build and simulate()'s own wall time (summary.json's timing), per run.
void BM_Fig4AsTheCliRunsIt(benchmark::State& state) {
  const Scenario s = load_scenario(kSource + "/scenarios/paper/fig4_sine015_60kmh.json", {});
  const std::string dir = (std::filesystem::temp_directory_path() / "trackride_bench_fig4").string();
  double trajectory_s = 0.0, simulate_s = 0.0;
  for (auto _ : state) {
    RunArtifacts run;
    if (state.range(0) == 0) {
      run = run_scenario(s);
    } else {
      RunWriter writer({dir, "", "", "bench"});
      run = run_scenario(s, &writer);
      writer.write(run);
    }
    trajectory_s += run.summary.trajectory_build_s;
    simulate_s += run.summary.stats.wall_time_s;
    benchmark::DoNotOptimize(run.summary.vertical_amplitude_m);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["trajectory_ms"] = 1e3 * trajectory_s / n;
  state.counters["simulate_ms"] = 1e3 * simulate_s / n;
  state.SetLabel(state.range(0) == 0 ? "in memory" : "files");
}
BENCHMARK(BM_Fig4AsTheCliRunsIt)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

// Mobility tables (trackride mobility, docs/RIDE.md s4) on 2 threads:
// range(0) = 0 the quick set (the M113 on 1 in RMS over a 200 m window and
// the 8 in half-round), 1 both full M113 tables (about a minute: one
// iteration). Counter: the simulations the searches took.
void BM_MobilityTable(benchmark::State& state) {
  MobilitySettings settings;
  settings.jobs = 2;
  if (state.range(0) == 0) {
    settings.roughness_rms_in = {1.0};
    settings.obstacle_height_in = {8.0};
    settings.roughness_window_m = 200.0;
  }
  double runs = 0.0;
  for (auto _ : state) {
    const MobilityTables t = mobility_tables(kSource + "/vehicles/m113.json", settings);
    for (const auto* rows : {&t.ride, &t.obstacle})
      for (const MobilityRow& r : *rows) {
        if (!r.ok) state.SkipWithError(r.error.c_str());
        runs += r.runs;
      }
  }
  state.counters["runs"] = runs / static_cast<double>(state.iterations());
  state.SetLabel(state.range(0) == 0 ? "M113 1 in, 8 in" : "M113 both tables");
}
BENCHMARK(BM_MobilityTable)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MobilityTable)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The cost of reduced.wheel_inertia (docs/MODEL.md s7b): range(1) = 0 off
// (the paper's eq 19, on its cubic trajectory), 1 on (the default, on the
// quintic); range(0): Fig 4 or the 0.5 1/m road.
void BM_WheelInertia(benchmark::State& state) {
  const bool on = state.range(1) != 0;
  integrate_scenario(state, state.range(0) == 0 ? "fig4_sine015_60kmh.json" : "table2_sine05_30kmh.json",
                     {std::string("reduced.wheel_inertia=") + (on ? "true" : "false")});
  state.SetLabel(std::string(state.range(0) == 0 ? "fig4" : "omega 0.5") + (on ? ", inertia" : ", J_w = 0"));
}
BENCHMARK(BM_WheelInertia)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond);

void BM_Table2Omega02(benchmark::State& state) {
  integrate_scenario(state, "table2_sine02_30kmh.json", {});
}
BENCHMARK(BM_Table2Omega02)->Unit(benchmark::kMillisecond);

void BM_Pit30(benchmark::State& state) { integrate_scenario(state, "pit_30kmh.json", {}); }
BENCHMARK(BM_Pit30)->Unit(benchmark::kMillisecond);

// Reduced against traditional model at matched accuracy on the Table 2 roads
// (range(0) = 0, 1, 2 for omega = 0.05, 0.2, 0.5 1/m): each at the method and
// tolerance `trackride validate` found to keep its amplitude within 1 % of its
// own rtol 1e-9 answer (results/validation/matched_speed.csv).
struct MatchedSetting {
  const char* file;
  const char *reduced_method, *reduced_rtol, *full_method, *full_rtol;
};
const MatchedSetting kMatched[] = {
    {"table2_sine005_30kmh.json", "ark4", "3e-3", "bdf", "1e-2"},
    {"table2_sine02_30kmh.json", "ark4", "1e-4", "ark4", "3e-3"},
    {"table2_sine05_30kmh.json", "dopri", "1e-3", "auto", "3e-3"},
};

std::vector<std::string> solver_overrides(const char* method, const char* rtol) {
  return {std::string("solver.method=") + method, std::string("solver.rtol=") + rtol,
          std::string("solver.atol=") + std::to_string(std::stod(rtol) / 100.0)};
}

void BM_Table2MatchedReduced(benchmark::State& state) {
  const MatchedSetting& m = kMatched[state.range(0)];
  integrate_scenario(state, m.file, solver_overrides(m.reduced_method, m.reduced_rtol));
}
BENCHMARK(BM_Table2MatchedReduced)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_Table2MatchedFull(benchmark::State& state) {
  const MatchedSetting& m = kMatched[state.range(0)];
  std::vector<std::string> o = solver_overrides(m.full_method, m.full_rtol);
  o.push_back("model=full");
  integrate_scenario(state, m.file, o);
}
BENCHMARK(BM_Table2MatchedFull)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

// One case of the Fig 5 sweep as a sweep's worker runs it (run_sweep_case:
// load, trajectory on one thread, equilibrium, integration, ride metrics,
// the summary; no files): range(0) = the speed in km/h, on the 0.3 1/m road.
void BM_Fig5SweepCase(benchmark::State& state) {
  const SweepScenario sweep = SweepScenario::from_file(kSource + "/scenarios/sweeps/fig5.json");
  const SerialTrajectoryBuilds serial;
  SweepCase c;
  c.overrides = {"speed_kmh=" + std::to_string(state.range(0)), "road.frequency_per_m=0.3"};
  double trajectory_s = 0.0;
  for (auto _ : state) {
    const CaseOutcome out = run_sweep_case(sweep, {}, c, "", nullptr);
    if (!out.ok) state.SkipWithError(out.error.c_str());
    trajectory_s += out.summary.trajectory_build_s;
  }
  state.counters["trajectory_ms"] = 1e3 * trajectory_s / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Fig5SweepCase)->Arg(30)->Arg(60)->Unit(benchmark::kMillisecond);

// One evaluation of the whole pipeline (eq 18 for six wheels, band, tension
// solve, forces), the unit of the integrator's cost; range(0) = 1: the
// traditional model's (contact search for six wheels instead of eq 18).
void BM_ModelEvaluate(benchmark::State& state) {
  std::vector<std::string> o;
  if (state.range(0) == 1) o.push_back("model=full");
  const Scenario s = load_scenario(kSource + "/scenarios/paper/fig4_sine015_60kmh.json", o);
  const std::unique_ptr<Model> model_ptr = make_model(s, make_trajectory(s));
  const Model& model = *model_ptr;
  const InitialState start = static_equilibrium(model, 1.0, s.speed_mps());
  Evaluation ev = model.make_evaluation();
  std::vector<double> y = start.y;
  for (auto _ : state) {
    y[0] += 1e-7;  // a new state each time, as in the integrator
    benchmark::DoNotOptimize(model.evaluate(y.data(), start.modes, ev));
  }
}
BENCHMARK(BM_ModelEvaluate)->Arg(0)->Arg(1);

// 1 km of measured-like road sampled every 5 cm (C1 cubic fit), its
// trajectory tabulated at 1 mm (10^6 nodes).
// ISO 8608 class C: displacement PSD G_d(n) = 256e-6 m^3 (n / 0.1)^-2 for
// spatial frequencies 0.011..10 1/m, as a sum of 400 cosines, random phases.
ProfileRoad iso8608_class_c(ProfileRoad::Interpolation interpolation) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> phase(0.0, 2 * M_PI);
  const int waves = 400;
  const double n_lo = 0.011, n_hi = 10.0;
  std::vector<double> n(waves), amp(waves), ph(waves);
  for (int k = 0; k < waves; ++k) {
    n[k] = n_lo * std::pow(n_hi / n_lo, (k + 0.5) / waves);
    const double dn = n[k] * std::log(n_hi / n_lo) / waves;
    amp[k] = std::sqrt(2.0 * 256e-6 * std::pow(n[k] / 0.1, -2.0) * dn);
    ph[k] = phase(rng);
  }
  std::vector<double> x, y;
  for (int i = 0; i <= 20000; ++i) {
    double h = 0.0;
    for (int k = 0; k < waves; ++k) h += amp[k] * std::cos(2 * M_PI * n[k] * 0.05 * i + ph[k]);
    x.push_back(0.05 * i);
    y.push_back(h);
  }
  return ProfileRoad(x, y, interpolation);
}

// A stress case: heights with a 5 cm standard deviation that decorrelate
// within a few samples, so nearly every 5 cm bump is sharper than the wheel.
ProfileRoad rough_random(ProfileRoad::Interpolation interpolation) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> x, y;
  double h = 0.0;
  for (int k = 0; k <= 20000; ++k) {
    h = 0.98 * h + noise(rng);
    x.push_back(0.05 * k);
    y.push_back(h);
  }
  return ProfileRoad(x, y, interpolation);
}

// range(0): 1 = every core (the default), 0 = one thread (as in a sweep's
// worker); range(1): 0 the cubic fit (the paper's model's), 1 the quintic
// (the wheel inertia's, the default), 2 the quintic on the profile's C2
// spline (as a generated random road is held).
void trajectory_1km(benchmark::State& state, ProfileRoad (*make)(ProfileRoad::Interpolation)) {
  std::optional<SerialTrajectoryBuilds> serial;
  if (state.range(0) == 0) serial.emplace();
  const ProfileRoad road =
      make(state.range(1) == 2 ? ProfileRoad::Interpolation::kSpline : ProfileRoad::Interpolation::kCubic);
  const TrajectoryFit fit = state.range(1) == 0 ? TrajectoryFit::kCubic : TrajectoryFit::kQuintic;
  for (auto _ : state) {
    Trajectory t = Trajectory::build(road, 0.3, 0.0, 1000.0, 0.001, nullptr, fit);
    benchmark::DoNotOptimize(t.node_y_m(t.size() / 2));
  }
  state.SetLabel(std::string(state.range(0) ? "every core, " : "one thread, ") +
                 (state.range(1) == 0 ? "cubic" : state.range(1) == 1 ? "quintic" : "quintic on the spline"));
}
void BM_Trajectory1kmAt1mm_Iso8608C(benchmark::State& state) { trajectory_1km(state, iso8608_class_c); }
BENCHMARK(BM_Trajectory1kmAt1mm_Iso8608C)->ArgsProduct({{1, 0}, {0, 1, 2}})->Unit(benchmark::kMillisecond);
void BM_Trajectory1kmAt1mm_RoughRandom(benchmark::State& state) { trajectory_1km(state, rough_random); }
BENCHMARK(BM_Trajectory1kmAt1mm_RoughRandom)->ArgsProduct({{1, 0}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
