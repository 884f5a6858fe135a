// Integrator stage: SUNDIALS (CVODE, or ARKODE's explicit Runge-Kutta) with
// root-finding for the contact switches. Mode changes happen in the driver loop, never inside the
// right-hand side: on a root return the driver applies the switching rules,
// settles the contact set at that instant, and re-initialises CVODE there.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "trackride/dynamics.hpp"

namespace trackride {

/// Where a run starts: a state and the wheels' modes (equilibrium.hpp finds
/// one in static equilibrium).
struct InitialState {
  std::vector<double> y;          ///< Model state layout
  std::vector<WheelMode> modes;
  /// How it was found: "at speed" (quasi-steady, the speed's arm rates
  /// included), "at rest" (no quasi-steady state exists at this speed: the
  /// static state, then started at the speed), or either after "relaxed"
  /// (Newton needed a start from damped settling).
  std::string method;
};

enum class SolverMethod {
  kAuto,   ///< "auto": dopri, handing the run to ark4 while the slip mode's stability holds dopri's step, and back
  kDopri,  ///< "dopri": trackride's own Dormand-Prince 5(4) (dopri.hpp), roots on its extension
  kArk4,   ///< "ark4": trackride's own linearly implicit ARK4(3)7L[2]SA1, the slip mode implicit (imex.hpp)
  kArk5,   ///< "ark5": the same with ARK5(4)8L[2]SA
  kAdams,  ///< "adams": CVODE Adams-Moulton, fixed-point iteration
  kBdf,    ///< "bdf": CVODE BDF, Newton with a dense difference-quotient Jacobian
  kErk,    ///< "erk": ARKODE explicit Runge-Kutta, Dormand-Prince 5(4)
};
/// The name scenario files use ("auto", "dopri", "adams", ...).
const char* solver_method_name(SolverMethod method);
/// The method of that name, or nullopt.
std::optional<SolverMethod> solver_method_named(const std::string& name);
/// Whether this build can run the method: adams, bdf and erk need SUNDIALS,
/// which the browser's build (web/) does not have; auto, dopri, ark4 and
/// ark5 run everywhere.
bool solver_method_available(SolverMethod method);

/// Error-test failures allowed within one step, in every method. A step
/// across a jump of the right-hand side (with the wheel inertia kept, a jump
/// of the road's curvature) is cut from milliseconds to nanoseconds, some 15
/// cuts of 0.2-0.3; SUNDIALS' default of 7 stopped ERK on the ISO road
/// (ARK_ERR_FAILURE) where dopri, which allowed 60, ran on.
constexpr int kMaxErrorTestFailures = 60;

struct SolverOptions {
  SolverMethod method = SolverMethod::kAuto;
  double rtol = 1e-6;          ///< relative tolerance, > 0
  double atol = 1e-8;          ///< absolute tolerance (m, rad, m/s, rad/s), > 0
  /// Longest interval between two readings of the switching functions, s
  /// (bounds how long a hop can hide): dopri's longest step; ark4 and ark5,
  /// which read them at every stage, step up to max_step_s / 0.3.
  double max_step_s = 0.005;
  long max_steps = 2000000;    ///< over the whole run
  int max_order = 0;           ///< method order cap, 0 = CVODE's default (12 Adams, 5 BDF)
  double max_wall_s = 0;       ///< wall-clock limit of the integration, s (0: none)
  /// trackride's own methods (auto, dopri, ark4, ark5): the tolerance on an airborne arm's rate is this many times
  /// looser (its angle keeps the full tolerance), >= 1. The rates pick up the
  /// band's fast friction-slip transients, which decide nothing a user reads.
  double airborne_rate_tolerance_scale = 30;
  /// Set (to the signal number) by a signal handler: the run stops at the
  /// next output instant, as a failure "interrupted by ...".
  const std::atomic<int>* stop_signal = nullptr;
  /// Where no signal handler can set stop_signal (the studio's Web Worker,
  /// which asks its page): asked at the driver's check points, at most every
  /// kStopPollInterval_s of wall clock; true stops the run as a signal does,
  /// as a failure "interrupted by a stop request".
  std::function<bool()> stop_requested;
};

/// The longest step `options.method` takes, s: max_step_s, or for ark4 and
/// ark5, which read the switching functions at every stage, max_step_s over
/// the widest gap between their nodes (docs/MODEL.md s13).
double longest_step_s(const SolverOptions& options);

/// How often SolverOptions::stop_requested is asked, s of wall clock.
constexpr double kStopPollInterval_s = 0.2;

/// The state at one output instant.
struct Sample {
  double t_s = 0;
  std::vector<double> y;
  std::vector<WheelMode> modes;
};

struct RunStats {
  long steps = 0;
  long rhs_evaluations = 0;   ///< every call of the right-hand side (Jacobian ones included)
  long root_evaluations = 0;
  long contact_switches = 0;  ///< mode changes of any wheel
  long corner_impacts = 0;    ///< wheels on the road that met a corner of the trajectory (docs/MODEL.md s11b)
  long stop_events = 0;       ///< arms meeting or leaving a bump or rebound stop (docs/MODEL.md s18a)
  long reinitialisations = 0;
  long method_handovers = 0;  ///< "auto": handovers between dopri and ark4
  long error_test_failures = 0;        ///< steps rejected by the local error test
  long convergence_failures = 0;       ///< nonlinear solver failures (implicit methods; 0 for ERK)
  long solver_warnings = 0;   ///< SUNDIALS warnings, e.g. a step too small to advance t
  double wall_time_s = 0;     ///< integration alone, output excluded
};

/// The chassis's extremes, tracked by the driver on a grid of its own
/// (every kExtremesInterval_s of simulated time, from the stepper's dense
/// output) and at every switch and output instant: independent of the
/// output grid.
struct ChassisExtremes {
  double min_y_m = 0, max_y_m = 0, max_abs_pitch_rad = 0;  ///< over the whole run
  /// After `window_start_s` (simulate's extremes_after_s): for peak-to-peak amplitudes.
  double window_start_s = 0;
  double window_min_y_m = 0, window_max_y_m = 0, window_min_pitch_rad = 0, window_max_pitch_rad = 0;
  bool any = false, window_any = false;  ///< whether any point was seen
  void add(double t_s, double y_m, double pitch_rad);
};
/// Beyond this pitch (rad) the hull of any tracked vehicle meets the road,
/// which neither model represents: a run stops rather than tumble on, and
/// the start-up equilibrium refuses a state past it.
constexpr double kMaxPitch_rad = 1.0;

/// Grid on which ChassisExtremes are tracked, s (also how often the stop
/// signal and the wall-clock limit are checked).
constexpr double kExtremesInterval_s = 1e-3;

/// The unilateral band's slack over a run, read at the end of every advance
/// on the extremes grid from the stepper's latest evaluation (to within one
/// integrator step; independent of the output grid).
struct BandSlackHistory {
  double slack_time_s = 0;  ///< time with any span slack, s
  double max_slack_m = 0;   ///< most band held slack in a span, m
};

struct RunResult {
  std::vector<Sample> samples;
  RunStats stats;
  ChassisExtremes extremes;
  BandSlackHistory band;
  /// Time with some wheel's friction held to keep eq 19's lever (s, read
  /// like the slack: to within one step), docs/MODEL.md s7c.
  double friction_held_time_s = 0;
  /// Time with the hull's belly on the road (s, to within one step), s8d.
  double hull_contact_time_s = 0;
};

/// Thrown when the integration cannot go on; says when and why. From
/// simulate() it carries the samples up to the failure and the statistics.
class SolverError : public std::runtime_error {
 public:
  SolverError(double t_s, const std::string& why, std::shared_ptr<const RunResult> partial = nullptr);
  double t_s() const { return t_s_; }
  const std::string& why() const { return why_; }
  const RunResult* partial() const { return partial_.get(); }
 private:
  double t_s_;
  std::string why_;
  std::shared_ptr<const RunResult> partial_;
};

/// What the driver hands on as it goes, so that a long run need not hold it.
/// A hook may throw SolverError to stop the run there.
struct RunHooks {
  /// Each output sample in time order; when set, RunResult::samples stays
  /// empty (the run streams instead of holding the series).
  std::function<void(const Sample&)> sample;
  /// At t = 0 and after every advance of the driver (at most
  /// kExtremesInterval_s of simulated time apart, and at every switch), the
  /// state there, before the stepper goes on. The run moves its trajectory
  /// window here.
  std::function<void(double t_s, const double* y)> advanced;
  /// At every point k kExtremesInterval_s (k >= 1) of the driver's grid: the
  /// state there from the stepper's dense output (a uniform series of the
  /// velocities at 1 kHz, for ride metrics; at a switch on a grid point, the
  /// state before it).
  std::function<void(double t_s, const double* y)> grid;
  /// At every impact (a landing, a corner: docs/MODEL.md s11a, s11b), the
  /// state just before and just after it, which differ in the chassis
  /// velocities: their jump is the impulse's, a Dirac in the accelerations
  /// (the ride meters take it in closed form, docs/RIDE.md).
  std::function<void(double t_s, const double* y_before, const double* y_after)> impact;
};

/// Integrates from `start` at t = 0 to `duration_s`, sampling every
/// `output_interval_s` (both s, > 0). On failure (the solver's, a wall-clock
/// limit, a stop signal) throws SolverError naming the time, the cause and
/// every wheel's mode, with the samples so far.
/// `extremes_after_s`: where RunResult::extremes' window begins.
RunResult simulate(const Model& model, const InitialState& start, double duration_s,
                   double output_interval_s, const SolverOptions& options, double extremes_after_s = 0.0,
                   const RunHooks& hooks = {});

}  // namespace trackride
