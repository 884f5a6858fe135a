#include "trackride/integrator.hpp"

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <memory>

#include "trackride/dopri.hpp"
#include "trackride/imex.hpp"
#include "trackride/stepper.hpp"
#include "trackride/switching.hpp"

namespace trackride {
namespace {

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.6f s", t);
  return buf;
}

std::string format_seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

const ArkTableau& ark_tableau(SolverMethod m) {
  return m == SolverMethod::kArk5 ? ark548_tableau() : ark437_tableau();  // auto hands over to ark4
}

// Accepted steps an ark4/ark5 Jacobian is kept (renewed sooner after an error
// test fails on it): on Fig 4, 1, 5 and 10 within 10 % in evaluations, 10 the
// fewest (docs/PERFORMANCE.md).
constexpr int kJacobianAge = 10;

// "auto" (MODEL.md s13): dopri hands the run to ark4 after kHandoverSteps
// accepted steps in a row held near its stability boundary (h |lambda| >
// kStiffAt, the slip mode), and ark4 hands it back after as many whose next
// step is shorter than kArkCost times the step dopri's stability would
// allow, min(3.3 / rho(J_cc), max_step_s): an ark4 step costs about 1.5
// dopri steps (8 evaluations, a Jacobian's 3 every 10 steps and the solves,
// against 6).
constexpr double kStiffAt = 2.5;
constexpr double kArkCost = 1.5;
constexpr int kHandoverSteps = 10;

// trackride's own steppers (dopri.hpp, imex.hpp) behind the same driver
// loop: the switching functions come from each step's last evaluation, roots
// are located on the continuous extension, and a restart keeps the step size.
class OwnStepper final : public Stepper, private RungeKuttaStepper::System {
 public:
  OwnStepper(double* y, int n, const SolverOptions& o, double duration_s, int roots, Callbacks& cb)
      : n_(n), duration_s_(duration_s), rate_scale_(o.airborne_rate_tolerance_scale), dopri_cap_s_(o.max_step_s),
        cb_(cb), fired_(roots, 0), crossed_stops_(roots, 0), scale_(n_, 1.0) {
    RungeKuttaStepper::Options ro{o.rtol, o.atol, o.max_step_s, o.max_steps, 1e-9};
    System& system = *this;
    if (o.method == SolverMethod::kDopri || o.method == SolverMethod::kAuto)
      dopri_ = std::make_unique<Dopri5>(n_, roots, ro, system);
    if (o.method != SolverMethod::kDopri) {
      // max_step_s bounds how far apart the switching functions are read:
      // dopri reads them at its steps' ends, the pairs at every stage too.
      ro.max_step_s = longest_step_s(o);
      imex_ = std::make_unique<ImexArk>(n_, roots, ro, system, ark_tableau(o.method));
    }
    rk_ = dopri_ ? static_cast<RungeKuttaStepper*>(dopri_.get()) : imex_.get();
    reinit(0.0, y);
  }
  Outcome advance(double t_out, double* y, double& t) override {
    const bool root = rk_->advance(t_out, duration_s_, y, t, fired_.data()) == RungeKuttaStepper::Outcome::kRoot;
    if (root) root_t_ = t;
    if (!root && dopri_ && imex_ && rk_->steps() != seen_steps_) choose(t, y);
    return root ? kRoot : kReached;
  }
  void root_info(int* flags) override { std::copy(fired_.begin(), fired_.end(), flags); }
  void reinit(double t, double* y) override {
    restart(*rk_, t, y);
    if (t == root_t_) {
      // An arm stop's switching functions mean the same after the root (it
      // switches no mode): the one that fired is not to fire again here.
      // A contact root's wheel has new ones.
      const std::size_t contact_roots = cb_.model->contact_root_count();
      for (std::size_t r = 0; r < fired_.size(); ++r) crossed_stops_[r] = r >= contact_roots && fired_[r];
      rk_->mark_crossed(crossed_stops_.data());
    }
    base_ = totals();
  }
  Counters counters() override {
    const Counters now = totals();
    return {now.steps - base_.steps, now.error_test_failures - base_.error_test_failures, 0};
  }
  long root_location_evaluations() override {
    return (dopri_ ? dopri_->root_iterations() : 0) + (imex_ ? imex_->root_iterations() : 0);
  }
  long method_handovers() override { return handovers_; }

 private:
  bool rhs(const double* y, double* ydot) override {
    ++cb_.rhs_calls;
    if (!cb_.model->evaluate(y, cb_.modes, cb_.ev)) return false;
    cb_.last_slack = cb_.ev.slack;
    cb_.last_friction_held = cb_.ev.friction_held;
    cb_.last_hull_contact = cb_.ev.hull_penetration_m > 0.0;
    cb_.model->derivatives(y, cb_.modes, cb_.ev, ydot);
    return true;
  }
  void roots(double* g) override { cb_.model->roots(cb_.modes, cb_.ev, g); }

  void restart(RungeKuttaStepper& stepper, double t, double* y) {
    for (int i = 0; i < cb_.model->wheel_count(); ++i)
      scale_[kChassisStates + 2 * i + 1] = cb_.modes[i] == WheelMode::kAirborne ? rate_scale_ : 1.0;
    if (&stepper == imex_.get()) {
      // The slip velocities' states (MODEL.md s13): the chassis velocities,
      // and the rates of arms a penalty contact presses on the road.
      ImexArk::Linearisation lin{{3, 4, 5}, kJacobianAge};
      for (int i = 0; i < cb_.model->wheel_count(); ++i)
        if (cb_.modes[i] == WheelMode::kPenalty) lin.columns.push_back(kChassisStates + 2 * i + 1);
      imex_->set_linearisation(std::move(lin));
    }
    stepper.restart(t, y, scale_);
    seen_steps_ = stepper.steps();
    streak_ = 0;
  }
  Counters totals() const {
    Counters c;
    for (const RungeKuttaStepper* s : {static_cast<const RungeKuttaStepper*>(dopri_.get()),
                                       static_cast<const RungeKuttaStepper*>(imex_.get())})
      if (s) c += Counters{s->steps(), s->rejected_steps(), 0};
    return c;
  }
  // After a step of "auto", at the output time t it reached (y, from the
  // step's extension): whether the other method would be cheaper, and if
  // so for kHandoverSteps steps in a row, the handover, a restart at (t, y).
  void choose(double t, double* y) {
    seen_steps_ = rk_->steps();
    const bool on_dopri = rk_ == dopri_.get();
    bool other_cheaper = false;
    double dopri_stable_s = dopri_cap_s_;  // on ark4: the step dopri's stability allows at its latest Jacobian
    if (on_dopri) {
      other_cheaper = dopri_->stiffness() > kStiffAt;
    } else {
      const double rate = imex_->stiff_rate_per_s();
      if (rate > 0.0) dopri_stable_s = std::min(Dopri5::kStabilityBoundary / rate, dopri_cap_s_);
      other_cheaper = imex_->next_step_s() < kArkCost * dopri_stable_s;
    }
    streak_ = other_cheaper ? streak_ + 1 : 0;
    if (streak_ < kHandoverSteps) return;
    RungeKuttaStepper& next = on_dopri ? static_cast<RungeKuttaStepper&>(*imex_) : *dopri_;
    next.set_step_size(on_dopri ? rk_->next_step_s() : std::min(rk_->next_step_s(), dopri_stable_s));
    restart(next, t, y);
    rk_ = &next;
    ++handovers_;
  }

  int n_;
  double duration_s_, rate_scale_, dopri_cap_s_;
  Callbacks& cb_;
  std::vector<int> fired_, crossed_stops_;  // the last root's flags; those of its stops
  std::vector<double> scale_;
  std::unique_ptr<Dopri5> dopri_;
  std::unique_ptr<ImexArk> imex_;
  RungeKuttaStepper* rk_ = nullptr;  // the one stepping: dopri_ or imex_
  Counters base_;
  long seen_steps_ = 0, handovers_ = 0;
  double root_t_ = -1.0;  // the latest root's time
  int streak_ = 0;
};

const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

void trace_roots(double t, const std::vector<int>& flags, std::size_t contact_roots) {
  std::fprintf(stderr, "root at t = %.9f s:", t);
  for (std::size_t k = 0; k < flags.size(); ++k)
    if (flags[k] && k < contact_roots)
      std::fprintf(stderr, " wheel %zu slot %zu", k / kRootsPerWheel + 1, k % kRootsPerWheel);
    else if (flags[k])
      std::fprintf(stderr, " stop root %zu", k - contact_roots);
  std::fputc('\n', stderr);
}

}  // namespace

const char* solver_method_name(SolverMethod method) {
  switch (method) {
    case SolverMethod::kAuto: return "auto";
    case SolverMethod::kDopri: return "dopri";
    case SolverMethod::kArk4: return "ark4";
    case SolverMethod::kArk5: return "ark5";
    case SolverMethod::kAdams: return "adams";
    case SolverMethod::kBdf: return "bdf";
    case SolverMethod::kErk: return "erk";
  }
  return "?";
}

std::optional<SolverMethod> solver_method_named(const std::string& name) {
  for (SolverMethod m : {SolverMethod::kAuto, SolverMethod::kDopri, SolverMethod::kArk4, SolverMethod::kArk5,
                         SolverMethod::kAdams, SolverMethod::kBdf, SolverMethod::kErk})
    if (name == solver_method_name(m)) return m;
  return std::nullopt;
}

bool own_stepper(SolverMethod m) {
  return m == SolverMethod::kAuto || m == SolverMethod::kDopri || m == SolverMethod::kArk4 || m == SolverMethod::kArk5;
}

double longest_step_s(const SolverOptions& options) {
  const SolverMethod m = options.method;
  const bool ark = m == SolverMethod::kAuto || m == SolverMethod::kArk4 || m == SolverMethod::kArk5;
  return ark ? options.max_step_s / ark_tableau(m).largest_node_gap() : options.max_step_s;
}

SolverError::SolverError(double t_s, const std::string& why, std::shared_ptr<const RunResult> partial)
    : std::runtime_error("solver failed at " + format_time(t_s) + ": " + why), t_s_(t_s), why_(why),
      partial_(std::move(partial)) {}

void ChassisExtremes::add(double t_s, double y_m, double pitch_rad) {
  if (!any) {
    min_y_m = max_y_m = y_m;
    any = true;
  }
  min_y_m = std::min(min_y_m, y_m);
  max_y_m = std::max(max_y_m, y_m);
  max_abs_pitch_rad = std::max(max_abs_pitch_rad, std::abs(pitch_rad));
  if (t_s < window_start_s - 1e-12) return;
  if (!window_any) {
    window_min_y_m = window_max_y_m = y_m;
    window_min_pitch_rad = window_max_pitch_rad = pitch_rad;
    window_any = true;
  }
  window_min_y_m = std::min(window_min_y_m, y_m);
  window_max_y_m = std::max(window_max_y_m, y_m);
  window_min_pitch_rad = std::min(window_min_pitch_rad, pitch_rad);
  window_max_pitch_rad = std::max(window_max_pitch_rad, pitch_rad);
}

RunResult simulate(const Model& model, const InitialState& start, double duration_s,
                   double output_interval_s, const SolverOptions& options, double extremes_after_s,
                   const RunHooks& hooks) {
  const int n_state = model.state_size();
  Callbacks cb{.model = &model, .modes = start.modes, .ev = model.make_evaluation(),
               .evaluated_y = {}, .last_error = {}, .last_slack = {}};
  std::vector<double> y = start.y;
  RunResult result;
  // Settles at t with the roots that fired (or none), taking the stats and
  // handing any impact's velocity jump on.
  std::vector<double> pre_settle;  // the state before a settle, for hooks.impact
  auto settle = [&](double t_s, RootFlags fired) {
    if (hooks.impact) pre_settle.assign(y.begin(), y.end());
    try {
      const SettledModes s = settle_contact_modes(model, fired, y, cb.modes, cb.ev);
      result.stats.contact_switches += s.switches;
      result.stats.corner_impacts += s.corner_impacts;
    } catch (const std::runtime_error& e) {
      throw SolverError(t_s, e.what());
    }
    if (hooks.impact && (y[3] != pre_settle[3] || y[4] != pre_settle[4] || y[5] != pre_settle[5]))
      hooks.impact(t_s, pre_settle.data(), y.data());
  };
  // A wheel the start-up equilibrium left touching at zero load may already be
  // separating: the switching rules decide before the first step.
  settle(0.0, nullptr);
  auto emit = [&](Sample&& sample) {
    if (hooks.sample)
      hooks.sample(sample);
    else
      result.samples.push_back(std::move(sample));
  };
  if (!hooks.sample) result.samples.reserve(static_cast<std::size_t>(duration_s / output_interval_s) + 2);
  result.extremes.window_start_s = extremes_after_s;
  result.extremes.add(0.0, y[1], y[2]);

  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<double> state = y;  // the buffer every stepper integrates in place
  double* const yv = state.data();
  std::unique_ptr<Stepper> stepper;
  if (own_stepper(options.method))
    stepper = std::make_unique<OwnStepper>(yv, n_state, options, duration_s, model.active_root_count(), cb);
  else
    stepper = make_sundials_stepper(yv, n_state, options, duration_s, model.active_root_count(), cb);
  std::vector<int> root_info(model.active_root_count());
  const bool trace = std::getenv("TRACKRIDE_TRACE_SWITCHES") != nullptr;
  // Only a window that moves (not one that holds the whole grid) brings new corners.
  const Trajectory& trajectory = model.trajectory();
  const bool windowed_corners = trajectory.fit() == TrajectoryFit::kQuintic &&
                                trajectory.window_end() - trajectory.window_begin() < trajectory.size();

  Counters before;  // over the integrator's earlier lives (each reinit resets them)
  long output_index = 1;
  double t = 0.0;
  long repeated_roots = 0;
  double last_root_t = -1.0;
  double next_poll_s = kStopPollInterval_s;  // wall clock of the next stop_requested()
  auto finish_stats = [&] {
    Counters total = before;
    try {
      total += stepper->counters();
    } catch (const SolverError&) {
      // the statistics of a run that failed are best effort
    }
    result.stats.steps = total.steps;
    result.stats.error_test_failures = total.error_test_failures;
    result.stats.convergence_failures = total.convergence_failures;
    const long locating = stepper->root_location_evaluations();
    result.stats.rhs_evaluations = cb.rhs_calls - locating;
    result.stats.root_evaluations = cb.root_calls - cb.reused + locating;
    result.stats.method_handovers = stepper->method_handovers();
    result.stats.solver_warnings = cb.warnings;
    result.stats.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  try {
    if (hooks.advanced) hooks.advanced(0.0, y.data());
    emit({0.0, y, cb.modes});
    while (t < duration_s) {
      if (options.stop_signal && options.stop_signal->load() != 0)
        throw SolverError(t, std::string("interrupted by ") + signal_name(options.stop_signal->load()));
      if (options.max_wall_s > 0.0 || options.stop_requested) {
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
        if (options.max_wall_s > 0.0 && wall_s > options.max_wall_s)
          throw SolverError(t, "wall-clock limit of " + format_seconds(options.max_wall_s) + " s reached");
        if (options.stop_requested && wall_s >= next_poll_s) {
          next_poll_s = wall_s + kStopPollInterval_s;
          if (options.stop_requested()) throw SolverError(t, "interrupted by a stop request");
        }
      }
      const double t_out = std::min(static_cast<double>(output_index) * output_interval_s, duration_s);
      // The limits above are checked, and the extremes tracked, on a grid of
      // kExtremesInterval_s of simulated time (k dt, the same in every run),
      // however sparse the output grid.
      const double grid = (std::floor(t / kExtremesInterval_s + 1e-9) + 1.0) * kExtremesInterval_s;
      // SUNDIALS sizes its first step after a (re)start from the distance to
      // this target: the grid's, never the output instant's, so that neither
      // the steps nor the extremes depend on output_interval_s.
      const double t_target = std::min(t_out, grid);
      const double t_before = t;
      const Stepper::Outcome outcome = stepper->advance(t_target, yv, t);
      // The slack read at the stepper's latest evaluation, which lies in the
      // step that reached t: slack time is resolved to one step.
      if (cb.last_slack.span >= 0) {
        result.band.slack_time_s += t - t_before;
        result.band.max_slack_m = std::max(result.band.max_slack_m, cb.last_slack.length_m);
      }
      if (cb.last_friction_held > 0) result.friction_held_time_s += t - t_before;
      if (cb.last_hull_contact) result.hull_contact_time_s += t - t_before;
      // solver.max_steps holds over the run (SUNDIALS counts per call).
      if (!own_stepper(options.method)) {
        const Counters now = stepper->counters();
        if (before.steps + now.steps + before.error_test_failures + now.error_test_failures >= options.max_steps)
          throw SolverError(t, "solver.max_steps (" + std::to_string(options.max_steps) + ") reached");
      }
      if (!std::all_of(yv, yv + n_state, [](double v) { return std::isfinite(v); }))
        throw SolverError(t, "the state became non-finite");
      result.extremes.add(t, yv[1], yv[2]);
      // Before a switch re-initialises the stepper, whose dense output then
      // still spans the step that reached t.
      if (hooks.grid && std::abs(t - grid) <= 1e-6 * kExtremesInterval_s)  // an output instant may round it
        hooks.grid(t, yv);
      if (outcome == Stepper::kRoot) {
        stepper->root_info(root_info.data());
        if (trace) trace_roots(t, root_info, static_cast<std::size_t>(model.contact_root_count()));
        result.stats.stop_events += std::count_if(root_info.begin() + model.contact_root_count(), root_info.end(),
                                                  [](int flag) { return flag != 0; });  // CVODE's: -1
        y.assign(yv, yv + n_state);
        cb.evaluated_y.clear();  // the settle evaluates other states and modes in cb.ev
        settle(t, model.contact_root_count() > 0 ? root_info.data() : nullptr);  // a stop's root switches nothing
        repeated_roots = (t - last_root_t < 1e-9) ? repeated_roots + 1 : 0;
        last_root_t = t;
        if (repeated_roots > 50) throw SolverError(t, "switches repeat at one instant (Zeno)");
        std::copy(y.begin(), y.end(), yv);
        before += stepper->counters();
        stepper->reinit(t, yv);
        ++result.stats.reinitialisations;
      }
      if (hooks.advanced) hooks.advanced(t, yv);
      // The window may have moved on and brought the corners ahead.
      if (windowed_corners) model.rebracket_corners(cb.ev);
      if (t < t_out) continue;  // a switch or a check point between output instants
      emit({t, std::vector<double>(yv, yv + n_state), cb.modes});
      ++output_index;
      if (std::abs(yv[2]) > kMaxPitch_rad)
        throw SolverError(t, model.vehicle().hull
                                 ? "the chassis pitches past 1 rad (57 deg): the vehicle is turning over, which "
                                   "the pitch-plane model does not follow"
                                 : "the chassis pitches past 1 rad (57 deg): its hull would strike the road, "
                                   "which this vehicle gives no belly for (hull.belly_m, docs/MODEL.md s8d)");
    }
  } catch (const SolverError& e) {
    finish_stats();
    std::string modes = "; wheel modes:";
    for (std::size_t i = 0; i < cb.modes.size(); ++i)
      modes += (i ? ", " : " ") + std::to_string(i + 1) + " " + mode_name(cb.modes[i]);
    throw SolverError(e.t_s(), e.why() + modes, std::make_shared<RunResult>(std::move(result)));
  }
  finish_stats();
  return result;
}

}  // namespace trackride
